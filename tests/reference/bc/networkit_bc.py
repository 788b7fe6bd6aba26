#!/usr/bin/env python3
"""Reference betweenness centrality computed with networkit (C++, OpenMP).

Usage: networkit_bc.py GRAPH_JSON OUT_JSON [--threads T] [--repeat R]

GRAPH_JSON: {"n": int, "edges": [[tail, head, length_m], ...]} (edge id = index).

networkit counts parallel edges as distinct paths, whereas NetworkX (and
shyway-betweenness) collapse them to the minimum length per node pair. So the
networkit graph gets one edge per ordered node pair with that minimum length
(self-loops dropped); its raw edge scores are then normalised by 1/(n(n-1))
and split equally among the parallel edges of minimum length, like NetworkX's
_add_edge_keys; node scores (endpoints excluded) are normalised by
1/((n-1)(n-2)). networkit itself runs with normalized=False.

OUT_JSON: {"networkit": version, "threads": T, "edge_bc": [...], "node_bc": [...],
           "seconds": best of R runs (wall), "all_seconds": [...],
           "cpu_seconds": best of R runs (process CPU time, all threads), "all_cpu_seconds": [...]}
Times cover only Betweenness(...) construction and run(). Exits non-zero if
networkit is missing.
"""

import argparse
import json
import sys
import time
from collections import Counter

try:
    import networkit as nk
except ImportError as exc:
    sys.exit(
        f"networkit_bc.py: cannot import networkit ({exc}); "
        "run: pip install -r tests/reference/requirements-bc.txt"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("graph")
    ap.add_argument("out")
    ap.add_argument("--threads", type=int, default=0, help="0 = networkit's default (all cores)")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    if args.threads > 0:
        nk.setNumberOfThreads(args.threads)

    with open(args.graph) as f:
        doc = json.load(f)
    n = doc["n"]
    edges = [(int(u), int(v), float(w)) for u, v, w in doc["edges"]]
    pair_min = {}
    for u, v, w in edges:
        if u != v and ((u, v) not in pair_min or w < pair_min[(u, v)]):
            pair_min[(u, v)] = w
    G = nk.Graph(n, weighted=True, directed=True)
    for (u, v), w in pair_min.items():
        G.addEdge(u, v, w)
    G.indexEdges()

    times = []
    cpu_times = []
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        c0 = time.process_time()
        bc = nk.centrality.Betweenness(G, False, True)
        bc.run()
        cpu_times.append(time.process_time() - c0)
        times.append(time.perf_counter() - t0)

    escores = bc.edgeScores()
    nscores = bc.scores()
    keys = Counter((u, v) for u, v, w in edges if u != v and w == pair_min[(u, v)])
    escale = 1.0 / (n * (n - 1)) if n >= 2 else 1.0
    edge_bc = []
    for u, v, w in edges:
        if u != v and w == pair_min[(u, v)]:
            edge_bc.append(escores[G.edgeId(u, v)] * escale / keys[(u, v)])
        else:
            edge_bc.append(0.0)
    nscale = 1.0 / ((n - 1) * (n - 2)) if n >= 3 else 1.0
    node_bc = [s * nscale for s in nscores]

    out = {
        "networkit": nk.__version__,
        "threads": nk.getMaxNumberOfThreads(),
        "n": n,
        "m": len(edges),
        "seconds": min(times),
        "all_seconds": times,
        "cpu_seconds": min(cpu_times),
        "all_cpu_seconds": cpu_times,
        "edge_bc": edge_bc,
        "node_bc": node_bc,
    }
    with open(args.out, "w") as f:
        json.dump(out, f, allow_nan=False)


if __name__ == "__main__":
    main()
