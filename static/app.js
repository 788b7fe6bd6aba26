// Shyway's browser map: Leaflet over Shyway's own tiles, routes, hazard layers, simulation.
// No external requests unless ?basemap=URL_TEMPLATE is given.
'use strict';

(function () {
  const ATTRIBUTION_FALLBACK =
    'Map data © <a href="https://www.openstreetmap.org/copyright">OpenStreetMap contributors</a>, ODbL 1.0';
  const params = new URLSearchParams(location.search);
  const $ = (id) => document.getElementById(id);
  // Everything taken from data goes into the page as text: textContent, or this escape for
  // the few strings Leaflet inserts as HTML (attribution).
  const esc = (s) =>
    String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));
  // A text-only element, for tooltips (Leaflet inserts a string tooltip as HTML).
  const textEl = (tag, text, className) => {
    const el = document.createElement(tag);
    el.textContent = text;
    if (className) el.className = className;
    return el;
  };
  // Fills `parent` with a table of text cells: `head` (optional, [text, class] pairs) and
  // `rows` of strings.
  function textTable(parent, id, rows, head) {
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

  // ---- errors and busy state -------------------------------------------------------------
  function showError(msg) {
    $('error-text').textContent = msg;
    $('error').hidden = false;
  }
  function clearError() {
    $('error').hidden = true;
    $('error-text').textContent = '';
  }
  $('error-close').addEventListener('click', clearError);
  let busyCount = 0;
  function busy(on) {
    busyCount += on ? 1 : -1;
    $('busy').hidden = busyCount <= 0;
  }

  // Fetches JSON; an API error becomes an Error whose message is the API's `message`.
  async function api(url, init) {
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
      throw new Error('HTTP ' + res.status + ' from ' + url.split('?')[0]);
    }
    if (body === null) throw new Error('Empty or invalid answer from ' + url.split('?')[0]);
    return body;
  }

  // ---- map ---------------------------------------------------------------------------------
  const map = L.map('map', { zoomControl: true, minZoom: 3, maxZoom: 20, preferCanvas: false });
  map.attributionControl.setPrefix('<a href="https://leafletjs.com">Leaflet</a>');
  // No view until /health says where the loaded city is (layers wait for it).
  const canvas = L.canvas({ padding: 0.3 });

  const state = {
    profile: $('profile').value,
    from: null,
    to: null,
    health: null,
    // The simulation's place: the city's default (from /health) or one clicked on the map.
    simAnchor: null,
    simDefault: null,
    example: ['lat,lon', 'lat,lon'],
  };

  const external = params.get('basemap');
  let externalLayer = null;
  if (external) {
    externalLayer = L.tileLayer(external, { maxZoom: 20, attribution: ATTRIBUTION_FALLBACK }).addTo(map);
  }
  function baseUrl() {
    return 'tiles/{z}/{x}/{y}.png?profile=' + encodeURIComponent(state.profile);
  }
  const baseLayer = L.tileLayer(baseUrl(), {
    maxZoom: 20,
    maxNativeZoom: 20,
    attribution: ATTRIBUTION_FALLBACK,
    className: 'shyway-base',
  });
  const hazardLayer = L.tileLayer('tiles/hazard/{z}/{x}/{y}.png', {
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

  // ---- the loaded city: name, extent, examples, attribution -------------------------------
  let moved = false;
  map.on('mousedown keydown', () => (moved = true));
  const ll4 = (lat, lon) => lat.toFixed(4) + ',' + lon.toFixed(4);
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
    state.example = [ll4(c.lat, c.lng), ll4(to.lat, to.lng)];
    $('from').placeholder = state.example[0];
    $('to').placeholder = state.example[1];
    const a = area.sim_anchor;
    state.simDefault = a && a.pos
      ? { ll: L.latLng(a.pos.lat, a.pos.lon), name: a.name, rule: a.rule, area: a.area_m2 }
      : { ll: c, name: null, rule: 'box_centre' };
    setSimAnchor(null);
    const view = params.get('view');
    if (view) {
      const [lat, lon, z] = view.split(',').map(Number);
      map.setView([lat, lon], z || 15);
    } else if (!moved) {
      // Centred where the network is densest, close enough in to read the streets.
      map.setView(c, Math.max(14, Math.min(16, map.getBoundsZoom(bounds))));
    }
  }
  api('health')
    .then((h) => {
      state.health = h;
      applyCity(h);
      if (h.attribution) {
        map.attributionControl.removeAttribution(ATTRIBUTION_FALLBACK);
        const a = esc(h.attribution).replace(/(https?:\/\/[^\s<>"]+)/, '<a href="$1">$1</a>');
        baseLayer.options.attribution = a;
        map.attributionControl.addAttribution(a);
      }
    })
    .catch((e) => {
      if (!map._loaded) map.fitWorld();
      showError('Cannot read /health: ' + e.message);
    });

  // ---- tabs --------------------------------------------------------------------------------
  for (const tab of document.querySelectorAll('.tab')) {
    tab.addEventListener('click', () => {
      for (const t of document.querySelectorAll('.tab')) {
        t.classList.toggle('active', t === tab);
        t.setAttribute('aria-selected', t === tab ? 'true' : 'false');
        $(t.dataset.view).hidden = t !== tab;
      }
      // Each view shows its own vector layers.
      const simView = tab.dataset.view === 'sim-view';
      const show = (layer, on) => (on ? map.hasLayer(layer) || layer.addTo(map) : map.removeLayer(layer));
      show(simGroup, simView);
      show(simMarker, simView && state.simAnchor !== null);
      show(routeGroup, !simView);
      for (const which of ['from', 'to']) show(markers[which], !simView && state[which] !== null);
      if (!simView) stop();
    });
  }

  // ---- origin, destination ---------------------------------------------------------------
  const fmt = (ll) => ll.lat.toFixed(5) + ',' + ll.lng.toFixed(5);
  function parseLatLon(s) {
    const m = String(s).trim().split(/[ ,;]+/).map(Number);
    if (m.length !== 2 || m.some((x) => !Number.isFinite(x))) return null;
    if (Math.abs(m[0]) > 90 || Math.abs(m[1]) > 180) return null;
    return L.latLng(m[0], m[1]);
  }
  const latLonHint = (which) =>
    'Type the ' + (which === 'from' ? 'origin' : 'destination') + ' as lat,lon, e.g. ' +
    state.example[which === 'from' ? 0 : 1];
  const pinIcon = (letter, color) =>
    L.divIcon({
      className: '',
      html:
        '<div style="width:24px;height:24px;border-radius:50%;background:' + color +
        ';border:2px solid #fff;box-shadow:0 1px 4px rgba(0,0,0,.5);color:#fff;font:bold 12px/20px sans-serif;text-align:center">' +
        letter + '</div>',
      iconSize: [24, 24],
      iconAnchor: [12, 12],
    });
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
      $(which).value = fmt(ll);
    } else {
      if (map.hasLayer(m)) map.removeLayer(m);
      $(which).value = '';
    }
  }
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
  map.on('click', (e) => {
    if ($('route-view').hidden) {
      if (!$('sim-view').hidden) setSimAnchor(e.latlng);
      return;
    }
    if (!state.from || (state.from && state.to)) {
      if (state.from && state.to) clearRoutes();
      setPoint('from', e.latlng);
      setPoint('to', null);
    } else {
      setPoint('to', e.latlng);
      findRoutes();
    }
  });

  // ---- hyperparameters -----------------------------------------------------------------
  const sliderIds = ['haz0', 'haz1', 'haz2', 'pa', 'bc_max'];
  function showSlider(id) {
    const out = document.querySelector('output[for="' + id + '"]');
    out.textContent = Number($(id).value).toFixed(2);
  }
  for (const id of sliderIds) {
    $(id).addEventListener('input', () => showSlider(id));
    showSlider(id);
  }
  $('preset').addEventListener('change', () => {
    $('sliders').disabled = $('preset').value !== 'custom';
  });
  function setSliders(p) {
    if (!p) return;
    const vals = { haz0: p.haz && p.haz[0], haz1: p.haz && p.haz[1], haz2: p.haz && p.haz[2], pa: p.pa, bc_max: p.bc_max };
    for (const id of sliderIds) {
      if (typeof vals[id] === 'number') {
        $(id).value = vals[id];
        showSlider(id);
      }
    }
  }
  function hazardQuery() {
    if ($('preset').value !== 'custom') return 'preset=' + encodeURIComponent($('preset').value);
    const v = (id) => Number($(id).value);
    return 'haz=' + [v('haz0'), v('haz1'), v('haz2')].join(',') + '&pa=' + v('pa') + '&bc_max=' + v('bc_max');
  }
  $('profile').addEventListener('change', () => {
    state.profile = $('profile').value;
    baseLayer.setUrl(baseUrl());
    if (state.from && state.to) findRoutes();
    if ($('layer-bc').checked) loadBc();
  });

  // ---- routes ------------------------------------------------------------------------------
  const routeGroup = L.featureGroup().addTo(map);
  function clearRoutes() {
    routeGroup.clearLayers();
    $('comparison').hidden = true;
    $('comparison').replaceChildren();
  }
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

  const m = (x) => (x == null ? '–' : Math.round(x).toLocaleString('en') + ' m');
  const pct = (x) => (x == null ? '–' : (x >= 0 ? '+' : '') + x.toFixed(1) + ' %');

  let routeSeq = 0;
  async function findRoutes() {
    const seq = ++routeSeq;
    clearError();
    const q =
      'from=' + state.from.lat.toFixed(6) + ',' + state.from.lng.toFixed(6) +
      '&to=' + state.to.lat.toFixed(6) + ',' + state.to.lng.toFixed(6) +
      '&profile=' + encodeURIComponent(state.profile) + '&' + hazardQuery();
    busy(true);
    try {
      const fc = await api('route?' + q);
      if (seq !== routeSeq) return;
      drawRoutes(fc, q);
    } catch (e) {
      if (seq !== routeSeq) return;
      clearRoutes();
      showError((e.code ? e.code + ': ' : '') + e.message);
    } finally {
      busy(false);
    }
  }

  function drawRoutes(fc, q) {
    routeGroup.clearLayers();
    const by = {};
    for (const f of fc.features || []) by[f.properties.kind] = f;
    const sh = by.shortest, so = by.social;
    if (!sh || !so) throw new Error('the answer has no social/shortest routes');
    const ll = (f) => f.geometry.coordinates.map(([lon, lat]) => [lat, lon]);
    L.polyline(ll(sh), { color: '#fff', weight: 8, opacity: 0.8, className: 'route-halo' }).addTo(routeGroup);
    L.polyline(ll(sh), { color: '#d62728', weight: 5, dashArray: '10 7', className: 'route-shortest' })
      .bindTooltip('shortest route, ' + m(sh.properties.length_m), { sticky: true })
      .addTo(routeGroup);
    L.polyline(ll(so), { color: '#fff', weight: 8, opacity: 0.8, className: 'route-halo' }).addTo(routeGroup);
    L.polyline(ll(so), { color: '#1f6fd1', weight: 5, className: 'route-social' })
      .bindTooltip('social route, ' + m(so.properties.length_m), { sticky: true })
      .addTo(routeGroup);
    if (fc.meta && fc.meta.box) {
      const [w, s, e, n] = fc.meta.box;
      L.rectangle([[s, w], [n, e]], { color: '#555', weight: 1, dashArray: '4 4', fill: false, interactive: false, className: 'route-box' }).addTo(routeGroup);
    }
    map.fitBounds(L.featureGroup([L.polyline(ll(sh)), L.polyline(ll(so))]).getBounds(), { padding: [40, 40] });
    if (fc.meta && fc.meta.params) setSliders(fc.meta.params);

    const sp = so.properties, tp = sh.properties;
    const sx = sp.exposure || {}, tx = tp.exposure || {};
    const band = (x, i) => (x.band_m ? m(x.band_m[i]) : '–');
    const share = (x, p) => (x.main_road_m != null && p.length_m ? (100 * x.main_road_m / p.length_m).toFixed(0) + ' %' : '–');
    const inc = sp.increment_pct != null ? sp.increment_pct : fc.meta && fc.meta.increment_pct;
    const t = (fc.meta && fc.meta.timings_ms) || {};
    const sub = (fc.meta && fc.meta.subnetwork) || {};
    const rows = [
      ['length', m(sp.length_m), m(tp.length_m)],
      ['in zone band 0-100 m', band(sx, 0), band(tx, 0)],
      ['in zone band 100-200 m', band(sx, 1), band(tx, 1)],
      ['in zone band 200-300 m', band(sx, 2), band(tx, 2)],
      ['intersections passed', sx.intersections_passed ?? '–', tx.intersections_passed ?? '–'],
      ['on main roads', m(sx.main_road_m) + ' (' + share(sx, sp) + ')', m(tx.main_road_m) + ' (' + share(tx, tp) + ')'],
      ['summed BC', sx.bc_sum != null ? sx.bc_sum.toFixed(3) : '–', tx.bc_sum != null ? tx.bc_sum.toFixed(3) : '–'],
      ['cost (eq. 2)', m(sp.cost), m(tp.cost)],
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
    link.href = 'route.png?' + q;
    link.target = '_blank';
    link.rel = 'noopener';
    card.appendChild(link);
    $('comparison').hidden = false;
  }

  // ---- layer toggles ---------------------------------------------------------------------
  $('layer-base').addEventListener('change', () => {
    if ($('layer-base').checked) baseLayer.addTo(map);
    else map.removeLayer(baseLayer);
  });
  $('layer-hazard').addEventListener('change', () => {
    if ($('layer-hazard').checked) hazardLayer.addTo(map);
    else map.removeLayer(hazardLayer);
  });

  const bcGroup = L.layerGroup();
  function ramp(t) {
    t = Math.max(0, Math.min(1, t));
    const a = [255, 237, 160], b = [253, 141, 60], c = [128, 0, 38];
    const [p, q, f] = t <= 0.5 ? [a, b, t / 0.5] : [b, c, (t - 0.5) / 0.5];
    const k = (i) => Math.round(p[i] + (q[i] - p[i]) * f);
    return 'rgb(' + k(0) + ',' + k(1) + ',' + k(2) + ')';
  }
  const fix = (x, d) => (typeof x === 'number' ? x.toFixed(d) : '–');
  function edgeTip(p) {
    const el = document.createElement('span');
    el.appendChild(textEl('b', String(p.name || p.highway)));
    el.appendChild(document.createTextNode(' (' + p.highway + ', ' + p.length_m + ' m)'));
    el.appendChild(document.createElement('br'));
    el.appendChild(
      document.createTextNode(
        'score ' + fix(p.score, 3) + ' = HAZ ' + fix(p.haz, 2) + ' + PA ' + fix(p.pa, 2) +
          ' + BC ' + fix(p.bc, 3) + (p.ic ? ' + IC ' + fix(p.ic, 3) : '')
      )
    );
    return el;
  }
  let bcSeq = 0;
  async function loadBc() {
    const seq = ++bcSeq;
    const b = map.getBounds();
    const bbox = [b.getWest(), b.getSouth(), b.getEast(), b.getNorth()].map((x) => x.toFixed(5)).join(',');
    $('bc-status').textContent = 'loading betweenness of the view…';
    busy(true);
    try {
      const fc = await api('hazard-layer?bbox=' + bbox + '&profile=' + encodeURIComponent(state.profile) + '&' + hazardQuery());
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
      showError('Betweenness layer: ' + (e.code ? e.code + ': ' : '') + e.message + (e.code === 'TooBig' ? ' Zoom in.' : ''));
    } finally {
      busy(false);
    }
  }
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

  // ---- simulation --------------------------------------------------------------------------
  const simGroup = L.layerGroup().addTo(map);
  const simMarker = L.circleMarker([0, 0], {
    radius: 9,
    color: '#1f6fd1',
    weight: 3,
    fill: false,
    dashArray: '3 3',
    className: 'sim-anchor',
  });
  const cityName = () => (state.health && state.health.city) || 'the city';
  // The simulation's place: `ll`, or the city's default when null.
  function setSimAnchor(ll) {
    const d = state.simDefault;
    if (!ll && !d) return;
    const picked = !!ll;
    state.simAnchor = picked ? ll : d.ll;
    let label;
    if (picked) label = fmt(ll) + ' (picked on the map)';
    else if (d.rule === 'largest_shared_space')
      label =
        (d.name || 'an unnamed square') +
        (typeof d.area === 'number' ? ' (' + Math.round(d.area).toLocaleString('en') + ' m²)' : '') +
        ', the largest square where the shared spaces of ' + cityName() + ' cluster';
    else if (d.rule === 'densest_shared_spaces')
      label = (d.name || 'an unnamed shared space') + ', where the shared spaces of ' + cityName() + ' cluster';
    else if (d.rule === 'centre') label = 'the centre of the network (' + fmt(d.ll) + '), as the map has no shared space';
    else label = 'the middle of the map (' + fmt(d.ll) + ')';
    $('sim-place').textContent = label;
    $('sim-default').disabled = !picked;
    simMarker.setLatLng(state.simAnchor).unbindTooltip().bindTooltip(textEl('span', 'simulation here: ' + label));
    if (!$('sim-view').hidden && !map.hasLayer(simMarker)) simMarker.addTo(map);
  }
  $('sim-default').addEventListener('click', () => setSimAnchor(null));
  const sim = { agents: [], t: 0, end: 0, playing: false, speed: 1, last: null, dots: [] };
  const kindColor = (k, isPmd) =>
    k === 'pedestrian' ? '#2a7d2a' : k === 'type1' ? '#e08214' : k === 'type2' ? '#7b3294' : isPmd ? '#b2182b' : '#555';

  function anchorPair() {
    if (!state.simAnchor) throw new Error('the city is not loaded yet (no place to run the simulation)');
    return [state.simAnchor.lat, state.simAnchor.lng];
  }
  async function runSimulation() {
    clearError();
    stop();
    const file = $('sim-file').files[0];
    busy(true);
    try {
      let fc;
      if (file) {
        let scenario;
        try {
          scenario = JSON.parse(await file.text());
        } catch (e) {
          throw new Error('The scenario file is not JSON: ' + e.message);
        }
        if (scenario && typeof scenario === 'object' && !scenario.anchor) scenario.anchor = anchorPair();
        fc = await api('simulate', {
          method: 'POST',
          headers: { 'Content-Type': 'application/json' },
          body: JSON.stringify(scenario),
        });
      } else {
        const q =
          'preset=' + encodeURIComponent($('sim-preset').value) +
          '&pmd_type=' + encodeURIComponent($('sim-pmd').value) +
          '&model=' + encodeURIComponent($('sim-model').value) +
          '&anchor=' + anchorPair().map((x) => x.toFixed(6)).join(',');
        fc = await api('simulate?' + q);
      }
      loadSimulation(fc);
    } catch (e) {
      showError('Simulation: ' + (e.code ? e.code + ': ' : '') + e.message);
    } finally {
      busy(false);
    }
  }

  function loadSimulation(fc) {
    simGroup.clearLayers();
    sim.agents = [];
    sim.dots = [];
    const crs = fc.meta && fc.meta.crs;
    if (crs && crs.coordinates === 'local_metres') {
      throw new Error('the scenario has no anchor, so it cannot be placed on the map');
    }
    const bounds = L.latLngBounds([]);
    for (const f of fc.features || []) {
      const p = f.properties || {};
      const coords = (f.geometry.coordinates || []).map(([lon, lat]) => [lat, lon]);
      coords.forEach((c) => bounds.extend(c));
      const what = p.feature || (p.kind === 'obstacle' ? 'obstacle' : 'trajectory');
      if (what === 'obstacle') {
        L.polyline(coords, { color: '#111', weight: 4, className: 'sim-obstacle' }).addTo(simGroup);
      } else if (what === 'section') {
        L.polyline(coords, { color: '#444', weight: 2, dashArray: '3 4' }).addTo(simGroup);
      } else {
        const color = kindColor(p.kind, p.is_pmd);
        L.polyline(coords, { color, weight: 2, opacity: 0.45, className: 'sim-track' }).addTo(simGroup);
        const times = p.times && p.times.length === coords.length ? p.times : coords.map((_, i) => i * ((fc.meta && fc.meta.dt_s) || 0.1));
        const dot = L.circleMarker(coords[0], {
          radius: p.is_pmd ? 6 : 4,
          color: '#fff',
          weight: 1.5,
          fillColor: color,
          fillOpacity: 1,
          className: 'sim-agent',
        })
          .bindTooltip(
            textEl(
              'span',
              'agent ' + p.agent + ' (' + p.kind + (p.group != null ? ', group ' + p.group : '') + ')' +
                (typeof p.arrival_s === 'number' ? ', arrives at ' + p.arrival_s.toFixed(1) + ' s' : ', does not arrive')
            )
          )
          .addTo(simGroup);
        sim.agents.push({ coords, times, dot, arrival: p.arrival_s });
      }
    }
    sim.end = Math.max(0, ...sim.agents.map((a) => a.times[a.times.length - 1] || 0));
    sim.t = 0;
    $('sim-end').textContent = sim.end.toFixed(1);
    $('sim-scrub').max = String(sim.end);
    $('sim-scrub').disabled = false;
    $('sim-play').disabled = false;
    if (bounds.isValid()) map.fitBounds(bounds, { padding: [60, 60], maxZoom: 19 });
    showMetrics(fc.meta || {});
    setTime(0);
    play();
  }

  function positionAt(a, t) {
    const ts = a.times;
    if (t <= ts[0]) return a.coords[0];
    const n = ts.length - 1;
    if (t >= ts[n]) return a.coords[n];
    let lo = 0, hi = n;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid;
      else hi = mid;
    }
    const f = (t - ts[lo]) / (ts[hi] - ts[lo] || 1);
    const p = a.coords[lo], q = a.coords[hi];
    return [p[0] + (q[0] - p[0]) * f, p[1] + (q[1] - p[1]) * f];
  }
  function setTime(t) {
    sim.t = Math.max(0, Math.min(sim.end, t));
    for (const a of sim.agents) {
      a.dot.setLatLng(positionAt(a, sim.t));
      const done = a.arrival != null && sim.t >= a.arrival;
      a.dot.setStyle({ fillOpacity: done ? 0.3 : 1 });
    }
    $('sim-time').textContent = sim.t.toFixed(1);
    $('sim-scrub').value = String(sim.t);
  }
  function frame(now) {
    if (!sim.playing) return;
    if (sim.last != null) setTime(sim.t + ((now - sim.last) / 1000) * sim.speed);
    sim.last = now;
    if (sim.t >= sim.end) return stop();
    requestAnimationFrame(frame);
  }
  function play() {
    if (!sim.agents.length) return;
    if (sim.t >= sim.end) setTime(0);
    sim.playing = true;
    sim.last = null;
    $('sim-play').textContent = 'Pause';
    requestAnimationFrame(frame);
  }
  function stop() {
    sim.playing = false;
    $('sim-play').textContent = 'Play';
  }
  $('sim-run').addEventListener('click', runSimulation);
  $('sim-play').addEventListener('click', () => (sim.playing ? stop() : play()));
  $('sim-speed').addEventListener('change', () => (sim.speed = Number($('sim-speed').value)));
  $('sim-scrub').addEventListener('input', () => {
    stop();
    setTime(Number($('sim-scrub').value));
  });

  function showMetrics(meta) {
    const x = meta.metrics || {};
    const s = (v, d = 1, u = ' s') => (v == null ? '–' : Number(v).toFixed(d) + u);
    const rows = [
      ['model', meta.model || '–'],
      ['agents arrived', (x.arrived ?? '–') + ' of ' + (x.agents ?? '–')],
      ['end time (last arrival)', s(x.end_time_s)],
      ['PMD end time', s(x.pmd_end_time_s)],
      ['pedestrian end time', s(x.pedestrian_end_time_s)],
      ['mean travel time', s(x.mean_travel_time_s)],
      ['closest approach', x.closest_approach ? s(x.closest_approach.gap_m, 2, ' m gap') + ' (agents ' + x.closest_approach.agents.join(', ') + ')' : '–'],
      ['time below shy distance', s(x.time_below_shy_s, 1, ' agent-s')],
      ['stopped time', s(x.stopped_time_s, 1, ' agent-s')],
      ['time step', s(x.dt_s ?? meta.dt_s, 2)],
    ];
    if (x.closest_by_kinds) {
      for (const [k, v] of Object.entries(x.closest_by_kinds)) {
        rows.push(['closest ' + k, s(v && v.gap_m, 2, ' m gap')]);
      }
    }
    if (x.section && x.section.flow_agents_per_s != null) rows.push(['flow through section', s(x.section.flow_agents_per_s, 2, ' agents/s')]);
    if (x.spacing && x.spacing.mean_m != null) {
      rows.push(['sample spacing, mean', s(x.spacing.mean_m, 3, ' m')]);
      rows.push(['samples closer than 0.2 m', s(100 * x.spacing.fraction_below_0_2_m, 1, ' %')]);
    }
    $('sim-metrics').replaceChildren();
    textTable($('sim-metrics'), 'sim-metrics-table', rows);
    $('sim-metrics').hidden = false;
  }

  // For tests and debugging.
  window.shyway = { map, state, sim, baseLayer, hazardLayer, bcGroup, routeGroup, externalLayer, simMarker };
})();
