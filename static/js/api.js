// The service's HTTP API: URLs built with URLSearchParams, JSON answers, errors decoded.

/** `path`, with `params` (an object or [key, value] pairs) as its query string. */
export function apiUrl(path, params) {
  const q = new URLSearchParams(params || {}).toString();
  return q ? path + '?' + q : path;
}

// An API error becomes an Error whose message is the API's `message`, with its `code`.
async function api(path, params, init) {
  const url = apiUrl(path, params);
  let res;
  try {
    res = await fetch(url, init);
  } catch (e) {
    throw new Error('The service cannot be reached (' + e.message + ').');
  }
  const text = await res.text();
  let body = null;
  try {
    body = text ? JSON.parse(text) : null;
  } catch (_) {
    /* not JSON */
  }
  if (!res.ok) {
    if (body && body.message) {
      const err = new Error(body.message);
      err.code = body.code;
      throw err;
    }
    throw new Error('HTTP ' + res.status + ' from ' + path);
  }
  if (body === null) throw new Error('Empty or invalid answer from ' + path);
  return body;
}

export const getHealth = () => api('health');
export const getRoute = (params) => api('route', params);
export const routePngUrl = (params) => apiUrl('route.png', params);
export const getHazardLayer = (params) => api('hazard-layer', params);
export const getZones = (params) => api('zones', params);
export const simulatePreset = (params) => api('simulate', params);
export const simulateScenario = (scenario) =>
  api('simulate', null, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(scenario),
  });
export const baseTilesUrl = (profile) => 'tiles/{z}/{x}/{y}.png?' + new URLSearchParams({ profile });
export const HAZARD_TILES_URL = 'tiles/hazard/{z}/{x}/{y}.png';
const jsonPost = (body) => ({
  method: 'POST',
  headers: { 'Content-Type': 'application/json' },
  body: JSON.stringify(body),
});
export const postFlows = (body) => api('flows', null, jsonPost(body));
export const getFlows = (id) => api('flows/' + encodeURIComponent(id));
export const cancelFlows = (id) => api('flows/' + encodeURIComponent(id), null, { method: 'DELETE' });
export const simulatePlace = (body) => api('simulate/place', null, jsonPost(body));
