#!/usr/bin/env python3
"""Routes, times and exposure across the real cities (Porto, Porto Alegre, São Paulo,
Helsinki, Delhi Hauz Khas and the embedded Milan).

For each city the script:

 1. starts `BIN serve --map OSM/<city>.osm.pbf --listen 127.0.0.1:0` with the zones the
    map's tags give (Milan: the embedded city, whose zones come from the embedded
    milan-zones.geojson, not from tags), and records from /health the zones by kind and by
    tag and the start-up time (spawn to "listening", and /health load_ms);
 2. asks one cold /hazard-layer (type1) over a 1.5 km box around /health area.centre
    (else the centre of the type2 graph's bbox), then the same box again (warm);
 3. samples N origin-destination pairs (seeded per city, straight-line 2-5 km apart, both
    ends inside the type2 graph's bbox shrunk by 15 % -- each side moved in by 7.5 % of
    the box -- see "pair distance" below), and asks GET /route?profile=type2 for each
    twice: the first ask is the cold time, the second ask of the same URL the warm time.
    Pairs answering 4xx are skipped and counted by code. From the first answer it keeps
    the exposure of the social route (features[0]) and of the shortest (features[1]),
    meta.increment_pct and meta.detour_cap;
 4. restarts the city with no zones (`--zones` an empty FeatureCollection) and repeats
    2 and 3 for the same pairs (times only);
 5. for a few pairs where the social route has MORE inner-band (band_m[0]) or main-road
    metres than the shortest, asks /hazard-layer?profile=type2 over the pair's box and
    counts the inner-band edges (HAZ = the first band's score) on each route, to tell
    "more metres but fewer penalised edges" (equation 2 charges score x L_sp once per
    edge, whatever its length) from other causes.

Pair distance: when the shrunk box cannot hold a 2 km pair (its diagonal is under
2.2 km, e.g. the Helsinki and Hauz Khas extracts), the script says so and samples pairs
between 40 % and 90 % of that diagonal instead; the table shows the range used.

Only 127.0.0.1 is contacted; every loop is bounded; one server runs at a time and every
server started is stopped (SIGTERM, then SIGKILL) before the next one starts.

  python3 tests/load/cities.py --bin /tmp/shyway-new --osm ../shared/osm --pairs 100 \\
      --out docs/cities.md [--raw /tmp/cities.json] [--cities porto,helsinki]

Standard library only.
"""

import argparse
import datetime
import json
import math
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

CITIES = [
    ("porto", "Porto"),
    ("porto_alegre", "Porto Alegre"),
    ("sao_paulo", "São Paulo"),
    ("helsinki", "Helsinki"),
    ("delhi_hauz_khas", "Delhi Hauz Khas"),
    ("milan", "Milan (embedded)"),
]
SHRINK = 0.15
MIN_M, MAX_M = 2000.0, 5000.0
HAZARD_BOX_M = 1500.0
TIMEOUT_S = 120.0
START_TIMEOUT_S = 180.0
EQ_M = 0.5  # metres: differences below this count as equal
DIAG_PAIRS = 5  # "more" pairs per city examined edge by edge


def haversine(a, b):
    (la1, lo1), (la2, lo2) = a, b
    p1, p2 = math.radians(la1), math.radians(la2)
    dp, dl = p2 - p1, math.radians(lo2 - lo1)
    h = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * 6371008.8 * math.asin(math.sqrt(h))


def pct(xs, q):
    """Nearest-rank percentile (q in 0..100); None for no data."""
    if not xs:
        return None
    s = sorted(xs)
    k = max(0, min(len(s) - 1, math.ceil(q / 100.0 * len(s)) - 1))
    return s[k]


def med(xs):
    return statistics.median(xs) if xs else None


