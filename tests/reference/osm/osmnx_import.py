#!/usr/bin/env python3
"""OSMnx reference for Shyway's OpenStreetMap importer.

Usage:
    python tests/reference/osm/osmnx_import.py PBF [--filter bike|type1|type2]
        [--simplify-by-way] [--scc] [--json] [--keep-xml PATH]

Steps:
 1. (not timed, run in a child process so it does not inflate the measured
    peak RSS) read PBF with pyosmium, keep the ways that pass the filter and
    the nodes they use, drop way node references missing from the file
    (clipped extracts), and write that as OSM XML to a temporary file.
 2. (timed) build the OSMnx graph:
      default:            ox.graph_from_xml(xml, simplify=True, retain_all=False)
      --simplify-by-way / --scc:
                          G = ox.graph_from_xml(xml, simplify=False, retain_all=True)
                          G = ox.truncate.largest_component(G, strongly=SCC)
                          G = ox.simplify_graph(G[, edge_attrs_differ=["osmid"]])
    i.e. the same order of stages as graph_from_xml itself (component first,
    then simplification), with the component kind and simplification
    strictness swapped as asked.
 3. print the graph's figures (JSON with --json).

Filters (see README.md for the exact definitions):
  bike   OSMnx's own "bike" network_type Overpass filter, taken verbatim from
         osmnx._overpass._get_network_filter("bike") (which includes
         settings.default_access) and evaluated in Python with Overpass
         semantics: ["k"] = key present; ["k"!~"re"] = key absent, or its
         value does NOT match re (unanchored search, case-sensitive).
  type2  Shyway's fast-PMD profile; one-way respected (OSMnx's rules).
  type1  Shyway's slow-PMD profile; every way two-way (bidirectional=True,
         which is what OSMnx does for the network types listed in
         settings.bidirectional_network_types, e.g. "walk").
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from xml.sax.saxutils import quoteattr

# --------------------------------------------------------------------------
# filters
# --------------------------------------------------------------------------

# Shyway's profiles. Exact (not regex) tag-value comparisons.
TYPE2_HIGHWAYS = frozenset(
    """cycleway primary primary_link secondary secondary_link tertiary
    tertiary_link unclassified residential living_street service road track
    path busway""".split()
)
# type2 rides these only where a PMD key grants it (Profile::only_if_allowed).
TYPE2_ONLY_IF_ALLOWED = frozenset({"pedestrian", "footway"})
PMD_KEYS = ("bicycle", "electric_scooter", "pmd", "mofa")  # Profile::override_keys
TYPE1_HIGHWAYS = frozenset(
    """footway pedestrian living_street path cycleway residential service
    unclassified tertiary tertiary_link secondary secondary_link track road
    busway bridleway""".split()
)
BLOCKING_ACCESS = frozenset({"no", "private"})
BICYCLE_OVERRIDES_ACCESS = frozenset({"yes", "designated", "permissive"})

# one clause of an Overpass tag filter: ["key"], ["key"~"re"] or ["key"!~"re"]
_CLAUSE = re.compile(r'\["([^"]+)"(?:(!?~)"([^"]*)")?\]')


def parse_overpass_filter(text: str) -> list[tuple[str, str | None, re.Pattern | None]]:
    """Split an Overpass way filter such as OSMnx builds into clauses."""
    clauses = []
    pos = 0
    while pos < len(text):
        m = _CLAUSE.match(text, pos)
        if not m:
            raise ValueError(f"cannot parse Overpass filter at {text[pos:]!r}")
        key, op, rx = m.groups()
        clauses.append((key, op, re.compile(rx) if rx is not None else None))
        pos = m.end()
    return clauses


def overpass_predicate(text: str):
    clauses = parse_overpass_filter(text)

    def passes(tags: dict[str, str]) -> bool:
        for key, op, rx in clauses:
            value = tags.get(key)
            if op is None:  # ["key"]: key present (any value)
                if value is None:
                    return False
            elif op == "~":  # ["key"~"re"]: key present and value matches
                if value is None or not rx.search(value):
                    return False
            else:  # ["key"!~"re"]: key absent, or value does not match
                if value is not None and rx.search(value):
                    return False
        return True

    return passes


def _access_ok(tags: dict[str, str]) -> bool:
    if tags.get("access") in BLOCKING_ACCESS:
        return tags.get("bicycle") in BICYCLE_OVERRIDES_ACCESS
    return True


def _granted(tags: dict[str, str]) -> bool:
    return any(tags.get(k) in BICYCLE_OVERRIDES_ACCESS for k in PMD_KEYS)


def type2_passes(tags: dict[str, str]) -> bool:
    highway = tags.get("highway")
    return (
        (highway in TYPE2_HIGHWAYS or (highway in TYPE2_ONLY_IF_ALLOWED and _granted(tags)))
        and _access_ok(tags)
        and tags.get("area") != "yes"
        and tags.get("bicycle") not in ("no", "dismount")
    )


def type1_passes(tags: dict[str, str]) -> bool:
    # the brief gives type1 "the same access rule" as type2; bicycle=no is
    # deliberately NOT applied (slow PMDs go where pedestrians go, and
    # footways are often bicycle=no). area=yes is excluded as in every OSMnx
    # filter: an area's outline is not a street.
    return tags.get("highway") in TYPE1_HIGHWAYS and _access_ok(tags) and tags.get("area") != "yes"


def get_predicate(name: str):
    if name == "bike":
        from osmnx import _overpass  # the exact string OSMnx would send

        return overpass_predicate(_overpass._get_network_filter("bike"))
    if name == "type1":
        return type1_passes
    if name == "type2":
        return type2_passes
    raise ValueError(name)


BIDIRECTIONAL = {"bike": False, "type2": False, "type1": True}

# --------------------------------------------------------------------------
# PBF -> filtered OSM XML (not timed; runs in a child process)
# --------------------------------------------------------------------------


def convert(pbf: str, filter_name: str, xml_path: str) -> dict:
    import osmium

    passes = get_predicate(filter_name)
    stats = {"ways_highway_in_file": 0, "ways_kept": 0, "ways_dropped_too_few_nodes": 0}

    # pass 1: ways
    ways: list[tuple[int, list[int], dict[str, str]]] = []
    for w in osmium.FileProcessor(pbf, osmium.osm.WAY):
        tags = {t.k: t.v for t in w.tags}
        if "highway" in tags:
            stats["ways_highway_in_file"] += 1
        if passes(tags):
            ways.append((w.id, [n.ref for n in w.nodes], tags))
    wanted = {ref for _, refs, _ in ways for ref in refs}

    # pass 2: the nodes those ways use
    nodes: dict[int, tuple[float, float, dict[str, str]]] = {}
    for n in osmium.FileProcessor(pbf, osmium.osm.NODE):
        if n.id in wanted and n.location.valid():
            nodes[n.id] = (n.location.lat, n.location.lon, {t.k: t.v for t in n.tags})

    missing = 0
    interior_gaps = 0  # missing refs with a present ref on both sides: dropping them joins across the gap
    kept_ways = []
    used = set()
    for wid, refs, tags in ways:
        present = [r for r in refs if r in nodes]
        missing += len(refs) - len(present)
        if len(present) != len(refs):
            flags = [r in nodes for r in refs]
            first, last = flags.index(True) if True in flags else 0, len(flags) - 1 - flags[::-1].index(True) if True in flags else -1
            interior_gaps += sum(1 for i in range(first, last + 1) if not flags[i] and flags[i - 1])
        # collapse consecutive duplicates (OSMnx does this too) to count nodes
        distinct = [r for i, r in enumerate(present) if i == 0 or r != present[i - 1]]
        if len(distinct) < 2:
            stats["ways_dropped_too_few_nodes"] += 1
            continue
        kept_ways.append((wid, present, tags))
        used.update(present)
    stats["ways_kept"] = len(kept_ways)
    stats["way_node_refs_missing_dropped"] = missing
    stats["interior_gaps_bridged"] = interior_gaps
    stats["nodes_in_xml"] = len(used)

    with open(xml_path, "w", encoding="utf-8") as f:
        f.write('<?xml version="1.0" encoding="UTF-8"?>\n<osm version="0.6" generator="shyway osmnx_import.py">\n')
        for nid in sorted(used):
            lat, lon, tags = nodes[nid]
            if tags:
                f.write(f'  <node id="{nid}" lat="{lat:.7f}" lon="{lon:.7f}">\n')
                for k, v in tags.items():
                    f.write(f"    <tag k={quoteattr(k)} v={quoteattr(v)}/>\n")
                f.write("  </node>\n")
            else:
                f.write(f'  <node id="{nid}" lat="{lat:.7f}" lon="{lon:.7f}"/>\n')
        for wid, refs, tags in kept_ways:
            f.write(f'  <way id="{wid}">\n')
            for r in refs:
                f.write(f'    <nd ref="{r}"/>\n')
            for k, v in tags.items():
                f.write(f"    <tag k={quoteattr(k)} v={quoteattr(v)}/>\n")
            f.write("  </way>\n")
        f.write("</osm>\n")
    return stats


# --------------------------------------------------------------------------
# measurement
# --------------------------------------------------------------------------


def peak_rss_mb() -> float:
    # Linux: ru_maxrss is in KiB; report MiB
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def current_rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def graph_figures(G) -> dict:
    import networkx as nx

    # parallel edges: >= 2 directed edges with the same (u, v), u != v.
    # Self-loops are counted separately (a two-way loop way gives 2 of them).
    pair_counts: dict[tuple[int, int], int] = {}
    for u, v in G.edges():
        if u != v:
            pair_counts[(u, v)] = pair_counts.get((u, v), 0) + 1
    groups = [c for c in pair_counts.values() if c > 1]
    return {
        "nodes": G.number_of_nodes(),
        "edges": G.number_of_edges(),
        "length_m": round(sum(d.get("length", 0.0) for _, _, d in G.edges(data=True)), 3),
        "self_loops": nx.number_of_selfloops(G),
        "parallel_edge_groups": len(groups),
        "parallel_edges_in_groups": sum(groups),
        "oneway_edges": sum(1 for _, _, d in G.edges(data=True) if d.get("oneway") is True),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("pbf")
    ap.add_argument("--filter", choices=["bike", "type1", "type2"], default="bike")
    ap.add_argument("--simplify-by-way", action="store_true",
                    help='simplify with edge_attrs_differ=["osmid"]: also keep nodes where the OSM way changes')
    ap.add_argument("--scc", action="store_true",
                    help="keep the largest strongly (not weakly) connected component")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--keep-xml", metavar="PATH", help="write the filtered OSM XML here and keep it")
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--_convert"]:  # child process: conversion only
        print(json.dumps(convert(*argv[1:4])))
        return 0
    args = ap.parse_args(argv)

    pbf = os.path.abspath(args.pbf)
    tmpdir = None
    if args.keep_xml:
        xml_path = os.path.abspath(args.keep_xml)
    else:
        tmpdir = tempfile.TemporaryDirectory(prefix="osmnx_import_")
        xml_path = os.path.join(tmpdir.name, "filtered.osm")

    t0 = time.perf_counter()
    child = subprocess.run(
        [sys.executable, os.path.abspath(__file__), "--_convert", pbf, args.filter, xml_path],
        capture_output=True, text=True,
    )
    if child.returncode != 0:
        sys.stderr.write(child.stderr)
        raise SystemExit(f"conversion of {pbf} failed (exit {child.returncode})")
    conv = json.loads(child.stdout.strip().splitlines()[-1])
    conv_s = time.perf_counter() - t0
    xml_bytes = os.path.getsize(xml_path)

    import networkx as nx
    import osmnx as ox

    ox.settings.log_console = False
    ox.settings.use_cache = False
    bidirectional = BIDIRECTIONAL[args.filter]
    staged = args.simplify_by_way or args.scc

    rss_peak_before = peak_rss_mb()
    rss_cur_before = current_rss_mb()
    stages = {}
    t_start = time.perf_counter()
    if not staged:
        G = ox.graph_from_xml(xml_path, bidirectional=bidirectional, simplify=True, retain_all=False)
        stages["graph_from_xml"] = time.perf_counter() - t_start
    else:
        t = time.perf_counter()
        G = ox.graph_from_xml(xml_path, bidirectional=bidirectional, simplify=False, retain_all=True)
        stages["graph_from_xml_unsimplified"] = time.perf_counter() - t
        t = time.perf_counter()
        G = ox.truncate.largest_component(G, strongly=args.scc)
        stages["largest_component"] = time.perf_counter() - t
        t = time.perf_counter()
        if args.simplify_by_way:
            G = ox.simplify_graph(G, edge_attrs_differ=["osmid"])
        else:
            G = ox.simplify_graph(G)
        stages["simplify_graph"] = time.perf_counter() - t
    seconds = time.perf_counter() - t_start
    rss_peak_after = peak_rss_mb()
    rss_cur_after = current_rss_mb()

    result = {
        "file": Path(pbf).name,
        "filter": args.filter,
        "bidirectional": bidirectional,
        "simplify_by_way": args.simplify_by_way,
        "component": "strong" if args.scc else "weak",
        **graph_figures(G),
        "seconds": round(seconds, 3),
        "stage_seconds": {k: round(v, 3) for k, v in stages.items()},
        "peak_rss_mb": round(rss_peak_after, 1),
        "peak_rss_mb_before": round(rss_peak_before, 1),
        "peak_rss_mb_delta": round(rss_peak_after - rss_peak_before, 1),
        "rss_mb_before": round(rss_cur_before, 1),
        "rss_mb_after": round(rss_cur_after, 1),
        "osmnx_version": ox.__version__,
        "networkx_version": nx.__version__,
        "python_version": sys.version.split()[0],
        "conversion": {**conv, "xml_bytes": xml_bytes, "seconds": round(conv_s, 3)},
    }
    if tmpdir is not None:
        tmpdir.cleanup()

    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for k, v in result.items():
            print(f"{k:>28}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
