// The route panel: origin and destination (map clicks, draggable markers, typed lat,lon),
// the social and shortest routes, and their comparison card.
import { getRoute, routePngUrl } from './api.js';
import { latLonText, metres, pct, textEl, textTable } from './format.js';
import { hazardParams, refreshBc, setSliders } from './hazard.js';
import { map, setBaseProfile, showLayer } from './map.js';
import { state } from './state.js';
import { $, busy, clearError, errorText, showError } from './ui.js';

export const routeGroup = L.featureGroup();

function parseLatLon(s) {
  const m = String(s).trim().split(/[ ,;]+/).map(Number);
  if (m.length !== 2 || m.some((x) => !Number.isFinite(x))) return null;
  if (Math.abs(m[0]) > 90 || Math.abs(m[1]) > 180) return null;
  return L.latLng(m[0], m[1]);
}
const latLonHint = (which) =>
  'Type the ' + (which === 'from' ? 'origin' : 'destination') + ' as lat,lon, e.g. ' +
  state.example[which === 'from' ? 0 : 1];

// Leaflet reuses the element as the icon (a string would be inserted as HTML).
function pinIcon(letter, color) {
  const pin = textEl('div', letter);
  pin.style.cssText =
    'width:24px;height:24px;border-radius:50%;background:' + color +
    ';border:2px solid #fff;box-shadow:0 1px 4px rgba(0,0,0,.5);color:#fff;font:bold 12px/20px sans-serif;text-align:center';
  return L.divIcon({ className: '', html: pin, iconSize: [24, 24], iconAnchor: [12, 12] });
}
const markers = {
  from: L.marker([0, 0], { draggable: true, icon: pinIcon('A', '#1a9850'), title: 'origin' }),
  to: L.marker([0, 0], { draggable: true, icon: pinIcon('B', '#333'), title: 'destination' }),
};

function setPoint(which, ll) {
  state[which] = ll;
  const m = markers[which];
  if (ll) {
    m.setLatLng(ll);
    if (!map.hasLayer(m)) m.addTo(map);
    $(which).value = latLonText(ll);
  } else {
    if (map.hasLayer(m)) map.removeLayer(m);
    $(which).value = '';
  }
}

function clearRoutes() {
  routeGroup.clearLayers();
  $('comparison').hidden = true;
  $('comparison').replaceChildren();
}

// Only the latest request draws: an older answer arriving late is dropped.
let routeSeq = 0;
async function findRoutes() {
  const seq = ++routeSeq;
  clearError();
  const at = (ll) => ll.lat.toFixed(6) + ',' + ll.lng.toFixed(6);
  const params = { from: at(state.from), to: at(state.to), profile: state.profile, ...hazardParams() };
  busy(true);
  try {
    const fc = await getRoute(params);
    if (seq !== routeSeq) return;
    drawRoutes(fc, params);
  } catch (e) {
    if (seq !== routeSeq) return;
    clearRoutes();
    showError(errorText(e));
  } finally {
    busy(false);
  }
}

