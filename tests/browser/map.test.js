// The map in a real browser: Debian's Chromium driven by playwright-core, against the
// running service at SHYWAY_URL (tests/browser/run.sh starts it).
'use strict';

const { test, before, after } = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const { launch } = require('./chromium');

const BASE = process.env.SHYWAY_URL;
const SHOTS = path.resolve(__dirname, '../../artifacts/browser');
const DUOMO = '45.46420,9.19000';
const LEONARDO = '45.47800,9.22700';

let context;
let page;
const tileStatus = [];
const consoleErrors = [];

before(async () => {
  assert.ok(BASE, 'SHYWAY_URL must be set (run tests/browser/run.sh)');
  fs.mkdirSync(SHOTS, { recursive: true });
  context = await launch();
  page = context.pages()[0] || (await context.newPage());
  page.on('response', (r) => {
    if (r.url().includes('/tiles/')) tileStatus.push([r.url(), r.status()]);
  });
  page.on('console', (m) => {
    if (m.type() === 'error') consoleErrors.push(m.text());
  });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
});

after(async () => {
  if (context) await context.close();
});

// Screenshots once the map has settled: animations done, tiles loaded.
async function shot(name) {
  await page.waitForFunction(() => !document.querySelector('.leaflet-zoom-anim'));
  await page
    .waitForFunction(
      () => document.querySelectorAll('img.leaflet-tile:not(.leaflet-tile-loaded)').length === 0,
      null,
      { timeout: 15000 }
    )
    .catch(() => {});
  await page.waitForTimeout(400);
  await page.screenshot({ path: path.join(SHOTS, name) });
}

test('the page loads centred on the data, with tiles and the ODbL attribution', async () => {
  await page.goto(BASE + '/', { waitUntil: 'load' });
  await page.waitForFunction(() => document.getElementById('city').textContent.includes('type1'));
  // Wait for the base layer's tiles of the fitted view.
  await page.waitForFunction(
    () => document.querySelectorAll('.shyway-base img.leaflet-tile-loaded').length >= 6,
    null,
    { timeout: 30000 }
  );
  await page.waitForFunction(
    () => document.querySelectorAll('.shyway-hazard img.leaflet-tile-loaded').length >= 6
  );
  await page.waitForLoadState('networkidle');
  const centre = await page.evaluate(() => window.shyway.map.getCenter());
  assert.ok(Math.abs(centre.lat - 45.46) < 0.1 && Math.abs(centre.lng - 9.19) < 0.1, JSON.stringify(centre));
  assert.ok(tileStatus.length >= 12, `${tileStatus.length} tile responses`);
  const bad = tileStatus.filter(([, s]) => s !== 200);
  assert.deepEqual(bad, [], 'every tile answered 200');
  // The tiles are real pictures: decoded images with a natural size of 256 px.
  const sizes = await page.$$eval('.shyway-base img.leaflet-tile-loaded', (imgs) =>
    imgs.map((i) => i.naturalWidth)
  );
  assert.ok(sizes.every((w) => w === 256), JSON.stringify(sizes));
  const attribution = await page.textContent('.leaflet-control-attribution');
  assert.match(attribution, /OpenStreetMap contributors/);
  assert.match(attribution, /ODbL/);
  assert.equal(await page.isVisible('#error'), false);
  await shot('01-loaded.png');
});

test('a route request draws both routes and the comparison', async () => {
  await page.fill('#from', DUOMO);
  await page.dispatchEvent('#from', 'change');
  await page.fill('#to', LEONARDO);
  await page.dispatchEvent('#to', 'change');
  await page.selectOption('#preset', 'table1-col2');
  await page.click('#route-btn');
  await page.waitForSelector('#comparison:not([hidden])', { timeout: 60000 });
  assert.equal(await page.locator('path.route-social').count(), 1);
  assert.equal(await page.locator('path.route-shortest').count(), 1);
  const inc = await page.textContent('#increment');
  assert.match(inc, /social route [+-]?\d+\.\d %/);
  const rows = await page.$$eval('#comparison-table tbody tr', (trs) =>
    trs.map((tr) => [...tr.children].map((td) => td.textContent))
  );
  const byName = Object.fromEntries(rows.map((r) => [r[0], r.slice(1)]));
  for (const k of ['length', 'in zone band 0-100 m', 'intersections passed', 'on main roads']) {
    assert.ok(byName[k], `row ${k}`);
  }
  const metres = (s) => Number(s.replace(/[^\d.]/g, ''));
  const [social, shortest] = byName.length.map(metres);
  assert.ok(shortest > 1500 && social >= shortest, `social ${social} vs shortest ${shortest}`);
  const href = await page.getAttribute('#route-png', 'href');
  assert.match(href, /^route\.png\?from=/);
  await shot('02-route.png');
});

