// A real place in the Simulation view: POST /simulate/place on a disc or a polygon clicked on
// the map (or a zone by name), drawn with its outline, buildings and barriers, street space and entrances,
// and its run(s) played back; with demand from the routing, the shortest and social runs side
// by side with the conflict metrics a planner reads.
import { getZones, simulatePlace } from './api.js';
import { fixed, textEl, textTable } from './format.js';
import { map, showLayer } from './map.js';
import { $, busy, clearError, errorText, showError } from './ui.js';

export const placeGroup = L.featureGroup();
// Agents apart from the scene, so the scene's bounds are the place's.
const agentGroup = L.layerGroup();

const STYLE = {
  outline: { color: '#333', weight: 2, dashArray: '6 4', fill: false },
  building: { color: '#6b5e53', weight: 1, fillColor: '#b9aa9b', fillOpacity: 0.8 },
  barrier: { color: '#5b3b1b', weight: 2 },
  walkable_area: { color: '#9ecae1', weight: 1, fillOpacity: 0.15 },
  street_space: { color: '#bbb', weight: 0, fillColor: '#ddd', fillOpacity: 0.6 },
  walls: { color: '#222', weight: 2 },
};

const play = { data: null, run: null, t: 0, end: 0, timer: null, last: 0, centre: null, corners: [] };
// The polygon being drawn: its corners as clicked, closed on the map once it has three.
const draft = L.polygon([], { interactive: false, color: '#d73027', weight: 2, dashArray: '4 4', fillOpacity: 0.05, className: 'place-draft' });

const polygonShape = () => $('place-shape').value === 'polygon';
// The draft is drawn while a polygon is being drawn in the place view.
const draftWanted = () => placeMode() && polygonShape() && play.corners.length > 0;

/** A map click in the Simulation view while "real place" is chosen: the disc's centre, or the
 * polygon's next corner. */
export function setPlaceCentre(ll) {
  if (polygonShape()) {
    play.corners.push(ll);
    showDraft();
    return;
  }
  play.centre = ll;
  $('place-at').value = ll.lat.toFixed(5) + ',' + ll.lng.toFixed(5);
}

function showDraft() {
  const n = play.corners.length;
  draft.setLatLngs(play.corners);
  $('place-corners').textContent = n + (n === 1 ? ' corner' : ' corners') + (n < 3 ? ' (at least 3)' : '');
  showLayer(draft, draftWanted());
}

function clearDraft() {
  play.corners = [];
  showDraft();
}

function syncShape() {
  const polygon = polygonShape();
  $('place-corners').hidden = !polygon;
  $('place-clear').hidden = !polygon;
  $('place-at-label').hidden = polygon;
  $('place-radius').disabled = polygon;
  showDraft();
}

/** The drawn polygon as a GeoJSON Polygon (lon/lat, closed ring). */
function drawnPolygon() {
  if (play.corners.length < 3) throw new Error('Click at least three corners of the polygon on the map.');
  const ring = play.corners.map((ll) => [ll.lng, ll.lat]);
  ring.push(ring[0]);
  return { type: 'Polygon', coordinates: [ring] };
}

export const placeMode = () => $('sim-source').value === 'place';

function request() {
  const radius = Number($('place-radius').value);
  const zone = $('place-zone').value.trim();
  let place;
  if (zone) place = { zone, radius_m: radius };
  else if (polygonShape()) place = { polygon: drawnPolygon() };
  else {
    const m = $('place-at').value.split(',').map(Number);
    if (m.length !== 2 || m.some((x) => !Number.isFinite(x))) throw new Error('Click the map to choose the place, or type a zone name.');
    place = { point: [m[1], m[0]], radius_m: radius };
  }
  const body = {
    place,
    pedestrians_per_hour: Number($('place-peds').value),
    pmd_per_hour: Number($('place-pmds').value),
    pmd_type: $('place-pmd').value,
    duration_s: Number($('place-duration').value),
  };
  if ($('place-routes').checked) body.pmd_from_routes = { pairs: 40 };
  return body;
}

async function run() {
  clearError();
  let body;
  try {
    body = request();
  } catch (e) {
    return showError(e.message);
  }
  stopPlace();
  busy(true);
  try {
    const fc = await simulatePlace(body);
    draw(fc);
  } catch (e) {
    showError(errorText(e));
  } finally {
    busy(false);
  }
}

