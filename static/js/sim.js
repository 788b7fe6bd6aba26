// The simulation panel: where it runs (the city's default place or a clicked one), running a
// preset or a scenario file, playing the trajectories back, the metrics card.
import { simulatePreset, simulateScenario } from './api.js';
import { latLonText, textEl, textTable } from './format.js';
import { map, showLayer } from './map.js';
import { state } from './state.js';
import { $, busy, clearError, errorText, showError } from './ui.js';

export const simGroup = L.layerGroup();
export const simMarker = L.circleMarker([0, 0], {
  radius: 9,
  color: '#1f6fd1',
  weight: 3,
  fill: false,
  dashArray: '3 3',
  className: 'sim-anchor',
});
// The loaded trajectories and the playback clock (window.shyway.sim is this object).
export const sim = { agents: [], t: 0, end: 0, playing: false, speed: 1, last: null, dots: [] };

const cityName = () => (state.health && state.health.city) || 'the city';
const kindColor = (k, isPmd) =>
  k === 'pedestrian' ? '#2a7d2a' : k === 'type1' ? '#e08214' : k === 'type2' ? '#7b3294' : isPmd ? '#b2182b' : '#555';

/** The simulation's place: `ll`, or the city's default when null. */
export function setSimAnchor(ll) {
  const d = state.simDefault;
  if (!ll && !d) return;
  const picked = !!ll;
  state.simAnchor = picked ? ll : d.ll;
  let label;
  if (picked) label = latLonText(ll) + ' (picked on the map)';
  else if (d.rule === 'largest_shared_space')
    label =
      (d.name || 'an unnamed square') +
      (typeof d.area === 'number' ? ' (' + Math.round(d.area).toLocaleString('en') + ' m²)' : '') +
      ', the largest square where the shared spaces of ' + cityName() + ' cluster';
  else if (d.rule === 'densest_shared_spaces')
    label = (d.name || 'an unnamed shared space') + ', where the shared spaces of ' + cityName() + ' cluster';
  else if (d.rule === 'centre') label = 'the centre of the network (' + latLonText(d.ll) + '), as the map has no shared space';
  else label = 'the middle of the map (' + latLonText(d.ll) + ')';
  $('sim-place').textContent = label;
  $('sim-default').disabled = !picked;
  simMarker.setLatLng(state.simAnchor).unbindTooltip().bindTooltip(textEl('span', 'simulation here: ' + label));
  if (!$('sim-view').hidden && !map.hasLayer(simMarker)) simMarker.addTo(map);
}

/** Shows or hides the simulation and its place. */
export function showSimLayers(on) {
  showLayer(simGroup, on);
  showLayer(simMarker, on && state.simAnchor !== null);
}

function anchorPair() {
  if (!state.simAnchor) throw new Error('the city is not loaded yet (no place to run the simulation)');
  return [state.simAnchor.lat, state.simAnchor.lng];
}

async function runSimulation() {
  clearError();
  stop();
  const file = $('sim-file').files[0];
  busy(true);
  try {
    let fc;
    if (file) {
      let scenario;
      try {
        scenario = JSON.parse(await file.text());
      } catch (e) {
        throw new Error('The scenario file is not JSON: ' + e.message);
      }
      if (scenario && typeof scenario === 'object' && !scenario.anchor) scenario.anchor = anchorPair();
      fc = await simulateScenario(scenario);
    } else {
      fc = await simulatePreset({
        preset: $('sim-preset').value,
        pmd_type: $('sim-pmd').value,
        model: $('sim-model').value,
        anchor: anchorPair().map((x) => x.toFixed(6)).join(','),
      });
    }
    loadSimulation(fc);
  } catch (e) {
    showError('Simulation: ' + errorText(e));
  } finally {
    busy(false);
  }
}

function loadSimulation(fc) {
  simGroup.clearLayers();
  sim.agents = [];
  sim.dots = [];
  const crs = fc.meta && fc.meta.crs;
  if (crs && crs.coordinates === 'local_metres') {
    throw new Error('the scenario has no anchor, so it cannot be placed on the map');
  }
  const bounds = L.latLngBounds([]);
  for (const f of fc.features || []) {
    const p = f.properties || {};
    const coords = (f.geometry.coordinates || []).map(([lon, lat]) => [lat, lon]);
    coords.forEach((c) => bounds.extend(c));
    const what = p.feature || (p.kind === 'obstacle' ? 'obstacle' : 'trajectory');
    if (what === 'obstacle') {
      L.polyline(coords, { color: '#111', weight: 4, className: 'sim-obstacle' }).addTo(simGroup);
    } else if (what === 'section') {
      L.polyline(coords, { color: '#444', weight: 2, dashArray: '3 4' }).addTo(simGroup);
    } else {
      const color = kindColor(p.kind, p.is_pmd);
      L.polyline(coords, { color, weight: 2, opacity: 0.45, className: 'sim-track' }).addTo(simGroup);
      const times = p.times && p.times.length === coords.length ? p.times : coords.map((_, i) => i * ((fc.meta && fc.meta.dt_s) || 0.1));
      const dot = L.circleMarker(coords[0], {
        radius: p.is_pmd ? 6 : 4,
        color: '#fff',
        weight: 1.5,
        fillColor: color,
        fillOpacity: 1,
        className: 'sim-agent',
      })
        .bindTooltip(
          textEl(
            'span',
            'agent ' + p.agent + ' (' + p.kind + (p.group != null ? ', group ' + p.group : '') + ')' +
              (typeof p.arrival_s === 'number' ? ', arrives at ' + p.arrival_s.toFixed(1) + ' s' : ', does not arrive')
          )
        )
        .addTo(simGroup);
      sim.agents.push({ coords, times, dot, arrival: p.arrival_s });
    }
  }
  sim.end = Math.max(0, ...sim.agents.map((a) => a.times[a.times.length - 1] || 0));
  sim.t = 0;
  $('sim-end').textContent = sim.end.toFixed(1);
  $('sim-scrub').max = String(sim.end);
  $('sim-scrub').disabled = false;
  $('sim-play').disabled = false;
  if (bounds.isValid()) map.fitBounds(bounds, { padding: [60, 60], maxZoom: 19 });
  showMetrics(fc.meta || {});
  setTime(0);
  play();
}

