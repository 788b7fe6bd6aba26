// Number and text formatting, and the page's only ways of putting data into the DOM: as text.

// For the few strings Leaflet inserts as HTML (attribution); everything else uses textEl.
export const esc = (s) =>
  String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));

/** A new `tag` element holding `text` as text (Leaflet inserts a string tooltip as HTML). */
export function textEl(tag, text, className) {
  const el = document.createElement(tag);
  el.textContent = text;
  if (className) el.className = className;
  return el;
}

/** Appends to `parent` a table of text cells: `head` (optional, [text, class] pairs), `rows` of strings. */
export function textTable(parent, id, rows, head) {
  const table = document.createElement('table');
  table.id = id;
  if (head) {
    const tr = table.createTHead().insertRow();
    for (const [text, cls] of head) tr.appendChild(textEl('th', text, cls));
  }
  const body = table.createTBody();
  for (const r of rows) {
    const tr = body.insertRow();
    for (const cell of r) tr.appendChild(textEl('td', String(cell)));
  }
  parent.appendChild(table);
  return table;
}

export const metres = (x) => (x == null ? '–' : Math.round(x).toLocaleString('en') + ' m');
export const pct = (x) => (x == null ? '–' : (x >= 0 ? '+' : '') + x.toFixed(1) + ' %');
export const fixed = (x, d) => (typeof x === 'number' ? x.toFixed(d) : '–');
/** `lat,lon` of a Leaflet LatLng, 5 decimals (what the inputs show). */
export const latLonText = (ll) => ll.lat.toFixed(5) + ',' + ll.lng.toFixed(5);
/** `lat,lon`, 4 decimals (the examples). */
export const latLonShort = (lat, lon) => lat.toFixed(4) + ',' + lon.toFixed(4);
