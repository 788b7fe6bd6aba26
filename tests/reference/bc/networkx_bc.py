#!/usr/bin/env python3
"""Reference betweenness centrality computed with NetworkX.

Usage: networkx_bc.py GRAPH_JSON OUT_JSON [--what edges|nodes|both]

GRAPH_JSON: {"n": int, "edges": [[tail, head, length_m], ...], "sources": [int, ...]?}
The edge id is the index in "edges". The graph is a nx.MultiDiGraph with nodes
0..n-1 and edges added in edge-id order with key = edge id and attribute
"length". If "sources" is given, NetworkX's k option is used with k =
len(sources) and its random sample replaced by exactly these sources.

OUT_JSON: {"networkx": version, "edge_bc": [...by edge id], "node_bc": [...by node],
           "edge_seconds": float, "node_seconds": float}
NaN values are written as null. Times cover only the NetworkX calls. Exits non-zero (never skips) if NetworkX
is missing.
"""

import argparse
import json
import math
import random
import sys
import time

try:
    import networkx as nx
except ImportError as exc:  # the Rust cross-check must fail, not skip
    sys.exit(
        f"networkx_bc.py: cannot import networkx ({exc}); "
        "run: pip install -r tests/reference/requirements-bc.txt"
    )


class FixedSample(random.Random):
    """random.Random whose sample() returns the given sources in order."""

    def __init__(self, sources):
        super().__init__(0)
        self._sources = list(sources)

    def sample(self, population, k, **kwargs):
        if k != len(self._sources):
            raise ValueError(f"asked for {k} samples, have {len(self._sources)} sources")
        return list(self._sources)


def build(doc):
    G = nx.MultiDiGraph()
    G.add_nodes_from(range(doc["n"]))
    for i, (u, v, length) in enumerate(doc["edges"]):
        G.add_edge(int(u), int(v), key=i, length=float(length))
    return G


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("graph")
    ap.add_argument("out")
    ap.add_argument("--what", choices=["edges", "nodes", "both"], default="both")
    args = ap.parse_args()
    major = int(nx.__version__.split(".")[0])
    if major < 3:
        sys.exit(f"networkx_bc.py: need NetworkX 3.x, found {nx.__version__}")

    with open(args.graph) as f:
        doc = json.load(f)
    G = build(doc)
    sources = doc.get("sources")
    kw = {}
    if sources is not None:
        kw = {"k": len(sources), "seed": FixedSample(sources)}
    out = {"networkx": nx.__version__, "n": G.number_of_nodes(), "m": G.number_of_edges()}

    if args.what in ("edges", "both"):
        if sources is not None:
            kw["seed"] = FixedSample(sources)
        t0 = time.perf_counter()
        ebc = nx.edge_betweenness_centrality(G, weight="length", normalized=True, **kw)
        out["edge_seconds"] = time.perf_counter() - t0
        out["edge_bc"] = [ebc[(int(u), int(v), i)] for i, (u, v, _) in enumerate(doc["edges"])]
    if args.what in ("nodes", "both"):
        if sources is not None:
            kw["seed"] = FixedSample(sources)
        t0 = time.perf_counter()
        nbc = nx.betweenness_centrality(G, weight="length", normalized=True, **kw)
        out["node_seconds"] = time.perf_counter() - t0
        # NetworkX gives NaN (0/0) to the source when k == 1; JSON has no NaN.
        out["node_bc"] = [None if math.isnan(nbc[v]) else nbc[v] for v in range(doc["n"])]

    with open(args.out, "w") as f:
        json.dump(out, f, allow_nan=False)


if __name__ == "__main__":
    main()
