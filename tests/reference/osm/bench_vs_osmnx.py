#!/usr/bin/env python3
"""Times Shyway's importer and OSMnx's on the same file, side by side, and prints the ratio.

Usage: python tests/reference/osm/bench_vs_osmnx.py [PBF] [--shyway BIN] [--filter type2|type1] [--runs N]

Both build one graph with the same filter, largest strongly connected component and
simplification that never merges two OSM ways (OSMnx: edge_attrs_differ=["osmid"]).
Shyway's time covers decoding the PBF and building the graph; OSMnx's covers
graph_from_xml + component + simplify (the PBF-to-XML conversion, which OSMnx cannot do
itself, is not counted). Peak RSS is each process's own high-water mark.
Needs: pip install -r tests/reference/requirements-osm.txt, and a release build of shyway.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))


def run_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("pbf", nargs="?", default=os.path.join(REPO, "..", "shared", "osm", "milan.osm.pbf"))
    ap.add_argument("--shyway", default=os.path.join(REPO, "target", "release", "shyway"))
    ap.add_argument("--filter", default="type2", choices=["type1", "type2"])
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    if not os.path.exists(a.pbf):
        a.pbf = os.path.join(REPO, "config", "milan.osm.pbf")
    rust, ref = [], None
    for _ in range(a.runs):
        r = run_json([a.shyway, "import", "--map", a.pbf, "--profile", a.filter, "--json"])
        rust.append(r)
        print(f"shyway  {r['total_s']:.3f} s  peak {r['peak_rss_mb']:.0f} MB", file=sys.stderr)
    ref = run_json([sys.executable, os.path.join(HERE, "osmnx_import.py"), a.pbf, "--filter", a.filter,
                    "--simplify-by-way", "--scc", "--json"])
    print(f"osmnx   {ref['seconds']:.3f} s  peak {ref['peak_rss_mb']:.0f} MB", file=sys.stderr)
    g = rust[0]["graphs"][0]
    t = statistics.median(r["total_s"] for r in rust)
    mem = max(r["peak_rss_mb"] for r in rust)
    print(f"| {os.path.basename(a.pbf)} ({a.filter}) | time (s) | peak RSS (MB) | nodes | edges | length (km) |")
    print("|---|---|---|---|---|---|")
    print(f"| Shyway (median of {a.runs}) | {t:.3f} | {mem:.0f} | {g['nodes']} | {g['edges']} | {g['total_length_m']/1000:.1f} |")
    print(f"| OSMnx {ref['osmnx_version']} | {ref['seconds']:.3f} | {ref['peak_rss_mb']:.0f} | {ref['nodes']} | {ref['edges']} | {ref['length_m']/1000:.1f} |")
    print(f"| ratio OSMnx / Shyway | {ref['seconds']/t:.1f}x | {ref['peak_rss_mb']/mem:.1f}x | | | |")


if __name__ == "__main__":
    main()