test('layer toggles: zone bands off and on, betweenness edges with hover scores', async () => {
  assert.equal(await page.locator('.shyway-hazard').count(), 1);
  await page.uncheck('#layer-hazard');
  assert.equal(await page.locator('.shyway-hazard').count(), 0);
  await shot('03a-hazard-off.png');
  await page.check('#layer-hazard');
  assert.equal(await page.locator('.shyway-hazard').count(), 1);

  // Betweenness of the current view: zoom in on the Duomo so that the box is allowed.
  await page.evaluate(() => window.shyway.map.setView([45.4655, 9.19], 16, { animate: false }));
  await page.check('#layer-bc');
  await page.waitForFunction(() => /\d+ edges/.test(document.getElementById('bc-status').textContent), null, {
    timeout: 60000,
  });
  assert.equal(await page.isVisible('#bc-legend'), true);
  const edges = await page.evaluate(() => window.shyway.bcGroup.getLayers().length);
  assert.ok(edges > 50, `${edges} edges drawn`);
  // Hover the middle of one edge: its tooltip shows the hazard score.
  const pt = await page.evaluate(() => {
    const m = window.shyway.map;
    const size = m.getSize();
    const centre = m.containerPointToLatLng([size.x / 2, size.y / 2]);
    let best = null;
    for (const l of window.shyway.bcGroup.getLayers()) {
      const ll = l.getLatLngs();
      const mid = ll[Math.floor(ll.length / 2)];
      const a = ll[0];
      const p = L.latLng((a.lat + mid.lat) / 2, (a.lng + mid.lng) / 2);
      const d = p.distanceTo(centre);
      if (!best || d < best.d) best = { d, p: m.latLngToContainerPoint(ll.length > 2 ? mid : p) };
    }
    const r = m.getContainer().getBoundingClientRect();
    return { x: r.left + best.p.x, y: r.top + best.p.y };
  });
  await page.mouse.move(pt.x, pt.y);
  await page.waitForSelector('.leaflet-tooltip.edge-tip', { timeout: 5000 });
  assert.match(await page.textContent('.leaflet-tooltip.edge-tip'), /score \d\.\d{3} = HAZ/);
  await shot('03b-betweenness.png');
  await page.uncheck('#layer-bc');
  assert.equal(await page.evaluate(() => window.shyway.bcGroup.getLayers().length), 0);
});

test('a simulation runs and plays back', async () => {
  await page.click('#tab-sim');
  await page.selectOption('#sim-preset', 'five_with_group');
  await page.selectOption('#sim-pmd', 'type2');
  await page.click('#sim-run');
  await page.waitForSelector('#sim-metrics:not([hidden])', { timeout: 60000 });
  const agents = await page.locator('path.sim-agent').count();
  assert.ok(agents >= 2, `${agents} agents`);
  const end = Number(await page.textContent('#sim-end'));
  assert.ok(end > 1, `end ${end}`);
  const t0 = Number(await page.textContent('#sim-time'));
  const p0 = await page.evaluate(() => window.shyway.sim.agents.map((a) => a.dot.getLatLng()));
  await page.waitForTimeout(1200);
  const t1 = Number(await page.textContent('#sim-time'));
  const p1 = await page.evaluate(() => window.shyway.sim.agents.map((a) => a.dot.getLatLng()));
  assert.ok(t1 > t0, `time advances: ${t0} -> ${t1}`);
  assert.ok(p1.some((p, i) => p.lat !== p0[i].lat || p.lng !== p0[i].lng), 'agents move');
  assert.match(await page.textContent('#sim-metrics'), /end time/);
  await shot('04-simulation.png');
  // Pause holds the frame.
  await page.click('#sim-play');
  const tp = Number(await page.textContent('#sim-time'));
  await page.waitForTimeout(500);
  assert.equal(Number(await page.textContent('#sim-time')), tp);
});