class Service:
    """One `shyway serve` on a free loopback port; output goes to a file."""

    def __init__(self, binary, osm_path=None, zones=None):
        self.dir = tempfile.mkdtemp(prefix="shyway-cities-")
        self.log = os.path.join(self.dir, "serve.log")
        args = [binary, "serve", "--listen", "127.0.0.1:0"]
        if osm_path:
            args += ["--map", osm_path]
        if zones:
            args += ["--zones", zones]
        self.args = args
        t0 = time.monotonic()
        with open(self.log, "wb") as out:
            self.proc = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT,
                                         stdin=subprocess.DEVNULL)
        self.base = None
        while time.monotonic() - t0 < START_TIMEOUT_S:
            with open(self.log, "rb") as f:
                text = f.read().decode("utf-8", "replace")
            m = re.search(r"shyway listening on (http://127\.0\.0\.1:\d+)", text)
            if m:
                self.base = m.group(1)
                break
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        self.startup_s = time.monotonic() - t0
        if not self.base:
            self.stop()
            raise RuntimeError(f"service did not start: {' '.join(args)}\n{text[-2000:]}")

    def get(self, path):
        """(status, seconds, parsed JSON or None)."""
        t0 = time.monotonic()
        try:
            with urllib.request.urlopen(self.base + path, timeout=TIMEOUT_S) as r:
                body = r.read()
                status = r.status
        except urllib.error.HTTPError as e:
            body, status = e.read(), e.code
        except Exception as e:  # timeout, reset
            return ("error:" + type(e).__name__), time.monotonic() - t0, None
        dt = time.monotonic() - t0
        try:
            data = json.loads(body)
        except ValueError:
            data = None
        return status, dt, data

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)


def sample_pairs(bbox, n, seed):
    min_lon, min_lat, max_lon, max_lat = bbox
    w, h = max_lon - min_lon, max_lat - min_lat
    box = (min_lon + w * SHRINK / 2, min_lat + h * SHRINK / 2,
           max_lon - w * SHRINK / 2, max_lat - h * SHRINK / 2)
    diag = haversine((box[1], box[0]), (box[3], box[2]))
    lo, hi, note = MIN_M, MAX_M, ""
    if diag < MIN_M * 1.1:
        lo, hi = 0.4 * diag, 0.9 * diag
        note = (f"shrunk box diagonal {diag / 1000:.2f} km cannot hold 2-5 km pairs; "
                f"used {lo / 1000:.2f}-{hi / 1000:.2f} km")
    rng = random.Random(seed)
    pairs = []
    for _ in range(n * 2000):  # bounded rejection sampling
        if len(pairs) >= n:
            break
        a = (rng.uniform(box[1], box[3]), rng.uniform(box[0], box[2]))
        b = (rng.uniform(box[1], box[3]), rng.uniform(box[0], box[2]))
        d = haversine(a, b)
        if lo <= d <= hi:
            pairs.append((a, b, d))
    if len(pairs) < n:
        note += f"; only {len(pairs)} pairs found"
    return pairs, (lo, hi), note.strip("; ")


def route_url(a, b):
    return (f"/route?from={a[0]:.6f},{a[1]:.6f}&to={b[0]:.6f},{b[1]:.6f}"
            f"&profile=type2")


def box_around(lat, lon, side_m):
    dlat = side_m / 2 / 111320.0
    dlon = side_m / 2 / (111320.0 * math.cos(math.radians(lat)))
    return (lon - dlon, lat - dlat, lon + dlon, lat + dlat)


def bbox_q(b):
    return ",".join(f"{x:.6f}" for x in b)


def hazard_centre(health):
    c = (health.get("area") or {}).get("centre")
    if c:
        return c["lat"], c["lon"], "area.centre"
    b = health["graphs"]["type2"]["bbox"]
    return (b[1] + b[3]) / 2, (b[0] + b[2]) / 2, "type2 bbox centre"


def zones_summary(health):
    z = health.get("zones") or {}
    out = {"source": z.get("source"),
           "kinds": {k: z.get(k) for k in ("shared_spaces", "intersections",
                                             "charging_stations") if k in z},
           "by_tag": z.get("by_tag") or []}
    return out


