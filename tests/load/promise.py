#!/usr/bin/env python3
"""Does the social route keep its promise? Issue 23's table, per city and profile.

For each city the script starts `BIN serve --map OSM/<city>.osm.pbf --listen 127.0.0.1:0`
(Milan: the embedded city and its zones file; the others: the zones their maps' tags
give), samples N seeded origin-destination pairs exactly as tests/load/cities.py does
(2-5 km apart inside the type2 graph's bbox shrunk by 15 %), and asks GET /route for each
pair, profile and costing variant. From each answer's `exposure` (social = features[0],
shortest = features[1]) it counts, over the routed pairs:

  - more inner:  pairs whose social route has more first-band metres (band_m[0]) than the
                 shortest (differences under 0.5 m count as equal);
  - more inside: the same for metres inside a shared space (inside_m);
  - more main:   the same for main-road metres (main_road_m);
  - more ints:   pairs with more specific intersections passed;
  - inner ratio: total first-band metres of the social routes / of the shortest routes;
  - median increment (meta.increment_pct) and whether meta.promise.kept held on every pair.

The bands are the ones each answer was costed on (meta.band_width_m, the same for both
routes of a pair); the table shows their median. Issue 23's targets: more inner <= 5 %,
more main <= 15 %, more ints <= 5 %, inner ratio <= 0.70, median increment <= 20 %.

Besides the six cities, `porto_centre` samples pairs 1-2.5 km apart in a 2.5 km square
around Porto's Baixa (the dense centre where the study's bands saturate), `milan_centre` the
same around Milan's Duomo. The median seconds per answer of the first variant and profile
are cold (a fresh server, each box's betweenness computed once).

  python3 tests/load/promise.py --bin target/release/shyway --osm ../shared/osm \\
      --pairs 50 [--profiles type1,type2] [--cities porto,helsinki] \\
      [--variant default=] [--variant study=preset=study] [--out docs/promise.md] \\
      [--raw /tmp/promise.json]

A variant is NAME=QUERY (extra query parameters, `&`-separated, may be empty). Only
127.0.0.1 is contacted; one server runs at a time and each is stopped before the next.
Standard library only.
"""

import argparse
import datetime
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cities  # noqa: E402  (the pair sampling and the service wrapper)

EQ_M = cities.EQ_M
# Dense centres, the hard cases: pairs 1-2.5 km apart inside a square around a point
# (Porto's Baixa, from Ribeira to Trindade and Aliados).
CENTRES = {
    "porto_centre": ("porto", "Porto centre", 41.1455, -8.6110, 2500.0, 1000.0, 2500.0),
    # The same around Milan's Duomo: the easy centre, for times side by side.
    "milan_centre": ("milan", "Milan centre", 45.4642, 9.1900, 2500.0, 1000.0, 2500.0),
}
TARGETS = {"more_inner": 5.0, "more_main": 15.0, "more_ints": 5.0, "inner_ratio": 0.70,
           "median_increment": 20.0}


def centre_pairs(lat, lon, side_m, lo, hi, n, seed):
    """Seeded pairs `lo`-`hi` metres apart inside a `side_m` square around (lat, lon)."""
    import random
    box = cities.box_around(lat, lon, side_m)
    rng = random.Random(seed)
    pairs = []
    for _ in range(n * 2000):
        if len(pairs) >= n:
            break
        a = (rng.uniform(box[1], box[3]), rng.uniform(box[0], box[2]))
        b = (rng.uniform(box[1], box[3]), rng.uniform(box[0], box[2]))
        d = cities.haversine(a, b)
        if lo <= d <= hi:
            pairs.append((a, b, d))
    return pairs


def measure(svc, pairs, profile, query):
    rows, codes = [], {}
    for a, b, _ in pairs:
        url = (f"/route?from={a[0]:.6f},{a[1]:.6f}&to={b[0]:.6f},{b[1]:.6f}"
               f"&profile={profile}" + (("&" + query) if query else ""))
        st, dt, d = svc.get(url)
        if st != 200 or not isinstance(d, dict):
            label = str(st) + (" " + d["code"] if isinstance(d, dict) and d.get("code") else "")
            codes[label] = codes.get(label, 0) + 1
            continue
        s = d["features"][0]["properties"]["exposure"]
        h = d["features"][1]["properties"]["exposure"]
        m = d["meta"]
        rows.append({"s": s, "h": h, "inc": m.get("increment_pct"), "t": dt, "url": url,
                     "band": m.get("band_width_m"),
                     "kept": (m.get("promise") or {}).get("kept")})
    return rows, codes


def summary(rows, codes):
    n = len(rows)
    if not n:
        return {"routed": 0, "codes": codes}

    def more(f):
        return 100.0 * sum(1 for r in rows if f(r["s"]) - f(r["h"]) > EQ_M) / n

    inner_s = sum(r["s"]["band_m"][0] for r in rows)
    inner_h = sum(r["h"]["band_m"][0] for r in rows)
    ints = 100.0 * sum(1 for r in rows
                       if r["s"]["intersections_passed"] > r["h"]["intersections_passed"]) / n
    kept = [r["kept"] for r in rows if r["kept"] is not None]
    return {
        "routed": n, "codes": codes,
        "more_inner": more(lambda x: x["band_m"][0]),
        "more_inside": more(lambda x: x.get("inside_m", 0.0)),
        "more_main": more(lambda x: x["main_road_m"]),
        "more_ints": ints,
        "inner_ratio": (inner_s / inner_h) if inner_h > 0 else None,
        "inner_shortest_m": inner_h,
        "median_increment": statistics.median(r["inc"] for r in rows),
        "median_band_m": statistics.median(r["band"] for r in rows if r["band"] is not None)
        if any(r["band"] is not None for r in rows) else None,
        "promise_kept": (sum(kept), len(kept)),
        "median_s": statistics.median(r["t"] for r in rows),
    }