test('the Network view runs a sampled batch, shows progress, the flow map and a comparison', async () => {
  await page.click('#tab-network');
  await page.fill('#flows-pairs', '40');
  await page.fill('#flows-min', '1');
  await page.fill('#flows-max', '3');
  await page.selectOption('#flows-profile', 'type2');
  await page.selectOption('#flows-preset', 'table1-col2');
  await page.selectOption('#flows-compare', 'table1-col1');
  await page.selectOption('#flows-bc', '50');
  const posted = page.waitForRequest((r) => r.method() === 'POST' && new URL(r.url()).pathname === '/flows');
  await page.click('#flows-run');
  assert.equal((await posted).postDataJSON().bc_percent, 50);
  // Progress shows while the job runs, then the summary.
  await page.waitForSelector('#flows-watch:not([hidden])', { timeout: 10000 });
  await page.waitForSelector('#flows-summary:not([hidden])', { timeout: 120000 });
  const status = await page.textContent('#flows-status');
  assert.match(status, /^done: 80 of 80 pairs routed/);
  assert.match(await page.textContent('#flows-head'), /of 40 pairs routed/);
  const edges = await page.evaluate(() => window.shyway.flowGroup.getLayers().length);
  assert.ok(edges > 20, `${edges} flow lines`);
  assert.match(await page.textContent('#flows-legend'), /trips on the social routes/);
  const widths = await page.$$eval('#flows-legend .flow-key i', (els) => els.map((e) => parseFloat(e.style.height)));
  assert.ok(widths.length === 3 && widths[0] > widths[2], JSON.stringify(widths));
  assert.ok(await page.isVisible('#flows-compare-table'));
  await shot('06-network.png');
  // Scenario B - A.
  await page.selectOption('#flows-show', 'diff');
  assert.match(await page.textContent('#flows-legend'), /scenario B - A/);
  await shot('07-network-diff.png');
  // A batch can be cancelled while it runs.
  await page.selectOption('#flows-compare', 'none');
  await page.selectOption('#flows-bc', '100');
  await page.fill('#flows-pairs', '5000');
  await page.click('#flows-run');
  await page.waitForSelector('#flows-cancel:not([disabled])');
  await page.click('#flows-cancel');
  await page.waitForFunction(() => document.getElementById('flows-status').textContent === 'cancelled');
  assert.equal(await page.isVisible('#error'), false);
});

test('a real place runs under shortest and social demand, drawn with its entrances and played back', async () => {
  await page.click('#tab-sim');
  await page.selectOption('#sim-source', 'place');
  assert.equal(await page.isVisible('#place-panel'), true);
  assert.equal(await page.isVisible('#preset-panel'), false);
  // The picker offers the city's shared spaces by name (GET /zones); a name typed without
  // case or accents finds its zone.
  await page.waitForFunction(() => document.querySelectorAll('#zone-list option').length > 5);
  const offered = await page.$$eval('#zone-list option', (os) => os.map((o) => o.value));
  assert.ok(offered.includes('Corso Vittorio Emanuele II'), JSON.stringify(offered));
  await page.fill('#place-zone', 'corso vittorio emanuele ii');
  await page.fill('#place-radius', '40');
  await page.fill('#place-duration', '60');
  await page.check('#place-routes');
  await page.click('#place-run-btn');
  await page.waitForSelector('#place-metrics:not([hidden])', { timeout: 120000 });
  const entrances = await page.locator('path.place-entrance').count();
  assert.ok(entrances >= 2, `${entrances} entrances`);
  const heads = await page.$$eval('#place-table th', (ths) => ths.map((t) => t.textContent));
  assert.deepEqual(heads.slice(1), ['shortest', 'social']);
  assert.match(await page.textContent('#place-metrics'), /PMD-pedestrian encounters below shy distance/);
  assert.match(await page.textContent('#place-metrics'), /post-encroachment time below 1 s/);
  assert.match(await page.textContent('#place-metrics'), /PMD speed inside\s*\d\.\d\d m\/s/);
  const end = Number(await page.textContent('#place-end'));
  assert.ok(end > 1, `end ${end}`);
  await page.click('#place-play');
  await page.waitForTimeout(1500);
  const t = Number(await page.textContent('#place-time'));
  assert.ok(t > 0, `time advances: ${t}`);
  const dots = await page.locator('path.place-ped, path.place-pmd').count();
  assert.ok(dots >= 1, `${dots} agents on the map`);
  await shot('08-place.png');
  await page.click('#place-play');
});