// Linear interpolation between the samples around `t` (binary search on the times).
function positionAt(a, t) {
  const ts = a.times;
  if (t <= ts[0]) return a.coords[0];
  const n = ts.length - 1;
  if (t >= ts[n]) return a.coords[n];
  let lo = 0, hi = n;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t) lo = mid;
    else hi = mid;
  }
  const f = (t - ts[lo]) / (ts[hi] - ts[lo] || 1);
  const p = a.coords[lo], q = a.coords[hi];
  return [p[0] + (q[0] - p[0]) * f, p[1] + (q[1] - p[1]) * f];
}

function setTime(t) {
  sim.t = Math.max(0, Math.min(sim.end, t));
  for (const a of sim.agents) {
    a.dot.setLatLng(positionAt(a, sim.t));
    const done = a.arrival != null && sim.t >= a.arrival;
    a.dot.setStyle({ fillOpacity: done ? 0.3 : 1 });
  }
  $('sim-time').textContent = sim.t.toFixed(1);
  $('sim-scrub').value = String(sim.t);
}

function frame(now) {
  if (!sim.playing) return;
  if (sim.last != null) setTime(sim.t + ((now - sim.last) / 1000) * sim.speed);
  sim.last = now;
  if (sim.t >= sim.end) return stop();
  requestAnimationFrame(frame);
}

function play() {
  if (!sim.agents.length) return;
  if (sim.t >= sim.end) setTime(0);
  sim.playing = true;
  sim.last = null;
  $('sim-play').textContent = 'Pause';
  requestAnimationFrame(frame);
}

export function stop() {
  sim.playing = false;
  $('sim-play').textContent = 'Play';
}

function showMetrics(meta) {
  const x = meta.metrics || {};
  const s = (v, d = 1, u = ' s') => (v == null ? '–' : Number(v).toFixed(d) + u);
  const rows = [
    ['model', meta.model || '–'],
    ['agents arrived', (x.arrived ?? '–') + ' of ' + (x.agents ?? '–')],
    ['end time (last arrival)', s(x.end_time_s)],
    ['PMD end time', s(x.pmd_end_time_s)],
    ['pedestrian end time', s(x.pedestrian_end_time_s)],
    ['mean travel time', s(x.mean_travel_time_s)],
    ['closest approach', x.closest_approach ? s(x.closest_approach.gap_m, 2, ' m gap') + ' (agents ' + x.closest_approach.agents.join(', ') + ')' : '–'],
    ['time below shy distance', s(x.time_below_shy_s, 1, ' agent-s')],
    ['stopped time', s(x.stopped_time_s, 1, ' agent-s')],
    ['time step', s(x.dt_s ?? meta.dt_s, 2)],
  ];
  if (x.closest_by_kinds) {
    for (const [k, v] of Object.entries(x.closest_by_kinds)) {
      rows.push(['closest ' + k, s(v && v.gap_m, 2, ' m gap')]);
    }
  }
  if (x.section && x.section.flow_agents_per_s != null) rows.push(['flow through section', s(x.section.flow_agents_per_s, 2, ' agents/s')]);
  if (x.spacing && x.spacing.mean_m != null) {
    rows.push(['sample spacing, mean', s(x.spacing.mean_m, 3, ' m')]);
    rows.push(['samples closer than 0.2 m', s(100 * x.spacing.fraction_below_0_2_m, 1, ' %')]);
  }
  $('sim-metrics').replaceChildren();
  textTable($('sim-metrics'), 'sim-metrics-table', rows);
  $('sim-metrics').hidden = false;
}

export function initSim() {
  simGroup.addTo(map);
  $('sim-default').addEventListener('click', () => setSimAnchor(null));
  $('sim-run').addEventListener('click', runSimulation);
  $('sim-play').addEventListener('click', () => (sim.playing ? stop() : play()));
  $('sim-speed').addEventListener('change', () => (sim.speed = Number($('sim-speed').value)));
  $('sim-scrub').addEventListener('input', () => {
    stop();
    setTime(Number($('sim-scrub').value));
  });
}
