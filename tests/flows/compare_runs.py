#!/usr/bin/env python3
"""Compares two `shyway flows` output folders of the same OD set pair by pair.

    python3 tests/flows/compare_runs.py artifacts/flows-exact artifacts/flows-est25

Prints: pairs routed in both; pairs whose social route has the same length (to 5 cm);
mean increment of each; mean absolute increment change (percentage points); and the edge
social-flow change, sum over edges of |flow_B - flow_A| over the total flow of A.
"""
import csv
import statistics
import sys


def pairs(folder):
    with open(f"{folder}/pairs.csv", newline="") as f:
        return {r["index"]: r for r in csv.DictReader(f)}


def edge_flows(folder):
    with open(f"{folder}/edges.csv", newline="") as f:
        return {r["edge"]: float(r["flow_social"]) for r in csv.DictReader(f)}


def main(a, b):
    pa, pb = pairs(a), pairs(b)
    both = [k for k in pa if k in pb and pa[k]["status"] == "ok" and pb[k]["status"] == "ok"]
    if not both:
        sys.exit("no pair routed in both runs")
    same = sum(abs(float(pa[k]["social_m"]) - float(pb[k]["social_m"])) < 0.05 for k in both)
    ia = [float(pa[k]["increment_pct"]) for k in both]
    ib = [float(pb[k]["increment_pct"]) for k in both]
    dinc = statistics.mean(abs(x - y) for x, y in zip(ia, ib))
    ea, eb = edge_flows(a), edge_flows(b)
    l1 = sum(abs(ea.get(e, 0.0) - eb.get(e, 0.0)) for e in set(ea) | set(eb))
    print(
        f"{b} against {a}: {len(both)} pairs routed in both; same social length "
        f"{same} ({100 * same / len(both):.1f} %); mean increment {statistics.mean(ia):.2f} vs "
        f"{statistics.mean(ib):.2f} %; mean |increment change| {dinc:.2f} pp; edge social-flow "
        f"change {100 * l1 / sum(ea.values()):.1f} % of the total"
    )


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