function draw(fc) {
  placeGroup.clearLayers();
  agentGroup.clearLayers();
  const trajectories = [];
  for (const f of fc.features) {
    const p = f.properties;
    if (p.role === 'trajectory') {
      trajectories.push(f);
      continue;
    }
    if (p.role === 'entrance') {
      const [lon, lat] = f.geometry.coordinates;
      L.circleMarker([lat, lon], { radius: 6, color: '#fff', weight: 2, fillColor: '#1a9850', fillOpacity: 1, className: 'place-entrance' })
        .bindTooltip(textEl('span', 'entrance ' + p.id + (p.name ? ' (' + p.name + ')' : '') + ', ' + fixed(p.width_m, 1) + ' m'))
        .addTo(placeGroup);
      continue;
    }
    const style = STYLE[p.role] || STYLE.walls;
    L.geoJSON(f, { style: () => ({ ...style, className: 'place-' + p.role }) }).addTo(placeGroup);
  }
  const runs = Object.keys(fc.meta.runs);
  play.data = { fc, trajectories, runs };
  const sel = $('place-run');
  sel.replaceChildren(...runs.map((r) => Object.assign(textEl('option', r), { value: r })));
  sel.disabled = runs.length < 2;
  placeGroup.addTo(map);
  agentGroup.addTo(map);
  map.fitBounds(placeGroup.getBounds(), { padding: [30, 30] });
  metrics(fc.meta);
  selectRun(runs.includes('social') ? 'social' : runs[0]);
}

function metrics(meta) {
  const card = $('place-metrics');
  const pl = meta.place;
  card.replaceChildren(textEl('div', (pl.name || 'place') + ': ' + pl.entrances + ' entrances, ' + pl.obstacles + ' obstacles (' + pl.mode + ')', 'big'));
  const runs = Object.keys(meta.runs);
  const m = (r, k, f) => {
    const v = meta.runs[r].place_metrics[k];
    return v == null ? '–' : f ? f(v) : String(v);
  };
  const rows = [
    ['PMDs in, per hour', ...runs.map((r) => fixed(meta.runs[r].pmd_per_hour_in, 1))],
    ['agents (PMDs)', ...runs.map((r) => m(r, 'agents') + ' (' + m(r, 'pmds') + ')')],
    ['PMD-pedestrian encounters below shy distance', ...runs.map((r) => m(r, 'pmd_pedestrian_encounters'))],
    ['  per 100 PMDs', ...runs.map((r) => m(r, 'encounters_per_100_pmds', (v) => v.toFixed(1)))],
    ['  per hour', ...runs.map((r) => m(r, 'pmd_pedestrian_encounters_per_hour', (v) => v.toFixed(0)))],
    ['  pair-seconds below shy distance', ...runs.map((r) => m(r, 'pmd_pedestrian_below_shy_s', (v) => v.toFixed(1)))],
    ['closest PMD-pedestrian gap', ...runs.map((r) => m(r, 'closest_pmd_pedestrian_gap_m', (v) => v.toFixed(2) + ' m'))],
    ['PMD-pedestrian path crossings', ...runs.map((r) => m(r, 'pmd_pedestrian_crossings'))],
    ['  post-encroachment time below 1 s', ...runs.map((r) => m(r, 'pmd_pedestrian_crossings_pet_below_1s'))],
    ['  shortest post-encroachment time', ...runs.map((r) => m(r, 'min_pmd_pedestrian_pet_s', (v) => v.toFixed(1) + ' s'))],
    ['PMD speed inside', ...runs.map((r) => m(r, 'pmd_mean_speed_inside_mps', (v) => v.toFixed(2) + ' m/s'))],
    ['  share of PMD time below half its desired speed', ...runs.map((r) => m(r, 'pmd_slowed_share', (v) => (100 * v).toFixed(0) + ' %'))],
    ['pedestrian speed inside', ...runs.map((r) => m(r, 'pedestrian_mean_speed_inside_mps', (v) => v.toFixed(2) + ' m/s'))],
    ['density, mean / peak local (2 m)', ...runs.map((r) => m(r, 'mean_density_per_m2', (v) => v.toFixed(3)) + ' / ' + m(r, 'peak_local_density_per_m2', (v) => v.toFixed(2)) + ' /m²')],
    ['mean time inside, PMDs', ...runs.map((r) => m(r, 'pmd_mean_time_inside_s', (v) => v.toFixed(1) + ' s'))],
    ['mean time inside, pedestrians', ...runs.map((r) => m(r, 'pedestrian_mean_time_inside_s', (v) => v.toFixed(1) + ' s'))],
  ];
  textTable(card, 'place-table', rows, [['', ''], ...runs.map((r) => [r, r])]);
  if (meta.demand && meta.demand.from_routes) {
    const d = meta.demand.from_routes;
    card.appendChild(textEl('p', 'PMD demand from ' + d.routed + ' routed pairs (shortest vs social routes through the place)', 'hint'));
  }
  card.hidden = false;
}

