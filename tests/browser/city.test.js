// The page on a city other than Milan: it must follow the loaded map (name, view, examples,
// the simulation's place) and never fall back to Milan. Starts its own services from
// SHYWAY_BIN (tests/browser/run.sh sets it) on a repo fixture, or on SHYWAY_CITY_MAP.
'use strict';

const { test, before, after } = require('node:test');
const assert = require('node:assert/strict');
const { spawn } = require('node:child_process');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { launch } = require('./chromium');

const ROOT = path.resolve(__dirname, '../..');
const BIN = process.env.SHYWAY_BIN;
const MAP = path.resolve(process.env.SHYWAY_CITY_MAP || path.join(ROOT, 'tests/fixtures/delhi_ina.osm.pbf'));
// The name the service makes from the file name: `delhi_ina.osm.pbf` -> `Delhi Ina`.
const DERIVED = path
  .basename(MAP)
  .replace(/\.osm\.pbf$|\.pbf$/, '')
  .split(/[_\-. ]+/)
  .filter(Boolean)
  .map((w) => w[0].toUpperCase() + w.slice(1))
  .join(' ');
const SHOTS = path.resolve(__dirname, '../../artifacts/browser');
const TAG = process.env.SHYWAY_CITY_TAG || 'city';
// A Milan coordinate pair as the page used to write it (45.46..,9.19..): lat 45.4x, lon 9.1x/9.2x.
const MILAN_PAIR = /45\.4\d*\s*,\s*9\.[12]\d*/;
const MILAN_QUERY = /45\.4\d*(%2C|,)9\.[12]/i;

const services = [];
let context;

// Starts `shyway serve` with `args` and resolves to its base URL.
function startService(args) {
  assert.ok(BIN, 'SHYWAY_BIN must point at the shyway binary (run tests/browser/run.sh)');
  const child = spawn(BIN, ['serve', '--listen', '127.0.0.1:0', ...args], {
    stdio: ['ignore', 'pipe', 'pipe'],
  });
  services.push(child);
  let log = '';
  child.stderr.on('data', (d) => (log = (log + d).slice(-4000)));
  return new Promise((resolve, reject) => {
    let out = '';
    const timer = setTimeout(() => reject(new Error('shyway did not listen within 120 s: ' + log)), 120000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = /shyway listening on (http:\/\/\S+)/.exec(out);
      if (m) {
        clearTimeout(timer);
        resolve(m[1].replace(/\/$/, ''));
      }
    });
    child.on('exit', (code) => {
      clearTimeout(timer);
      reject(new Error('shyway exited with ' + code + ': ' + log));
    });
  });
}

async function health(base) {
  const res = await fetch(base + '/health');
  assert.equal(res.status, 200);
  return res.json();
}

const inside = (bbox, lat, lon) => bbox[0] <= lon && lon <= bbox[2] && bbox[1] <= lat && lat <= bbox[3];
function metres(a, b) {
  const r = 6371009;
  const rad = Math.PI / 180;
  const x = (b.lon - a.lon) * rad * Math.cos(((a.lat + b.lat) / 2) * rad);
  const y = (b.lat - a.lat) * rad;
  return r * Math.hypot(x, y);
}

async function newPage() {
  const page = await context.newPage();
  page.requests = [];
  page.errors = [];
  page.on('request', (r) => page.requests.push(r.url()));
  page.on('pageerror', (e) => page.errors.push(String(e)));
  page.on('console', (m) => {
    if (m.type() === 'error' && !/Failed to load resource/.test(m.text())) page.errors.push(m.text());
  });
  return page;
}

async function settle(page) {
  await page.waitForFunction(() => !document.querySelector('.leaflet-zoom-anim'));
  await page
    .waitForFunction(() => document.querySelectorAll('img.leaflet-tile:not(.leaflet-tile-loaded)').length === 0, null, {
      timeout: 20000,
    })
    .catch(() => {});
  await page.waitForTimeout(300);
}

let base;
let h;
let page;

before(async () => {
  fs.mkdirSync(SHOTS, { recursive: true });
  context = await launch();
  base = await startService(['--map', MAP]);
  h = await health(base);
  page = await newPage();
});

after(async () => {
  if (context) await context.close();
  for (const child of services) child.kill('SIGTERM');
});

