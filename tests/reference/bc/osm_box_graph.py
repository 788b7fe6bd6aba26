#!/usr/bin/env python3
"""Cut a square box out of an OSM PBF and build its street graph with OSMnx,
written as graph JSON for the betweenness benchmark.

Usage: osm_box_graph.py PBF OUT_JSON [--center LAT,LON] [--size-km 5]

Default: a 5 km box around Milan's Duomo (45.4642, 9.1900), for
/work/shared/osm/milan.osm.pbf. Ways are kept with the fast-PMD ("type2")
rule of tests/reference/osm: highway in the set below, not (access in
{no, private} and bicycle not in {yes, designated, permissive}), area != yes,
bicycle != no. Way nodes outside the box are dropped (a way leaving the box is
split). Then, with OSMnx: graph_from_xml(bidirectional=False, simplify=True,
retain_all=True), largest strongly connected component. One-way streets follow
OSMnx's rules; lengths are OSMnx's great-circle "length" in metres.

OUT_JSON: {"n": int, "edges": [[tail, head, length_m], ...], "source": ..., ...};
node ids 0..n-1 in OSM id order, edges in OSMnx's edge order.
Needs osmnx and osmium (pip install -r tests/reference/requirements-osm.txt).
"""

import argparse
import json
import math
import os
import sys
import tempfile

try:
    import osmium
    import osmnx as ox
except ImportError as exc:
    sys.exit(f"osm_box_graph.py: needs osmnx and osmium ({exc})")

HIGHWAYS = {
    "cycleway", "primary", "primary_link", "secondary", "secondary_link", "tertiary",
    "tertiary_link", "unclassified", "residential", "living_street", "service", "road",
    "track", "path", "pedestrian", "busway",
}


def keep_way(tags):
    if tags.get("highway") not in HIGHWAYS or tags.get("area") == "yes":
        return False
    if tags.get("bicycle") == "no":
        return False
    if tags.get("access") in ("no", "private") and tags.get("bicycle") not in (
        "yes", "designated", "permissive"):
        return False
    return True


class Collect(osmium.SimpleHandler):
    def __init__(self, box):
        super().__init__()
        self.box = box
        self.nodes = {}
        self.ways = []

    def node(self, n):
        if n.location.valid():
            lat, lon = n.location.lat, n.location.lon
            s, w, nn, e = self.box
            if s <= lat <= nn and w <= lon <= e:
                self.nodes[n.id] = (lat, lon)

    def way(self, w):
        tags = {t.k: t.v for t in w.tags}
        if keep_way(tags):
            self.ways.append((w.id, [r.ref for r in w.nodes], tags))


def write_xml(path, nodes, ways):
    used = set()
    pieces = []
    for wid, refs, tags in ways:
        run = []
        for r in refs + [None]:
            if r is not None and r in nodes:
                run.append(r)
                continue
            if len(set(run)) >= 2:
                pieces.append((wid, run, tags))
                used.update(run)
            run = []
    with open(path, "w", encoding="utf-8") as f:
        f.write('<?xml version="1.0" encoding="UTF-8"?>\n<osm version="0.6" generator="osm_box_graph">\n')
        for nid in sorted(used):
            lat, lon = nodes[nid]
            f.write(f'<node id="{nid}" lat="{lat:.7f}" lon="{lon:.7f}" version="1"/>\n')
        # Split pieces of one way get distinct ids (OSMnx keys ways by id).
        next_id = max([w for w, _, _ in pieces], default=0) + 1
        seen = set()
        for wid, run, tags in pieces:
            if wid in seen:
                wid, next_id = next_id, next_id + 1
            seen.add(wid)
            f.write(f'<way id="{wid}" version="1">\n')
            for r in run:
                f.write(f'<nd ref="{r}"/>\n')
            for k, v in tags.items():
                k = k.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
                v = v.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
                f.write(f'<tag k="{k}" v="{v}"/>\n')
            f.write("</way>\n")
        f.write("</osm>\n")
    return len(pieces), len(used)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pbf")
    ap.add_argument("out")
    ap.add_argument("--center", default="45.4642,9.1900")
    ap.add_argument("--size-km", type=float, default=5.0)
    args = ap.parse_args()
    lat0, lon0 = (float(x) for x in args.center.split(","))
    half = args.size_km / 2.0
    dlat = half / 111.32
    dlon = half / (111.32 * math.cos(math.radians(lat0)))
    box = (lat0 - dlat, lon0 - dlon, lat0 + dlat, lon0 + dlon)

    h = Collect(box)
    h.apply_file(args.pbf, locations=False)
    with tempfile.TemporaryDirectory() as tmp:
        xml = os.path.join(tmp, "box.osm")
        ways, nodes = write_xml(xml, h.nodes, h.ways)
        G = ox.graph_from_xml(xml, bidirectional=False, simplify=True, retain_all=True)
    G = ox.truncate.largest_component(G, strongly=True)
    ids = {osmid: i for i, osmid in enumerate(sorted(G.nodes))}
    edges = [[ids[u], ids[v], float(d["length"])] for u, v, d in G.edges(data=True)]
    doc = {
        "n": len(ids),
        "edges": edges,
        "source": os.path.basename(args.pbf),
        "center": [lat0, lon0],
        "size_km": args.size_km,
        "box_south_west_north_east": box,
        "osmnx": ox.__version__,
        "ways_in_box": ways,
        "xml_nodes": nodes,
    }
    with open(args.out, "w") as f:
        json.dump(doc, f)
    lengths = [e[2] for e in edges]
    print(
        f"{len(ids)} nodes, {len(edges)} edges, lengths {min(lengths):.2f}..{max(lengths):.1f} m, "
        f"median {sorted(lengths)[len(lengths) // 2]:.1f} m",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