function selectRun(name) {
  stopPlace();
  const { trajectories } = play.data;
  play.run = trajectories
    .filter((f) => f.properties.run === name)
    .map((f) => ({
      p: f.properties,
      ll: f.geometry.coordinates.map(([lon, lat]) => [lat, lon]),
      t: f.properties.times_s,
      dot: null,
    }));
  $('place-run').value = name;
  agentGroup.clearLayers();
  play.end = Math.max(0, ...play.run.map((a) => a.t[a.t.length - 1]));
  for (const a of play.run) {
    a.dot = L.circleMarker(a.ll[0], {
      radius: a.p.is_pmd ? 5 : 3.5,
      color: a.p.is_pmd ? '#d62728' : '#1f6fd1',
      weight: 1,
      fillOpacity: 0.9,
      className: a.p.is_pmd ? 'place-pmd' : 'place-ped',
    });
  }
  $('place-scrub').max = String(play.end);
  $('place-scrub').disabled = false;
  $('place-play').disabled = false;
  $('place-end').textContent = play.end.toFixed(1);
  seek(0);
}

// Position at time t by linear interpolation; hidden before entering and after leaving.
function seek(t) {
  play.t = t;
  $('place-time').textContent = t.toFixed(1);
  $('place-scrub').value = String(t);
  for (const a of play.run) {
    const ts = a.t;
    const on = t >= ts[0] && t <= ts[ts.length - 1];
    if (!on) {
      if (agentGroup.hasLayer(a.dot)) agentGroup.removeLayer(a.dot);
      continue;
    }
    let k = 0;
    while (k < ts.length - 2 && ts[k + 1] < t) k++;
    const f = ts[k + 1] > ts[k] ? (t - ts[k]) / (ts[k + 1] - ts[k]) : 0;
    const [a0, a1] = [a.ll[k], a.ll[Math.min(k + 1, a.ll.length - 1)]];
    a.dot.setLatLng([a0[0] + (a1[0] - a0[0]) * f, a0[1] + (a1[1] - a0[1]) * f]);
    if (!agentGroup.hasLayer(a.dot)) a.dot.addTo(agentGroup);
  }
}

function tick(now) {
  if (!play.timer) return;
  const dt = ((now - play.last) / 1000) * Number($('place-speed').value);
  play.last = now;
  const t = play.t + dt;
  if (t >= play.end) {
    seek(play.end);
    return stopPlace();
  }
  seek(t);
  play.timer = requestAnimationFrame(tick);
}

export function stopPlace() {
  if (play.timer) cancelAnimationFrame(play.timer);
  play.timer = null;
  $('place-play').textContent = 'Play';
}

function toggle() {
  if (play.timer) return stopPlace();
  if (play.t >= play.end) seek(0);
  play.last = performance.now();
  play.timer = requestAnimationFrame(tick);
  $('place-play').textContent = 'Pause';
}

/** Shows or hides the place layers. */
export function showPlaceLayers(on) {
  showLayer(placeGroup, on && play.data !== null);
  showLayer(agentGroup, on && play.data !== null);
  showLayer(draft, on && draftWanted());
}

/** Fills the zone picker with the city's shared spaces (GET /zones): their unique names. */
async function loadZonePicker() {
  try {
    const fc = await getZones({ kind: 'shared_space' });
    const list = $('zone-list');
    list.replaceChildren();
    for (const f of fc.features) {
      if (!f.properties.name) continue;
      const opt = document.createElement('option');
      opt.value = f.properties.name;
      list.appendChild(opt);
    }
  } catch (_) {
    /* the picker stays empty; names and indexes can still be typed */
  }
}

export function initPlace() {
  loadZonePicker();
  const sync = () => {
    const place = placeMode();
    $('place-panel').hidden = !place;
    $('preset-panel').hidden = place;
    showDraft();
  };
  $('sim-source').addEventListener('change', sync);
  sync();
  $('place-shape').addEventListener('change', syncShape);
  syncShape();
  $('place-clear').addEventListener('click', clearDraft);
  $('place-run-btn').addEventListener('click', run);
  $('place-play').addEventListener('click', toggle);
  $('place-run').addEventListener('change', () => selectRun($('place-run').value));
  $('place-scrub').addEventListener('input', () => {
    stopPlace();
    seek(Number($('place-scrub').value));
  });
}

// For tests and debugging.
export const placeState = play;
