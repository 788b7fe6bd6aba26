#!/usr/bin/env python3
"""Cold and warm /route latency on random origin-destination pairs, and warm throughput.

Usage: route_latency.py BASE_URL [--pairs 20] [--profile type2] [--seed 1]
                        [--min-km 4.5] [--max-km 6.5] [--concurrency 8] [--warm-requests 200]

Pairs are drawn as in section 2.5 of the study: two random points in the city's central area,
4.5-6.5 km apart (straight line); pairs a point of which is off the network (422) are drawn
again. Each pair is asked twice: first cold (its box's betweenness is computed), then warm (from
the cache). Reports wall time per request as curl would see it (connection included) and the
service's own `meta.timings_ms`, as median / p90 / max; then the warm pairs again from
`--concurrency` threads for throughput. Needs a running service whose cache has not seen the
pairs' boxes (a fresh `shyway serve`), and Python 3 only.
"""

import argparse
import concurrent.futures
import json
import math
import random
import statistics
import sys
import time
import urllib.error
import urllib.request

# Central Milan, inside the ring roads (lon/lat).
AREA = (9.12, 45.43, 9.26, 45.51)


def haversine_m(a, b):
    (lat1, lon1), (lat2, lon2) = a, b
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    h = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * 6371008.8 * math.asin(math.sqrt(h))


def ask(base, a, b, profile):
    url = f"{base}/route?from={a[0]:.6f},{a[1]:.6f}&to={b[0]:.6f},{b[1]:.6f}&profile={profile}"
    t = time.perf_counter()
    try:
        with urllib.request.urlopen(url, timeout=60) as r:
            body = json.load(r)
        status = 200
    except urllib.error.HTTPError as e:
        body = json.load(e)
        status = e.code
    return status, (time.perf_counter() - t) * 1e3, body


def summary(xs):
    xs = sorted(xs)
    p90 = xs[min(len(xs) - 1, math.ceil(0.9 * len(xs)) - 1)]
    return f"median {statistics.median(xs):7.1f}  p90 {p90:7.1f}  max {xs[-1]:7.1f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("base")
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--profile", default="type2")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--min-km", type=float, default=4.5)
    ap.add_argument("--max-km", type=float, default=6.5)
    ap.add_argument("--concurrency", type=int, default=8)
    ap.add_argument("--warm-requests", type=int, default=200)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    point = lambda: (rng.uniform(AREA[1], AREA[3]), rng.uniform(AREA[0], AREA[2]))
    rows, tries = [], 0
    while len(rows) < args.pairs and tries < args.pairs * 20:
        tries += 1
        a, b = point(), point()
        if not args.min_km * 1e3 <= haversine_m(a, b) <= args.max_km * 1e3:
            continue
        status, cold_ms, cold = ask(args.base, a, b, args.profile)
        if status != 200:
            continue  # off the network, or no route inside the box: draw again
        _, warm_ms, warm = ask(args.base, a, b, args.profile)
        meta_c, meta_w = cold["meta"], warm["meta"]
        if meta_c["bc_cached"] or not meta_w["bc_cached"]:
            print("note: pair", len(rows), "was not cold then warm (shared box)", file=sys.stderr)
        rows.append((a, b, cold_ms, warm_ms, meta_c, meta_w))
        sub = meta_c["subnetwork"]
        print(
            f"pair {len(rows):3d}: {sub['nodes']:5d} nodes {sub['edges']:6d} edges | cold {cold_ms:7.1f} ms"
            f" (betweenness {meta_c['timings_ms']['betweenness']:7.1f}) | warm {warm_ms:5.1f} ms",
            flush=True,
        )
    if not rows:
        sys.exit("no pair could be routed")
    print(f"\n{len(rows)} pairs, profile {args.profile}, {args.min_km}-{args.max_km} km apart (ms):")
    print("  box nodes          ", summary([r[4]["subnetwork"]["nodes"] for r in rows]))
    print("  cold, wall         ", summary([r[2] for r in rows]))
    print("  cold, betweenness  ", summary([r[4]["timings_ms"]["betweenness"] for r in rows]))
    print("  cold, service total", summary([r[4]["timings_ms"]["total"] for r in rows]))
    print("  warm, wall         ", summary([r[3] for r in rows]))
    print("  warm, service total", summary([r[5]["timings_ms"]["total"] for r in rows]))
    jobs = [rows[i % len(rows)] for i in range(args.warm_requests)]
    t = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(args.concurrency) as pool:
        results = list(pool.map(lambda r: ask(args.base, r[0], r[1], args.profile), jobs))
    wall = time.perf_counter() - t
    ok = sum(1 for s, _, _ in results if s == 200)
    print(
        f"  warm throughput: {len(jobs)} requests from {args.concurrency} threads in {wall:.2f} s"
        f" = {len(jobs) / wall:.0f} req/s, {ok} ok; latency {summary([ms for _, ms, _ in results])}"
    )


if __name__ == "__main__":
    main()