def run_city(binary, key, name, osm_dir, n, seed, empty_zones, log):
    osm_path = None if key == "milan" else os.path.join(osm_dir, key + ".osm.pbf")
    res = {"key": key, "name": name}
    runs = {}
    pairs = None
    for mode in ("zones", "nozones"):
        svc = Service(binary, osm_path, empty_zones if mode == "nozones" else None)
        try:
            r = {"startup_s": svc.startup_s, "args": svc.args[1:]}
            st, _, health = svc.get("/health")
            r["health_status"] = st
            r["load_ms"] = health.get("load_ms")
            r["zones"] = zones_summary(health)
            r["graphs"] = {p: {k: g.get(k) for k in ("bbox", "nodes", "edges",
                                                     "total_length_km")}
                           for p, g in health["graphs"].items()}
            if pairs is None:
                pairs, prange, pnote = sample_pairs(health["graphs"]["type2"]["bbox"],
                                                    n, seed)
                res["pairs"] = pairs
                res["pair_range_m"] = prange
                res["pair_note"] = pnote
            lat, lon, src = hazard_centre(health)
            hb = box_around(lat, lon, HAZARD_BOX_M)
            hurl = f"/hazard-layer?bbox={bbox_q(hb)}&profile=type1"
            s1, t1, d1 = svc.get(hurl)
            s2, t2, _ = svc.get(hurl)
            r["hazard"] = {"centre": [lat, lon], "centre_from": src, "status": s1,
                           "cold_s": t1, "warm_s": t2, "warm_status": s2,
                           "features": len(d1.get("features", [])) if isinstance(d1, dict)
                           else None}
            per = []
            codes = {}
            for i, (a, b, d) in enumerate(pairs):
                url = route_url(a, b)
                sc, tc, dc = svc.get(url)
                rec = {"i": i, "status": sc, "cold_s": tc}
                if sc != 200:
                    label = str(sc)
                    if isinstance(dc, dict) and dc.get("code"):
                        rec["code"] = dc.get("code")
                        label += " " + dc["code"]
                    codes[label] = codes.get(label, 0) + 1
                    per.append(rec)
                    continue
                sw, tw, _ = svc.get(url)
                rec.update(warm_s=tw, warm_status=sw)
                meta = dc.get("meta", {})
                rec["bc_cached"] = meta.get("bc_cached")
                rec["timings_ms"] = meta.get("timings_ms")
                if mode == "zones":
                    soc, sho = dc["features"][0]["properties"], dc["features"][1]["properties"]
                    rec["social"] = {k: soc.get(k) for k in ("length_m", "cost", "exposure")}
                    rec["shortest"] = {k: sho.get(k) for k in ("length_m", "cost", "exposure")}
                    rec["same_path"] = soc.get("node_ids") == sho.get("node_ids")
                    rec["social_nodes"] = soc.get("node_ids")
                    rec["shortest_nodes"] = sho.get("node_ids")
                    rec["increment_pct"] = meta.get("increment_pct")
                    rec["detour_cap"] = meta.get("detour_cap")
                    rec["lsp_m"] = meta.get("lsp_m")
                    rec["box"] = meta.get("box")
                    rec["haz_params"] = (meta.get("params") or {}).get("haz")
                per.append(rec)
                if (i + 1) % 20 == 0:
                    log(f"  {name} [{mode}] {i + 1}/{len(pairs)} pairs")
            r["pairs"] = per
            r["codes"] = codes
            if mode == "zones":
                r["diag"] = diagnose(svc, pairs, per)
        finally:
            svc.stop()
        runs[mode] = r
        log(f"  {name} [{mode}] done: start {r['startup_s']:.1f}s, "
            f"{sum(1 for p in r['pairs'] if p['status'] == 200)}/{len(pairs)} routed, "
            f"4xx/other {r['codes']}")
    res["runs"] = runs
    return res


def more_inner(rec):
    s, h = rec["social"]["exposure"], rec["shortest"]["exposure"]
    return s["band_m"][0] - h["band_m"][0] > EQ_M


def more_main(rec):
    s, h = rec["social"]["exposure"], rec["shortest"]["exposure"]
    return s["main_road_m"] - h["main_road_m"] > EQ_M


def more_pair(rec):
    return more_inner(rec) or more_main(rec)