test('a polygon drawn on the map runs as a place', async () => {
  // a square of corners clicked around Corso Vittorio Emanuele II: 200 px at zoom 18 are about
  // 85 m, so streets cross its outline
  await page.evaluate(() => window.shyway.map.setView([45.4651, 9.1955], 18, { animate: false }));
  await page.fill('#place-zone', '');
  await page.uncheck('#place-routes');
  await page.selectOption('#place-shape', 'polygon');
  assert.equal(await page.isVisible('#place-at'), false);
  await page.click('#place-run-btn');
  assert.match(await page.textContent('#error'), /at least three corners/);
  const box = await page.locator('#map').boundingBox();
  const [cx, cy] = [box.x + box.width / 2, box.y + box.height / 2];
  for (const [dx, dy] of [[-100, -100], [100, -100], [100, 100], [-100, 100]]) await page.mouse.click(cx + dx, cy + dy);
  assert.equal(await page.textContent('#place-corners'), '4 corners');
  assert.equal(await page.locator('path.place-draft').count(), 1);
  const posted = page.waitForRequest((r) => r.url().endsWith('/simulate/place') && r.method() === 'POST');
  await page.click('#place-run-btn');
  const body = JSON.parse((await posted).postData());
  assert.equal(body.place.polygon.type, 'Polygon');
  assert.equal(body.place.polygon.coordinates[0].length, 5, 'closed ring of four corners');
  assert.equal(body.place.point, undefined);
  const outlineName = () => window.shyway.place.data?.fc.features.find((f) => f.properties.role === 'outline')?.properties.name;
  await page.waitForFunction(() => !document.getElementById('error').hidden || window.shyway.place.data?.fc.features.some((f) => f.properties.name === 'polygon'), null, { timeout: 120000 });
  assert.equal(await page.isVisible('#error'), false, await page.textContent('#error'));
  assert.equal(await page.evaluate(outlineName), 'polygon');
  assert.ok((await page.locator('path.place-entrance').count()) >= 1, 'entrances where streets cross the polygon');
  await shot('09-place-polygon.png');
  await page.click('#place-clear');
  assert.equal(await page.locator('path.place-draft').count(), 0);
  await page.selectOption('#place-shape', 'disc');
  await page.selectOption('#sim-source', 'preset');
  assert.equal(await page.isVisible('#preset-panel'), true);
});

test('an API error is shown as a readable message', async () => {
  await page.click('#tab-route');
  await page.fill('#from', DUOMO);
  await page.dispatchEvent('#from', 'change');
  await page.fill('#to', '44.40,8.93'); // the sea off Genoa, far from Milan's network
  await page.dispatchEvent('#to', 'change');
  await page.click('#route-btn');
  await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
  const text = await page.textContent('#error-text');
  assert.match(text, /^NoSegment: /);
  assert.ok(text.length > 25, text);
  // The map is still there, not blank.
  assert.ok((await page.locator('.shyway-base img.leaflet-tile-loaded').count()) > 0);
  await shot('05-error.png');
  assert.deepEqual(
    consoleErrors.filter((e) => !/Failed to load resource/.test(e)),
    [],
    'no script errors'
  );
});