test('the page follows the loaded city: its name, its view, its examples, no Milan', async () => {
  assert.equal(h.city, DERIVED, 'display name made from the file name');
  const bbox = h.area.bbox;
  assert.ok(!inside(bbox, 45.4642, 9.19), `the test map ${MAP} must not be Milan`);
  await page.goto(base + '/', { waitUntil: 'load' });
  await page.waitForFunction((name) => document.title.includes(name), DERIVED, { timeout: 30000 });
  assert.equal(await page.textContent('#city-name'), DERIVED);
  assert.match(await page.textContent('#city'), new RegExp('^' + DERIVED + ' · type1'));
  await page.waitForFunction(() => document.querySelectorAll('.shyway-base img.leaflet-tile-loaded').length >= 4, null, {
    timeout: 30000,
  });
  const centre = await page.evaluate(() => window.shyway.map.getCenter());
  assert.ok(inside(bbox, centre.lat, centre.lng), `view centre ${JSON.stringify(centre)} in ${bbox}`);
  assert.ok(metres({ lat: centre.lat, lon: centre.lng }, h.area.centre) < 50, 'centred on the network');
  // The examples (placeholders, hints) are points of this city.
  for (const id of ['from', 'to']) {
    const [lat, lon] = (await page.getAttribute('#' + id, 'placeholder')).split(',').map(Number);
    assert.ok(inside(bbox, lat, lon), `${id} placeholder ${lat},${lon} in ${bbox}`);
  }
  await page.fill('#from', 'not a place');
  await page.dispatchEvent('#from', 'change');
  const hint = await page.textContent('#error-text');
  const [lat, lon] = hint.match(/e\.g\. (-?[\d.]+),(-?[\d.]+)/).slice(1).map(Number);
  assert.ok(inside(bbox, lat, lon), hint);
  await page.click('#error-close');
  await page.fill('#from', '');
  // No Milan coordinate anywhere in the page, and none asked of the service.
  const html = await page.content();
  assert.doesNotMatch(html, MILAN_PAIR);
  assert.doesNotMatch(await page.textContent('body'), /Duomo|Milan/);
  // The favicon is named by the page and served, also at the address browsers guess.
  const icon = await page.getAttribute('link[rel=icon]', 'href');
  for (const url of [base + '/' + icon, base + '/favicon.ico']) {
    const res = await fetch(url);
    assert.equal(res.status, 200, url);
    assert.match(res.headers.get('content-type'), /^image\/svg\+xml/, url);
    assert.match(await res.text(), /<svg/);
  }
  await settle(page);
  await page.screenshot({ path: path.join(SHOTS, TAG + '-01-loaded.png') });
});

test('the simulation runs at the city\'s largest shared space, or where the user clicks', async () => {
  const a = h.area.sim_anchor;
  assert.ok(inside(h.area.bbox, a.pos.lat, a.pos.lon), 'default anchor inside the city');
  await page.click('#tab-sim');
  const place = await page.textContent('#sim-place');
  if (a.name) assert.ok(place.includes(a.name), place);
  assert.equal(await page.isDisabled('#sim-default'), true);
  const runAt = async () => {
    const [req] = await Promise.all([
      page.waitForRequest((r) => r.url().includes('/simulate?')),
      page.click('#sim-run'),
    ]);
    await page.waitForSelector('#sim-metrics:not([hidden])', { timeout: 60000 });
    await page.waitForFunction(() => window.shyway.sim.agents.length > 0);
    const [lat, lon] = new URL(req.url()).searchParams.get('anchor').split(',').map(Number);
    return { lat, lon };
  };
  const at = await runAt();
  assert.ok(metres(at, a.pos) < 1, `ran at ${JSON.stringify(at)}, default ${JSON.stringify(a.pos)}`);
  // The agents are drawn there, and the map shows them there (not in Milan).
  const starts = await page.evaluate(() => window.shyway.sim.agents.map((x) => ({ lat: x.coords[0][0], lon: x.coords[0][1] })));
  for (const s of starts) assert.ok(metres(s, a.pos) < 300, `agent starts ${JSON.stringify(s)}`);
  await settle(page);
  const view = await page.evaluate(() => window.shyway.map.getCenter());
  assert.ok(metres({ lat: view.lat, lon: view.lng }, a.pos) < 300, `view ${JSON.stringify(view)}`);
  await page.screenshot({ path: path.join(SHOTS, TAG + '-02-simulation.png') });

  // A place picked on the map: 200 px north-west of the middle.
  await page.click('#sim-play'); // pause
  const box = await page.locator('#map').boundingBox();
  const click = { x: box.x + box.width / 2 - 200, y: box.y + box.height / 2 - 200 };
  const picked = await page.evaluate(({ x, y }) => {
    const m = window.shyway.map;
    const r = m.getContainer().getBoundingClientRect();
    const ll = m.containerPointToLatLng([x - r.left, y - r.top]);
    return { lat: ll.lat, lon: ll.lng };
  }, click);
  await page.mouse.click(click.x, click.y);
  assert.match(await page.textContent('#sim-place'), /picked on the map/);
  assert.equal(await page.isDisabled('#sim-default'), false);
  const at2 = await runAt();
  assert.ok(metres(at2, picked) < 2, `ran at ${JSON.stringify(at2)}, clicked ${JSON.stringify(picked)}`);
  const starts2 = await page.evaluate(() => window.shyway.sim.agents.map((x) => ({ lat: x.coords[0][0], lon: x.coords[0][1] })));
  for (const s of starts2) assert.ok(metres(s, picked) < 300, `agent starts ${JSON.stringify(s)}`);
  await page.click('#sim-default');
  assert.equal(await page.isDisabled('#sim-default'), true);
  const back = await page.evaluate(() => window.shyway.state.simAnchor);
  assert.ok(metres({ lat: back.lat, lon: back.lng }, a.pos) < 1);

  for (const url of page.requests) assert.doesNotMatch(decodeURIComponent(url), MILAN_QUERY, url);
  assert.deepEqual(page.errors, [], 'no script errors');
});