def diagnose(svc, pairs, per):
    """For a few "more" pairs: inner-band edges on each route from a type2 hazard layer."""
    out = []
    ok = [r for r in per if r.get("status") == 200]
    chosen = [r for r in ok if more_inner(r)][:DIAG_PAIRS]
    chosen += [r for r in ok if more_main(r) and not more_inner(r)][:DIAG_PAIRS]
    for rec in chosen:
        # the route's own sub-network box (meta.box), so edges and BC match the route
        box = rec.get("box")
        if not box:
            continue
        st, _, data = svc.get(f"/hazard-layer?bbox={bbox_q(box)}&profile=type2")
        if st != 200 or not isinstance(data, dict):
            out.append({"i": rec["i"], "status": st})
            continue
        haz0 = (rec.get("haz_params") or [0.2])[0]
        edge = {}
        for f in data.get("features", []):
            p = f.get("properties", {})
            if p.get("layer") != "edge":
                continue
            k = (p.get("u"), p.get("v"))
            # parallel edges: keep the shortest, as a search would
            if k not in edge or p.get("length_m", 0) < edge[k].get("length_m", 0):
                edge[k] = p

        def count(nodes):
            c = {"edges": 0, "inner_edges": 0, "inner_m": 0.0, "main_edges": 0,
                 "main_m": 0.0, "main_bc": 0.0, "other_bc": 0.0,
                 "missing": 0, "max_inner_edge_m": 0.0}
            for u, v in zip(nodes, nodes[1:]):
                p = edge.get((u, v)) or edge.get((v, u))
                c["edges"] += 1
                if p is None:
                    c["missing"] += 1
                    continue
                if abs(p.get("haz", 0) - haz0) < 1e-9:
                    c["inner_edges"] += 1
                    c["inner_m"] += p.get("length_m", 0)
                    c["max_inner_edge_m"] = max(c["max_inner_edge_m"], p.get("length_m", 0))
                if p.get("highway") in ("primary", "secondary", "tertiary", "trunk",
                                        "primary_link", "secondary_link", "tertiary_link",
                                        "trunk_link"):
                    c["main_edges"] += 1
                    c["main_m"] += p.get("length_m", 0)
                    c["main_bc"] += p.get("bc", 0)
                else:
                    c["other_bc"] += p.get("bc", 0)
            return c

        out.append({"i": rec["i"], "status": st, "haz0": haz0,
                    "why": "inner" if more_inner(rec) else "main",
                    "social": count(rec["social_nodes"]),
                    "shortest": count(rec["shortest_nodes"])})
    return out


def cmp3(xs):
    """(fewer, equal, more) shares in % of social vs shortest differences."""
    n = len(xs)
    if not n:
        return None
    f = sum(1 for d in xs if d < -EQ_M)
    m = sum(1 for d in xs if d > EQ_M)
    return (100.0 * f / n, 100.0 * (n - f - m) / n, 100.0 * m / n)


def fmt_ms(s):
    return "–" if s is None else f"{s * 1000:.0f}"


def fmt3(t):
    return "–" if t is None else f"{t[0]:.0f} / {t[1]:.0f} / {t[2]:.0f}"


def summarise(res):
    z, nz = res["runs"]["zones"], res["runs"]["nozones"]
    ok = [p for p in z["pairs"] if p["status"] == 200]
    okn = [p for p in nz["pairs"] if p["status"] == 200]
    s = {"name": res["name"], "n": len(res["pairs"]), "routed": len(ok),
         "routed_nozones": len(okn), "codes": z["codes"], "codes_nozones": nz["codes"],
         "pair_range_m": res["pair_range_m"], "pair_note": res["pair_note"]}
    s["startup_s"] = (z["startup_s"], nz["startup_s"])
    s["load_ms"] = z.get("load_ms")
    cold = [p["cold_s"] for p in ok]
    coldn = [p["cold_s"] for p in okn]
    s["cold_med"], s["cold_p90"] = med(cold), pct(cold, 90)
    s["coldn_med"], s["coldn_p90"] = med(coldn), pct(coldn, 90)
    s["ratio_med"] = (s["cold_med"] / s["coldn_med"]) if cold and coldn and s["coldn_med"] else None
    s["ratio_p90"] = (s["cold_p90"] / s["coldn_p90"]) if cold and coldn and s["coldn_p90"] else None
    s["warm_med"] = med([p["warm_s"] for p in ok])
    s["warmn_med"] = med([p["warm_s"] for p in okn])
    s["bc_cached_cold"] = sum(1 for p in ok if p.get("bc_cached"))
    s["haz"] = (z["hazard"], nz["hazard"])
    d_band = [p["social"]["exposure"]["band_m"][0] - p["shortest"]["exposure"]["band_m"][0] for p in ok]
    d_main = [p["social"]["exposure"]["main_road_m"] - p["shortest"]["exposure"]["main_road_m"] for p in ok]
    d_int = [p["social"]["exposure"]["intersections_passed"] - p["shortest"]["exposure"]["intersections_passed"] for p in ok]
    s["band"], s["main"] = cmp3(d_band), cmp3(d_main)
    s["ints"] = cmp3([float(x) * 10 for x in d_int])  # integers: scale so EQ_M works
    s["inc_med"] = med([p["increment_pct"] for p in ok if p.get("increment_pct") is not None])
    s["cap_bound"] = sum(1 for p in ok if (p.get("detour_cap") or {}).get("bound"))
    s["same_path"] = sum(1 for p in ok if p.get("same_path"))
    more = [p for p in ok if more_pair(p)]
    s["more"] = more
    s["diag"] = z.get("diag") or []
    s["zones"] = z["zones"]
    s["zones_nozones"] = nz["zones"]
    return s


