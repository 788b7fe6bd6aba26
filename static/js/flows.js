// The Network view: an origin-destination batch (an uploaded CSV/GeoJSON or sampled pairs)
// as a background job on POST /flows, its progress, and the flow map with a legend:
// social, shortest, social - shortest, and scenario B - A when compared.
import { cancelFlows, getFlows, postFlows } from './api.js';
import { fixed, textEl, textTable } from './format.js';
import { canvas, map, showLayer } from './map.js';
import { $, busy, clearError, errorText, showError } from './ui.js';

export const flowGroup = L.featureGroup();

const POLL_MS = 500;
// The job being watched: polling stops when it changes.
let current = null;
let result = null;

const trips = (x) => (x == null ? '–' : (Math.round(x * 10) / 10).toLocaleString('en'));
const km = (x) => (x == null ? '–' : x.toLocaleString('en', { maximumFractionDigits: 1 }) + ' km');
const signed = (x, f) => (x > 0 ? '+' : '') + f(x);

async function readOd() {
  const file = $('flows-file').files[0];
  if (file) {
    const text = await file.text();
    if (/\.(geo)?json$/i.test(file.name) || /^\s*\{/.test(text)) {
      try {
        return { od: JSON.parse(text) };
      } catch (e) {
        throw new Error(file.name + ' is not valid JSON: ' + e.message);
      }
    }
    return { od: text };
  }
  const n = Number($('flows-pairs').value);
  return {
    sample: {
      pairs: n,
      min_km: Number($('flows-min').value),
      max_km: Number($('flows-max').value),
      seed: Number($('flows-seed').value),
    },
  };
}

function requestBody(od) {
  const body = { ...od, profile: $('flows-profile').value, preset: $('flows-preset').value };
  const b = $('flows-compare').value;
  if (b !== 'none') body.compare = { preset: b };
  const bc = Number($('flows-bc').value);
  if (bc < 100) body.bc_percent = bc;
  return body;
}

function setRunning(on) {
  $('flows-run').disabled = on;
  $('flows-cancel').disabled = !on;
}

function showProgress(job) {
  const { done, total } = job.progress;
  $('flows-progress').max = Math.max(total, 1);
  $('flows-progress').value = done;
  $('flows-status').textContent =
    job.state + ': ' + done.toLocaleString('en') + ' of ' + total.toLocaleString('en') +
    ' pairs routed' + (job.elapsed_s ? ', ' + fixed(job.elapsed_s, 1) + ' s' : '');
}

async function start() {
  clearError();
  let od;
  try {
    od = await readOd();
  } catch (e) {
    return showError(e.message);
  }
  setRunning(true);
  clearResult();
  busy(true);
  try {
    const job = await postFlows(requestBody(od));
    current = job.id;
    $('flows-watch').hidden = false;
    showProgress(job);
    poll(job.id);
  } catch (e) {
    setRunning(false);
    showError(errorText(e));
  } finally {
    busy(false);
  }
}

async function poll(id) {
  if (id !== current) return;
  let job;
  try {
    job = await getFlows(id);
  } catch (e) {
    setRunning(false);
    return showError(errorText(e));
  }
  if (id !== current) return;
  showProgress(job);
  if (job.state === 'queued' || job.state === 'running') {
    setTimeout(() => poll(id), POLL_MS);
    return;
  }
  setRunning(false);
  if (job.state === 'done') showResult(job.result);
  else if (job.state === 'failed') showError('The batch failed: ' + (job.error ? job.error.code + ': ' + job.error.message : 'unknown error'));
}

async function cancel() {
  const id = current;
  current = null;
  setRunning(false);
  if (!id) return;
  try {
    await cancelFlows(id);
    $('flows-status').textContent = 'cancelled';
  } catch (e) {
    showError(errorText(e));
  }
}

function clearResult() {
  result = null;
  flowGroup.clearLayers();
  $('flows-summary').hidden = true;
  $('flows-summary').replaceChildren();
  $('flows-legend').replaceChildren();
}

// What the "show" select draws: the property and the colours of positive / negative values.
const SHOW = {
  social: { fc: 'flows', prop: 'flow_social', pos: '#1f6fd1', label: 'trips on the social routes' },
  shortest: { fc: 'flows', prop: 'flow_shortest', pos: '#d62728', label: 'trips on the shortest routes' },
  delta: { fc: 'flows', prop: 'delta', pos: '#1f6fd1', neg: '#d62728', label: 'social - shortest trips (blue: more social, red: more shortest)' },
  diff: { fc: 'difference', prop: 'diff', pos: '#7b3294', neg: '#008837', label: 'scenario B - A trips, social routes (purple: more in B, green: fewer)' },
};

const width = (v, max) => 1 + 9 * Math.sqrt(Math.abs(v) / max);

function drawFlows() {
  flowGroup.clearLayers();
  $('flows-legend').replaceChildren();
  if (!result) return;
  const show = SHOW[$('flows-show').value] || SHOW.social;
  const fc = result[show.fc];
  if (!fc) return;
  const edges = fc.features.filter((f) => f.properties.layer === 'edge' && f.properties[show.prop]);
  const max = Math.max(1e-9, ...edges.map((f) => Math.abs(f.properties[show.prop])));
  // Small flows first, so the big ones are drawn on top.
  edges.sort((a, b) => Math.abs(a.properties[show.prop]) - Math.abs(b.properties[show.prop]));
  for (const f of edges) {
    const v = f.properties[show.prop];
    const ll = f.geometry.coordinates.map(([lon, lat]) => [lat, lon]);
    L.polyline(ll, {
      renderer: canvas,
      color: v >= 0 ? show.pos : show.neg,
      weight: width(v, max),
      opacity: 0.75,
      className: 'flow-edge',
    })
      .bindTooltip(textEl('span', f.properties.highway + ', ' + f.properties.length_m + ' m: ' + trips(v) + ' trips'), { sticky: true })
      .addTo(flowGroup);
  }
  for (const f of fc.features.filter((f) => f.properties.layer === 'zone')) {
    const p = f.properties;
    const passes = p.pass_social || p.diff || [];
    const tip = textEl('span', (p.name || p.kind) + ': ' + (show.fc === 'difference' ? 'B - A passes per band ' : 'social passes per band ') + passes.map(trips).join(' / '));
    const style = { color: '#e03e8c', weight: 1, fillOpacity: 0.15, className: 'flow-zone' };
    if (f.geometry.type === 'Point') {
      const [lon, lat] = f.geometry.coordinates;
      L.circleMarker([lat, lon], { ...style, radius: 6 }).bindTooltip(tip).addTo(flowGroup);
    } else {
      L.geoJSON(f, { style: () => style }).bindTooltip(tip).addTo(flowGroup);
    }
  }
  const legend = $('flows-legend');
  legend.appendChild(textEl('div', show.label));
  for (const v of [max, max / 4, max / 16]) {
    const row = document.createElement('div');
    row.className = 'flow-key';
    const line = document.createElement('i');
    line.style.cssText = 'height:' + width(v, max).toFixed(1) + 'px;background:' + show.pos;
    row.append(line, textEl('span', trips(v) + ' trips'));
    legend.appendChild(row);
  }
  legend.dataset.edges = String(edges.length);
}

function showResult(r) {
  result = r;
  $('flows-show').querySelector('option[value=diff]').disabled = !r.difference;
  if (!r.difference && $('flows-show').value === 'diff') $('flows-show').value = 'social';
  drawFlows();
  if (flowGroup.getLayers().length) map.fitBounds(flowGroup.getBounds(), { padding: [20, 20] });
  const s = r.flows.meta.summary;
  const card = $('flows-summary');
  const head = textEl('div', s.routed + ' of ' + s.pairs + ' pairs routed; social routes ' +
    signed(s.increment_of_totals_pct, (x) => x.toFixed(1) + ' %') + ' longer in total', 'big');
  head.id = 'flows-head';
  card.replaceChildren(head);
  const rows = [
    ['trip-km', km(s.social.length_km), km(s.shortest.length_km)],
    ['in zone band 0-100 m', km(s.social.band_km[0]), km(s.shortest.band_km[0])],
    ['in zone band 100-200 m', km(s.social.band_km[1]), km(s.shortest.band_km[1])],
    ['in zone band 200-300 m', km(s.social.band_km[2]), km(s.shortest.band_km[2])],
    ['on main roads', km(s.social.main_road_km), km(s.shortest.main_road_km)],
    ['intersections passed', trips(s.social.intersections), trips(s.shortest.intersections)],
  ];
  textTable(card, 'flows-table', rows, [['', ''], ['social', 'social'], ['shortest', 'shortest']]);
  const failed = Object.entries(s.failed || {});
  if (failed.length) card.appendChild(textEl('p', 'without a route: ' + failed.map(([k, v]) => k + ' ' + v).join(', '), 'hint'));
  if (r.bad_rows && r.bad_rows.length) {
    const first = r.bad_rows[0];
    card.appendChild(textEl('p', r.bad_rows.length + ' input rows left out (row ' + first.row + ': ' + first.reason + ')', 'hint'));
  }
  if (r.difference) {
    const d = r.difference.meta;
    const rowsB = [
      ['trip-km', km(d.a.length_km), km(d.b.length_km), signed(d.diff.length_km, km)],
      ['in zone band 0-100 m', km(d.a.band_km[0]), km(d.b.band_km[0]), signed(d.diff.band_km[0], km)],
      ['on main roads', km(d.a.main_road_km), km(d.b.main_road_km), signed(d.diff.main_road_km, km)],
    ];
    card.appendChild(textEl('p', 'scenario B against A (social routes)', 'hint'));
    textTable(card, 'flows-compare-table', rowsB, [['', ''], ['A', ''], ['B', ''], ['B - A', '']]);
  }
  card.appendChild(textEl('p', s.boxes[0] + ' boxes for ' + s.boxes[1] + ' pairs (' + s.boxes[2] + ' pairs shared a box)', 'hint'));
  card.hidden = false;
}

/** Shows or hides the flow map. */
export function showFlowLayers(on) {
  showLayer(flowGroup, on);
}

export function initFlows() {
  $('flows-run').addEventListener('click', start);
  $('flows-cancel').addEventListener('click', cancel);
  $('flows-show').addEventListener('change', drawFlows);
  $('flows-file').addEventListener('change', () => {
    $('flows-sample').disabled = $('flows-file').files.length > 0;
  });
}

// For tests and debugging.
export const flowsState = { get job() { return current; }, get result() { return result; } };
