// The loaded city, from /health: its name, the view, the examples, the simulation's default
// place, the attribution. The page names no city of its own.
import { getHealth } from './api.js';
import { latLonShort } from './format.js';
import { map, setInitialView, useAttribution } from './map.js';
import { setSimAnchor } from './sim.js';
import { state } from './state.js';
import { $, showError } from './ui.js';

function applyCity(h) {
  const name = h.city || 'city';
  $('city-name').textContent = name;
  document.title = 'Shyway · ' + name + ': socially acceptable PMD routes and shared-space simulation';
  $('city').textContent = name + ' · ' + Object.keys(h.graphs || {}).join(', ');
  const g = h.graphs && (h.graphs[state.profile] || Object.values(h.graphs)[0]);
  const area = h.area || {};
  const bbox = area.bbox || (g && g.bbox);
  if (!bbox) return map.fitWorld();
  const [w, s, e, n] = bbox;
  const bounds = L.latLngBounds([s, w], [n, e]);
  const c = area.centre ? L.latLng(area.centre.lat, area.centre.lon) : bounds.getCenter();
  // Examples in the city: its centre, and a point a quarter of the way to the box's corner.
  const to = L.latLng(c.lat + 0.25 * (n - c.lat), c.lng + 0.25 * (e - c.lng));
  state.example = [latLonShort(c.lat, c.lng), latLonShort(to.lat, to.lng)];
  $('from').placeholder = state.example[0];
  $('to').placeholder = state.example[1];
  const a = area.sim_anchor;
  state.simDefault = a && a.pos
    ? { ll: L.latLng(a.pos.lat, a.pos.lon), name: a.name, rule: a.rule, area: a.area_m2 }
    : { ll: c, name: null, rule: 'box_centre' };
  setSimAnchor(null);
  // Centred where the network is densest.
  setInitialView(c, bounds);
}

export function loadCity() {
  return getHealth()
    .then((h) => {
      state.health = h;
      applyCity(h);
      if (h.attribution) useAttribution(h.attribution);
    })
    .catch((e) => {
      if (!map._loaded) map.fitWorld();
      showError('Cannot read /health: ' + e.message);
    });
}