def more_row(res, p):
    a, b, d = res["pairs"][p["i"]]
    so, sh = p["social"], p["shortest"]
    xs, xh = so["exposure"], sh["exposure"]
    cap = p.get("detour_cap") or {}
    tie = abs(so["length_m"] - sh["length_m"]) <= EQ_M
    return (f"| {res['name']} | {p['i']} | {d / 1000:.2f} | {so['length_m']:.0f} / {sh['length_m']:.0f}"
            f" | {p['increment_pct']:.1f} | {'yes' if tie else 'no'} | "
            f"{'yes' if cap.get('bound') else 'no'} ({cap.get('scale', 1):.3g}) | "
            f"{xs['band_m'][0]:.0f} / {xh['band_m'][0]:.0f} | "
            f"{xs['main_road_m']:.0f} / {xh['main_road_m']:.0f} | "
            f"{xs['intersections_passed']} / {xh['intersections_passed']} | "
            f"{xs['edges']} / {xh['edges']} | {xs['score_sum']:.2f} / {xh['score_sum']:.2f} | "
            f"{xs['bc_sum']:.2f} / {xh['bc_sum']:.2f} | "
            f"{so['cost']:.0f} / {sh['cost']:.0f} |")


def markdown(results, summaries, argv, started, elapsed):
    L = []
    L.append("# Shyway across the real cities\n")
    L.append(f"Produced {started.strftime('%Y-%m-%d %H:%M UTC')} by\n")
    L.append("```\npython3 " + " ".join(argv) + "\n```\n")
    L.append(f"Total run time {elapsed / 60:.1f} min on this machine (2 cores, one server at a "
             "time, requests one after another). Times are client wall times over loopback "
             "in milliseconds. *Cold* is the first ask of a pair's URL on a fresh server "
             "(the sub-network betweenness of an earlier pair's box may already be cached: "
             "see *bc cached*), *warm* the second ask of the same URL. Pairs: seeded, "
             "straight-line distance in the range shown, both ends inside the type2 graph's "
             "bbox shrunk by 15 %. Zones come from the map's tags (Milan: the embedded city "
             "and its embedded zones file); *no zones* is the same city started with "
             "`--zones` an empty FeatureCollection.\n")

    L.append("## Zones (with map-derived zones)\n")
    L.append("| City | source | shared spaces | intersections | charging | by tag: zones (objects) |")
    L.append("|---|---|---:|---:|---:|---|")
    for s in summaries:
        z = s["zones"]
        src = z.get("source") or {}
        src_s = src.get("type", "?") + (f" {src['detail']}" if src.get("detail") else "")
        tags = "; ".join(f"{t.get('kind')} `{t.get('tag')}`: {t.get('zones')} ({t.get('objects')})"
                         for t in z["by_tag"]) or "–"
        k = z["kinds"]
        L.append(f"| {s['name']} | {src_s} | {k.get('shared_spaces', '–')} | "
                 f"{k.get('intersections', '–')} | {k.get('charging_stations', '–')} | {tags} |")
    L.append("")

    L.append("## Start-up and times\n")
    L.append("| City | start-up s (zones / none) | load ms parse+build | pairs ok / asked (zones; none) | 4xx by code | cold median (zones / none / ratio) | cold p90 (zones / none / ratio) | warm median (zones / none) | bc cached on cold ask | hazard-layer cold (zones / none) | hazard warm (zones / none) |")
    L.append("|---|---|---|---|---|---|---|---|---:|---|---|")
    for s in summaries:
        lm = s["load_ms"] or {}
        hz, hn = s["haz"]
        codes = ", ".join(f"{k}: {v}" for k, v in sorted(s["codes"].items())) or "none"
        if s["codes_nozones"] != s["codes"]:
            codes += " (no zones: " + (", ".join(f"{k}: {v}" for k, v in sorted(s["codes_nozones"].items())) or "none") + ")"
        r = lambda x: "–" if x is None else f"{x:.2f}"  # noqa: E731
        L.append(f"| {s['name']} | {s['startup_s'][0]:.2f} / {s['startup_s'][1]:.2f} | "
                 f"{lm.get('parse', '?')}+{lm.get('build', '?')} | "
                 f"{s['routed']}/{s['n']}; {s['routed_nozones']}/{s['n']} | {codes} | "
                 f"{fmt_ms(s['cold_med'])} / {fmt_ms(s['coldn_med'])} / {r(s['ratio_med'])} | "
                 f"{fmt_ms(s['cold_p90'])} / {fmt_ms(s['coldn_p90'])} / {r(s['ratio_p90'])} | "
                 f"{fmt_ms(s['warm_med'])} / {fmt_ms(s['warmn_med'])} | {s['bc_cached_cold']} | "
                 f"{fmt_ms(hz['cold_s'])} / {fmt_ms(hn['cold_s'])} ({hz['status']}, {hz['features']} / {hn['features']} features) | "
                 f"{fmt_ms(hz['warm_s'])} / {fmt_ms(hn['warm_s'])} |")
    L.append("")
    notes = [f"{s['name']}: {s['pair_note']}" for s in summaries if s["pair_note"]]
    L.append("Pair distances: " + "; ".join(
        f"{s['name']} {s['pair_range_m'][0] / 1000:.2f}-{s['pair_range_m'][1] / 1000:.2f} km"
        for s in summaries) + ".")
    if notes:
        L.append(" " + " ".join(n + "." for n in notes))
    L.append("")

    L.append("## Exposure: social vs shortest (type2, with zones, pairs with a route)\n")
    L.append("Shares in % of routed pairs where the social route has fewer / equal / more "
             "(equal: within 0.5 m, or the same count).\n")
    L.append("| City | routed | inner band (band_m[0]) | main_road_m | intersections_passed | same path as shortest | median increment_pct | detour cap bound | pairs with more inner-band or main-road m |")
    L.append("|---|---:|---|---|---|---:|---:|---:|---:|")
    for s in summaries:
        inc = "–" if s["inc_med"] is None else f"{s['inc_med']:.1f}"
        L.append(f"| {s['name']} | {s['routed']} | {fmt3(s['band'])} | {fmt3(s['main'])} | "
                 f"{fmt3(s['ints'])} | {s['same_path']} | {inc} | {s['cap_bound']} | {len(s['more'])} |")
    L.append("")

    L.append("## Pairs where the social route has MORE inner-band or main-road metres\n")
    L.append("Lengths, exposure and cost are social / shortest. *cost* is equation 2 "
             "(length + Σ score × L_sp, per edge) evaluated on each path; *tie*: the lengths "
             "are within 0.5 m; *cap*: meta.detour_cap.bound (scale). Up to 12 per city.\n")
    L.append("| City | pair | km | length m | incr % | tie | cap (scale) | inner band m | main road m | intersections | edges | Σ score | Σ BC | cost |")
    L.append("|---|---:|---:|---|---:|---|---|---|---|---|---|---|---|---|")
    for res, s in zip(results, summaries):
        for p in s["more"][:12]:
            L.append(more_row(res, p))
    L.append("")
    L.append("What explains them, per city. *inner*: pairs whose social route has more "
             "inner-band metres; *main*: more main-road metres. Σ(HAZ+PA) is Σ score − Σ BC.\n")
    L.append("| City | inner pairs | of which cap bound / length tie / social fewer edges | examined inner: social has no more inner-band edges | main pairs | of which cap bound / social less inner band / fewer intersections / lower Σ(HAZ+PA) / lower Σ BC | all more pairs: social Σ score lower |")
    L.append("|---|---:|---|---|---:|---|---:|")
    for s in summaries:
        mp = s["more"]
        inn = [p for p in mp if more_inner(p)]
        mai = [p for p in mp if more_main(p)]
        X = lambda p, w: p[w]["exposure"]  # noqa: E731
        cap = lambda ps: sum(1 for p in ps if (p.get("detour_cap") or {}).get("bound"))  # noqa: E731
        tie = sum(1 for p in inn if abs(p["social"]["length_m"] - p["shortest"]["length_m"]) <= EQ_M)
        fe = sum(1 for p in inn if X(p, "social")["edges"] < X(p, "shortest")["edges"])
        ex = [d for d in s["diag"] if d.get("status") == 200 and d.get("why") == "inner"]
        fi = sum(1 for d in ex if d["social"]["inner_edges"] <= d["shortest"]["inner_edges"])
        lb = sum(1 for p in mai if X(p, "social")["band_m"][0] < X(p, "shortest")["band_m"][0] - EQ_M)
        li = sum(1 for p in mai if X(p, "social")["intersections_passed"] < X(p, "shortest")["intersections_passed"])
        hp = lambda x: x["score_sum"] - x["bc_sum"]  # noqa: E731
        lh = sum(1 for p in mai if hp(X(p, "social")) < hp(X(p, "shortest")) - 1e-9)
        lbc = sum(1 for p in mai if X(p, "social")["bc_sum"] < X(p, "shortest")["bc_sum"] - 1e-9)
        ls = sum(1 for p in mp if X(p, "social")["score_sum"] < X(p, "shortest")["score_sum"])
        L.append(f"| {s['name']} | {len(inn)} | {cap(inn)} / {tie} / {fe} | {fi} of {len(ex)} | "
                 f"{len(mai)} | {cap(mai)} / {lb} / {li} / {lh} / {lbc} | {ls} of {len(mp)} |")
    L.append("")
    L.append("Examined pairs, edge by edge (from /hazard-layer?profile=type2 over the pair's box; "
             "social / shortest):\n")
    L.append("| City | pair | why | edges | inner-band edges | inner-band m (layer) | longest inner-band edge m | main-road edges | main-road m (layer) | Σ BC main / other roads | edges not found in layer |")
    L.append("|---|---:|---|---|---|---|---|---|---|---|---|")
    for s in summaries:
        for d in s["diag"]:
            if d.get("status") != 200:
                L.append(f"| {s['name']} | {d['i']} | {d.get('why')} | hazard layer answered {d.get('status')} | | | | | | | |")
                continue
            a, b = d["social"], d["shortest"]
            L.append(f"| {s['name']} | {d['i']} | {d.get('why')} | {a['edges']} / {b['edges']} | "
                     f"{a['inner_edges']} / {b['inner_edges']} | {a['inner_m']:.0f} / {b['inner_m']:.0f} | "
                     f"{a['max_inner_edge_m']:.0f} / {b['max_inner_edge_m']:.0f} | "
                     f"{a['main_edges']} / {b['main_edges']} | {a['main_m']:.0f} / {b['main_m']:.0f} | "
                     f"{a['main_bc']:.2f}, {a['other_bc']:.2f} / {b['main_bc']:.2f}, {b['other_bc']:.2f} | "
                     f"{a['missing']} / {b['missing']} |")
    L.append("")
    return "\n".join(L)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--osm", required=True, help="directory with <city>.osm.pbf")
    ap.add_argument("--pairs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--out", default="docs/cities.md")
    ap.add_argument("--raw", help="also write the raw measurements as JSON here")
    ap.add_argument("--cities", help="comma-separated keys (default: all six)")
    args = ap.parse_args()
    if args.pairs < 1 or args.pairs > 1000:
        ap.error("--pairs must be in [1, 1000]")
    chosen = CITIES
    if args.cities:
        keys = args.cities.split(",")
        chosen = [c for c in CITIES if c[0] in keys]
    started = datetime.datetime.now(datetime.timezone.utc)
    t0 = time.monotonic()
    log = lambda m: print(f"[{time.monotonic() - t0:7.1f}s] {m}", flush=True)  # noqa: E731
    tmp = tempfile.mkdtemp(prefix="shyway-cities-")
    empty = os.path.join(tmp, "empty.geojson")
    with open(empty, "w") as f:
        f.write('{"type":"FeatureCollection","features":[]}')
    results = []
    for i, (key, name) in enumerate(chosen):
        log(f"{name}")
        results.append(run_city(args.bin, key, name, args.osm, args.pairs,
                                f"{args.seed}:{key}", empty, log))
    elapsed = time.monotonic() - t0
    summaries = [summarise(r) for r in results]
    md = markdown(results, summaries, sys.argv, started, elapsed)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        f.write(md)
    if args.raw:
        with open(args.raw, "w") as f:
            json.dump(results, f)
    print(md)
    log(f"wrote {args.out}; total {elapsed / 60:.1f} min")


if __name__ == "__main__":
    main()
