// The hazard model's parameters (preset or sliders) and the betweenness layer of the view.
import { getHazardLayer } from './api.js';
import { fixed, textEl } from './format.js';
import { canvas, map } from './map.js';
import { state } from './state.js';
import { $, busy, errorText, showError } from './ui.js';

const sliderIds = ['haz0', 'haz1', 'haz2', 'pa', 'bc_max'];

function showSlider(id) {
  const out = document.querySelector('output[for="' + id + '"]');
  out.textContent = Number($(id).value).toFixed(2);
}

/** Moves the sliders to the parameters an answer used. */
export function setSliders(p) {
  if (!p) return;
  const vals = { haz0: p.haz && p.haz[0], haz1: p.haz && p.haz[1], haz2: p.haz && p.haz[2], pa: p.pa, bc_max: p.bc_max };
  for (const id of sliderIds) {
    if (typeof vals[id] === 'number') {
      $(id).value = vals[id];
      showSlider(id);
    }
  }
}

/** The hazard parameters as query parameters: the preset, or the sliders' values (on the
 * study's equation, whose scale the sliders have). */
export function hazardParams() {
  if ($('preset').value !== 'custom') return { preset: $('preset').value };
  const v = (id) => String(Number($(id).value));
  return {
    preset: 'study',
    haz: [v('haz0'), v('haz1'), v('haz2')].join(','),
    pa: v('pa'),
    bc_max: v('bc_max'),
  };
}

export const bcGroup = L.layerGroup();

// Light yellow to dark red.
function ramp(t) {
  t = Math.max(0, Math.min(1, t));
  const a = [255, 237, 160], b = [253, 141, 60], c = [128, 0, 38];
  const [p, q, f] = t <= 0.5 ? [a, b, t / 0.5] : [b, c, (t - 0.5) / 0.5];
  const k = (i) => Math.round(p[i] + (q[i] - p[i]) * f);
  return 'rgb(' + k(0) + ',' + k(1) + ',' + k(2) + ')';
}

function edgeTip(p) {
  const el = document.createElement('span');
  el.appendChild(textEl('b', String(p.name || p.highway)));
  el.appendChild(document.createTextNode(' (' + p.highway + ', ' + p.length_m + ' m)'));
  el.appendChild(document.createElement('br'));
  el.appendChild(
    document.createTextNode(
      'score ' + fixed(p.score, 3) + ' = HAZ ' + fixed(p.haz, 2) + ' + PA ' + fixed(p.pa, 2) +
        ' + BC ' + fixed(p.bc, 3) + (p.ic ? ' + IC ' + fixed(p.ic, 3) : '') +
        (p.road ? ' + road ' + fixed(p.road, 2) : '')
    )
  );
  return el;
}

// Only the latest request draws: an older answer arriving late is dropped.
let bcSeq = 0;
async function loadBc() {
  const seq = ++bcSeq;
  const b = map.getBounds();
  const bbox = [b.getWest(), b.getSouth(), b.getEast(), b.getNorth()].map((x) => x.toFixed(5)).join(',');
  $('bc-status').textContent = 'loading betweenness of the view…';
  busy(true);
  try {
    const fc = await getHazardLayer({ bbox, profile: state.profile, ...hazardParams() });
    if (seq !== bcSeq || !$('layer-bc').checked) return;
    bcGroup.clearLayers();
    const edges = fc.features.filter((f) => f.properties.layer === 'edge');
    const max = Math.max(1e-12, ...edges.map((f) => f.properties.bc));
    for (const f of edges) {
      const p = f.properties;
      L.polyline(f.geometry.coordinates.map(([lon, lat]) => [lat, lon]), {
        renderer: canvas,
        color: ramp(p.bc / max),
        weight: 3 + 4 * (p.bc / max),
        opacity: 0.9,
      })
        .bindTooltip(edgeTip(p), { sticky: true, className: 'edge-tip' })
        .addTo(bcGroup);
    }
    $('bc-max-label').textContent = max.toFixed(3);
    $('bc-legend').hidden = false;
    $('bc-status').textContent =
      edges.length + ' edges, sub-network ' + fc.meta.subnetwork.nodes + ' nodes' +
      (fc.meta.bc_ms != null ? ', BC in ' + Math.round(fc.meta.bc_ms) + ' ms' : '') + '. Hover an edge for its score.';
    if (!map.hasLayer(bcGroup)) bcGroup.addTo(map);
  } catch (e) {
    if (seq !== bcSeq) return;
    bcGroup.clearLayers();
    $('bc-status').textContent = '';
    showError('Betweenness layer: ' + errorText(e) + (e.code === 'TooBig' ? ' Zoom in.' : ''));
  } finally {
    busy(false);
  }
}

/** Reloads the betweenness layer when it is shown (the profile changed). */
export function refreshBc() {
  if ($('layer-bc').checked) loadBc();
}

export function initHazard() {
  for (const id of sliderIds) {
    $(id).addEventListener('input', () => showSlider(id));
    showSlider(id);
  }
  $('preset').addEventListener('change', () => {
    $('sliders').disabled = $('preset').value !== 'custom';
  });
  let bcTimer = null;
  map.on('moveend', () => {
    if (!$('layer-bc').checked) return;
    clearTimeout(bcTimer);
    bcTimer = setTimeout(loadBc, 400);
  });
  $('layer-bc').addEventListener('change', () => {
    if ($('layer-bc').checked) loadBc();
    else {
      bcSeq++;
      bcGroup.clearLayers();
      map.removeLayer(bcGroup);
      $('bc-legend').hidden = true;
      $('bc-status').textContent = '';
    }
  });
}
