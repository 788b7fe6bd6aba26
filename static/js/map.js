// The Leaflet map (L is the global from static/leaflet/leaflet.js): Shyway's base and zone
// tiles, an optional external basemap (?basemap=URL_TEMPLATE&tiles=off), the initial view.
import { baseTilesUrl, HAZARD_TILES_URL } from './api.js';
import { esc } from './format.js';
import { state } from './state.js';
import { $, showError } from './ui.js';

const ATTRIBUTION_FALLBACK =
  'Map data © <a href="https://www.openstreetmap.org/copyright">OpenStreetMap contributors</a>, ODbL 1.0';
const params = new URLSearchParams(location.search);

export const map = L.map('map', { zoomControl: true, minZoom: 3, maxZoom: 20, preferCanvas: false });
map.attributionControl.setPrefix('<a href="https://leafletjs.com">Leaflet</a>');
// No view until /health says where the loaded city is (layers wait for it).
export const canvas = L.canvas({ padding: 0.3 });

const external = params.get('basemap');
export const externalLayer = external
  ? L.tileLayer(external, { maxZoom: 20, attribution: ATTRIBUTION_FALLBACK }).addTo(map)
  : null;
export const baseLayer = L.tileLayer(baseTilesUrl(state.profile), {
  maxZoom: 20,
  maxNativeZoom: 20,
  attribution: ATTRIBUTION_FALLBACK,
  className: 'shyway-base',
});
export const hazardLayer = L.tileLayer(HAZARD_TILES_URL, {
  maxZoom: 20,
  className: 'shyway-hazard',
  zIndex: 5,
});
let tileErrors = 0;
for (const layer of [baseLayer, hazardLayer]) {
  layer.on('tileerror', () => {
    tileErrors += 1;
    if (tileErrors === 3) showError('Map tiles fail to load from the service; the map may be incomplete.');
  });
}
if (!external || params.get('tiles') !== 'off') baseLayer.addTo(map);
hazardLayer.addTo(map);

// Once the user has moved the map, the city's answer does not move it again.
let moved = false;
map.on('mousedown keydown', () => (moved = true));

/** Adds or removes `layer`. */
export const showLayer = (layer, on) => (on ? map.hasLayer(layer) || layer.addTo(map) : map.removeLayer(layer));

export function setBaseProfile(profile) {
  baseLayer.setUrl(baseTilesUrl(profile));
}

/** The city's own attribution instead of the fallback; its first URL becomes a link. */
export function useAttribution(text) {
  map.attributionControl.removeAttribution(ATTRIBUTION_FALLBACK);
  const a = esc(text).replace(/(https?:\/\/[^\s<>"]+)/, '<a href="$1">$1</a>');
  baseLayer.options.attribution = a;
  map.attributionControl.addAttribution(a);
}

/** The view of ?view=lat,lon[,z], else `centre` at a zoom that reads the streets of `bounds`. */
export function setInitialView(centre, bounds) {
  const view = params.get('view');
  if (view) {
    const [lat, lon, z] = view.split(',').map(Number);
    map.setView([lat, lon], z || 15);
  } else if (!moved) {
    map.setView(centre, Math.max(14, Math.min(16, map.getBoundsZoom(bounds))));
  }
}

export function initLayerToggles() {
  $('layer-base').addEventListener('change', () => showLayer(baseLayer, $('layer-base').checked));
  $('layer-hazard').addEventListener('change', () => showLayer(hazardLayer, $('layer-hazard').checked));
}