function drawRoutes(fc, params) {
  routeGroup.clearLayers();
  const by = {};
  for (const f of fc.features || []) by[f.properties.kind] = f;
  const sh = by.shortest, so = by.social;
  if (!sh || !so) throw new Error('the answer has no social/shortest routes');
  const ll = (f) => f.geometry.coordinates.map(([lon, lat]) => [lat, lon]);
  L.polyline(ll(sh), { color: '#fff', weight: 8, opacity: 0.8, className: 'route-halo' }).addTo(routeGroup);
  L.polyline(ll(sh), { color: '#d62728', weight: 5, dashArray: '10 7', className: 'route-shortest' })
    .bindTooltip(textEl('span', 'shortest route, ' + metres(sh.properties.length_m)), { sticky: true })
    .addTo(routeGroup);
  L.polyline(ll(so), { color: '#fff', weight: 8, opacity: 0.8, className: 'route-halo' }).addTo(routeGroup);
  L.polyline(ll(so), { color: '#1f6fd1', weight: 5, className: 'route-social' })
    .bindTooltip(textEl('span', 'social route, ' + metres(so.properties.length_m)), { sticky: true })
    .addTo(routeGroup);
  if (fc.meta && fc.meta.box) {
    const [w, s, e, n] = fc.meta.box;
    L.rectangle([[s, w], [n, e]], { color: '#555', weight: 1, dashArray: '4 4', fill: false, interactive: false, className: 'route-box' }).addTo(routeGroup);
  }
  map.fitBounds(L.featureGroup([L.polyline(ll(sh)), L.polyline(ll(so))]).getBounds(), { padding: [40, 40] });
  if (fc.meta && fc.meta.params) setSliders(fc.meta.params);

  const sp = so.properties, tp = sh.properties;
  const sx = sp.exposure || {}, tx = tp.exposure || {};
  const band = (x, i) => (x.band_m ? metres(x.band_m[i]) : '–');
  const share = (x, p) => (x.main_road_m != null && p.length_m ? (100 * x.main_road_m / p.length_m).toFixed(0) + ' %' : '–');
  const inc = sp.increment_pct != null ? sp.increment_pct : fc.meta && fc.meta.increment_pct;
  const t = (fc.meta && fc.meta.timings_ms) || {};
  const sub = (fc.meta && fc.meta.subnetwork) || {};
  const rows = [
    ['length', metres(sp.length_m), metres(tp.length_m)],
    ['in zone band 0-100 m', band(sx, 0), band(tx, 0)],
    ['in zone band 100-200 m', band(sx, 1), band(tx, 1)],
    ['in zone band 200-300 m', band(sx, 2), band(tx, 2)],
    ['intersections passed', sx.intersections_passed ?? '–', tx.intersections_passed ?? '–'],
    ['on main roads', metres(sx.main_road_m) + ' (' + share(sx, sp) + ')', metres(tx.main_road_m) + ' (' + share(tx, tp) + ')'],
    ['summed BC', sx.bc_sum != null ? sx.bc_sum.toFixed(3) : '–', tx.bc_sum != null ? tx.bc_sum.toFixed(3) : '–'],
    ['cost (eq. 2)', metres(sp.cost), metres(tp.cost)],
  ];
  const card = $('comparison');
  const big = textEl('div', 'social route ' + pct(inc) + ' longer than the shortest', 'big');
  big.id = 'increment';
  card.replaceChildren(big);
  textTable(card, 'comparison-table', rows, [['', ''], ['social', 'social'], ['shortest', 'shortest']]);
  const num = (x, unit) => (typeof x === 'number' ? x.toFixed(0) + unit : '–');
  card.appendChild(
    textEl(
      'p',
      'sub-network ' + (sub.nodes ?? '?') + ' nodes, ' + (sub.edges ?? '?') + ' edges; ' +
        'betweenness ' + num(t.betweenness, ' ms') + (fc.meta && fc.meta.bc_cached ? ' (cached)' : '') +
        ', total ' + num(t.total, ' ms'),
      'hint'
    )
  );
  const link = textEl('a', 'figure (PNG) of this comparison');
  link.id = 'route-png';
  link.href = routePngUrl(params);
  link.target = '_blank';
  link.rel = 'noopener';
  card.appendChild(link);
  $('comparison').hidden = false;
}

/** A click on the map in the route view: the origin, then the destination (and the routes). */
export function routeClick(ll) {
  if (!state.from || (state.from && state.to)) {
    if (state.from && state.to) clearRoutes();
    setPoint('from', ll);
    setPoint('to', null);
  } else {
    setPoint('to', ll);
    findRoutes();
  }
}

/** Shows or hides the routes and the markers that are set. */
export function showRouteLayers(on) {
  showLayer(routeGroup, on);
  for (const which of ['from', 'to']) showLayer(markers[which], on && state[which] !== null);
}

export function initRoute() {
  for (const which of ['from', 'to']) {
    markers[which].on('dragend', () => {
      setPoint(which, markers[which].getLatLng());
      if (state.from && state.to) findRoutes();
    });
    $(which).addEventListener('change', () => {
      const v = $(which).value;
      if (!v.trim()) return setPoint(which, null);
      const ll = parseLatLon(v);
      if (!ll) return showError(latLonHint(which));
      setPoint(which, ll);
    });
  }
  $('profile').addEventListener('change', () => {
    state.profile = $('profile').value;
    setBaseProfile(state.profile);
    if (state.from && state.to) findRoutes();
    refreshBc();
  });
  routeGroup.addTo(map);
  $('clear-btn').addEventListener('click', () => {
    clearRoutes();
    setPoint('from', null);
    setPoint('to', null);
    clearError();
  });
  $('route-btn').addEventListener('click', () => {
    for (const which of ['from', 'to']) {
      const v = $(which).value;
      if (v.trim()) {
        const ll = parseLatLon(v);
        if (!ll) return showError(latLonHint(which));
        setPoint(which, ll);
      }
    }
    if (!state.from || !state.to) return showError('Set an origin and a destination first: click the map twice or type lat,lon.');
    findRoutes();
  });
}