def misses(s):
    out = []
    if not s.get("routed"):
        return ["nothing routed"]
    for k in ("more_inner", "more_main", "more_ints", "median_increment"):
        if s[k] > TARGETS[k]:
            out.append(k)
    if s["inner_ratio"] is not None and s["inner_ratio"] > TARGETS["inner_ratio"]:
        out.append("inner_ratio")
    return out


def f1(x):
    return "–" if x is None else f"{x:.0f}"


def table(results, variant):
    lines = ["| city | profile | routed | more inner % | more inside % | more main % | "
             "more ints % | inner m social / shortest | median increment % | band m | "
             "promise kept | misses |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        if r["variant"] != variant:
            continue
        s = r["summary"]
        if not s.get("routed"):
            lines.append(f"| {r['city']} | {r['profile']} | 0 | | | | | | | | | {s['codes']} |")
            continue
        ratio = "–" if s["inner_ratio"] is None else f"{s['inner_ratio']:.2f}"
        k, n = s["promise_kept"]
        lines.append(
            f"| {r['city']} | {r['profile']} | {s['routed']} | {f1(s['more_inner'])} | "
            f"{f1(s['more_inside'])} | {f1(s['more_main'])} | {f1(s['more_ints'])} | {ratio} | "
            f"{s['median_increment']:.1f} | {f1(s['median_band_m'])} | {k}/{n} | "
            f"{', '.join(misses(s)) or 'none'} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--osm", required=True)
    ap.add_argument("--pairs", type=int, default=50)
    ap.add_argument("--seed", type=int, default=23)
    ap.add_argument("--cities", default="")
    ap.add_argument("--profiles", default="type1,type2")
    ap.add_argument("--variant", action="append", default=[])
    ap.add_argument("--out")
    ap.add_argument("--raw")
    a = ap.parse_args()
    variants = [v.split("=", 1) for v in (a.variant or ["default="])]
    keys = [k for k in a.cities.split(",") if k]
    every = cities.CITIES + [(k, c[1]) for k, c in CENTRES.items()]
    chosen = [(k, n) for k, n in every if not keys or k in keys]
    results = []
    t_all = time.monotonic()
    for ci, (key, name) in enumerate(chosen):
        centre = CENTRES.get(key)
        map_key = centre[0] if centre else key
        osm = None if map_key == "milan" else os.path.join(a.osm, map_key + ".osm.pbf")
        svc = cities.Service(a.bin, osm)
        try:
            _, _, health = svc.get("/health")
            if centre:
                _, _, lat, lon, side, lo, hi = centre
                pairs = centre_pairs(lat, lon, side, lo, hi, a.pairs, a.seed + ci)
                note = ""
            else:
                pairs, _, note = cities.sample_pairs(health["graphs"]["type2"]["bbox"],
                                                     a.pairs, a.seed + ci)
            if note:
                print(f"{name}: {note}", file=sys.stderr)
            for profile in a.profiles.split(","):
                for vname, query in variants:
                    t0 = time.monotonic()
                    rows, codes = measure(svc, pairs, profile, query)
                    s = summary(rows, codes)
                    results.append({"city": name, "profile": profile, "variant": vname,
                                    "query": query, "summary": s, "rows": rows})
                    print(f"[{time.monotonic() - t_all:6.0f}s] {name} {profile} {vname}: "
                          f"{s.get('routed')}/{len(pairs)} routed in "
                          f"{time.monotonic() - t0:.0f}s, "
                          + (", ".join(f"{k} {s[k]:.2f}" for k in
                                       ("more_inner", "more_inside", "more_main", "more_ints",
                                        "median_increment") if s.get("routed"))
                             + f", inner_ratio {s.get('inner_ratio')}"
                             + f", band {s.get('median_band_m')}"
                             + f", misses {misses(s)}"), file=sys.stderr, flush=True)
        finally:
            svc.stop()
    if a.raw:
        with open(a.raw, "w") as f:
            json.dump(results, f, indent=1)
    doc = [f"# The social route's promise, city by city",
           "",
           f"Generated {datetime.date.today()} by `python3 tests/load/promise.py "
           f"{' '.join(sys.argv[1:])}`: {a.pairs} seeded pairs per city (seed {a.seed} + the "
           "city's index), each routed with both profiles. Targets (issue 23): more inner "
           "<= 5 %, more main <= 15 %, more ints <= 5 %, inner ratio <= 0.70, median "
           "increment <= 20 %. `band m` is the median band width the answers were costed on.",
           ""]
    for vname, query in variants:
        doc += [f"## {vname}" + (f" (`{query}`)" if query else " (the defaults)"), "",
                table(results, vname), ""]
    text = "\n".join(doc)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
