// What the panels share (window.shyway.state is this object).
export const state = {
  profile: document.getElementById('profile').value,
  from: null,
  to: null,
  health: null,
  // The simulation's place: the city's default (from /health) or one clicked on the map.
  simAnchor: null,
  simDefault: null,
  example: ['lat,lon', 'lat,lon'],
};