test('data is put into the page as text, never as markup', async () => {
  // A simulation answer whose strings are markup: agent kinds, model and metric names.
  const a = h.area.sim_anchor.pos;
  const evil = '<img src=x onerror="window.__injected=1">';
  const traj = (agent, kind) => ({
    type: 'Feature',
    properties: { agent, kind, is_pmd: false, times: [0, 1, 2], arrival_s: 2 },
    geometry: { type: 'LineString', coordinates: [0, 1, 2].map((i) => [a.lon + i * 1e-5, a.lat + agent * 1e-5]) },
  });
  const body = {
    type: 'FeatureCollection',
    features: [traj(0, evil), traj(1, 'pedestrian')],
    meta: {
      model: '<b id="injected-model">paper</b>',
      dt_s: 1,
      metrics: { agents: 2, arrived: '<i id="injected-arrived">2</i>', closest_by_kinds: { [evil]: { gap_m: 1 } } },
    },
  };
  await page.route('**/simulate?*', (route) =>
    route.fulfill({ status: 200, contentType: 'application/json', body: JSON.stringify(body) })
  );
  // The previous test's simulation may still be loaded (and may have two agents too): wait for
  // the answer above, then for agents that carry its arrival times.
  await Promise.all([page.waitForResponse((r) => r.url().includes('/simulate?')), page.click('#sim-run')]);
  await page.waitForFunction(
    () => window.shyway.sim.agents.length === 2 && window.shyway.sim.agents.every((x) => x.arrival === 2)
  );
  await page.unroute('**/simulate?*');
  const tips = await page.evaluate(() =>
    window.shyway.sim.agents.map((x) => {
      const c = x.dot.getTooltip().getContent();
      return typeof c === 'string' ? { html: c } : { text: c.textContent, imgs: c.querySelectorAll('img').length };
    })
  );
  assert.equal(tips[0].text, 'agent 0 (' + evil + '), arrives at 2.0 s');
  assert.equal(tips[0].imgs, 0);
  const metrics = await page.textContent('#sim-metrics');
  assert.ok(metrics.includes('<b id="injected-model">paper</b>'), metrics);
  assert.ok(metrics.includes('closest ' + evil), metrics);
  assert.equal(await page.locator('#injected-model, #injected-arrived, #sim-metrics img').count(), 0);
  // Open the tooltip too: what shows is the text.
  await page.evaluate(() => window.shyway.sim.agents[0].dot.openTooltip());
  assert.ok((await page.textContent('.leaflet-tooltip')).includes(evil));
  assert.equal(await page.evaluate(() => window.__injected), undefined);
});

test('the display name comes from the configuration, as text', async () => {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'shyway-city-'));
  const name = 'Test <City> & "Co"';
  const toml = path.join(dir, 'shyway.toml');
  fs.writeFileSync(toml, `map = ${JSON.stringify(MAP)}\ncity = ${JSON.stringify(name)}\n`);
  const url = await startService(['--config', toml]);
  assert.equal((await health(url)).city, name);
  const p = await newPage();
  await p.goto(url + '/', { waitUntil: 'load' });
  await p.waitForFunction((n) => document.title.includes(n), name, { timeout: 30000 });
  assert.equal(await p.textContent('#city-name'), name);
  assert.equal(await p.locator('city').count(), 0, 'no element made from the name');
  assert.deepEqual(p.errors, []);
  await p.close();
});
