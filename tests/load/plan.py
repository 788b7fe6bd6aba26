#!/usr/bin/env python3
"""Builds the request mix for mix.lua from a running service.

Reads the city's box from /health, makes candidate requests for each endpoint that exists,
keeps those that answer 200 (this also warms the caches, as a dashboard that has been open
a while would have), and writes one "METHOD PATH" line per weight unit.

usage: plan.py BASE_URL OUT_FILE
"""
import json
import math
import random
import sys
import time
import urllib.error
import urllib.request

# Relative weights of the mix (lines per kept request).
WEIGHTS = {"route": 15, "hazard-layer": 3, "tiles": 6, "simulate": 2, "health": 1}


def get(base, path, timeout=120):
    t0 = time.monotonic()
    try:
        with urllib.request.urlopen(base + path, timeout=timeout) as r:
            r.read()
            return r.status, time.monotonic() - t0
    except urllib.error.HTTPError as e:
        e.read()
        return e.code, time.monotonic() - t0


def tile(lon, lat, z):
    n = 2**z
    x = int((lon + 180.0) / 360.0 * n)
    y = int((1.0 - math.asinh(math.tan(math.radians(lat))) / math.pi) / 2.0 * n)
    return x, y


def main():
    base, out = sys.argv[1].rstrip("/"), sys.argv[2]
    with urllib.request.urlopen(base + "/health") as r:
        health = json.load(r)
    min_lon, min_lat, max_lon, max_lat = health["graphs"]["type1"]["bbox"]
    # The middle half of the extract, where the network is dense.
    cx, cy = (min_lon + max_lon) / 2, (min_lat + max_lat) / 2
    hw, hh = (max_lon - min_lon) / 4, (max_lat - min_lat) / 4
    rng = random.Random(7)
    pt = lambda: (cy + rng.uniform(-hh, hh), cx + rng.uniform(-hw, hw))  # noqa: E731

    candidates = {"health": ["/health"], "route": [], "hazard-layer": [], "tiles": [], "simulate": []}
    # Few distinct routes: each new sub-network box costs one exact betweenness computation
    # (15-20 s for Milan here) on its first call.
    for i in range(4):
        (a_lat, a_lon), (b_lat, b_lon) = pt(), pt()
        profile = "type1" if i % 2 == 0 else "type2"
        candidates["route"].append(
            f"/route?from={a_lat:.5f},{a_lon:.5f}&to={b_lat:.5f},{b_lon:.5f}&profile={profile}"
        )
    for _ in range(4):
        lat, lon = pt()
        d = 0.006
        candidates["hazard-layer"].append(
            f"/hazard-layer?bbox={lon - d:.5f},{lat - d:.5f},{lon + d:.5f},{lat + d:.5f}&profile=type1"
        )
    for z in (13, 14, 15, 16):
        for _ in range(5):
            lat, lon = pt()
            x, y = tile(lon, lat, z)
            kind = rng.choice(["/tiles", "/tiles/hazard"])
            candidates["tiles"].append(f"{kind}/{z}/{x}/{y}.png")
    for preset in ("two_opposite", "three_agents", "five_with_group"):
        candidates["simulate"].append(f"/simulate?preset={preset}")

    lines, summary = [], {}
    for endpoint, paths in candidates.items():
        kept, statuses, slowest = [], {}, 0.0
        for p in paths:
            status, secs = get(base, p)
            statuses[status] = statuses.get(status, 0) + 1
            if status == 200:
                kept.append(p)
                slowest = max(slowest, secs)
        if statuses.get(404) == len(paths):
            summary[endpoint] = "not in this build (404), left out"
            continue
        summary[endpoint] = f"{len(kept)}/{len(paths)} kept, first-call statuses {statuses}, slowest first call {slowest:.2f} s"
        for p in kept:
            lines += [f"GET {p}"] * WEIGHTS[endpoint]
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    for endpoint, s in summary.items():
        print(f"  {endpoint:13} {s}")


if __name__ == "__main__":
    main()
