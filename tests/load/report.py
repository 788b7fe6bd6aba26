#!/usr/bin/env python3
"""Per-route counts and latency percentiles from the service's own /metrics
(shyway_http_requests_total, shyway_http_request_duration_seconds), as the difference
between two scrapes. usage: report.py BEFORE.txt AFTER.txt"""
import re
import sys
from collections import defaultdict

LINE = re.compile(r'^(\w+)\{(.*)\}\s+(\S+)$')  # route labels hold braces: /tiles/{z}/...


def parse(path):
    counts, buckets = defaultdict(float), defaultdict(dict)
    for line in open(path):
        m = LINE.match(line.strip())
        if not m:
            continue
        name, labels, value = m.group(1), dict(re.findall(r'(\w+)="([^"]*)"', m.group(2))), float(m.group(3))
        if name == "shyway_http_requests_total":
            counts[(labels["route"], labels["status"])] += value
        elif name == "shyway_http_request_duration_seconds_bucket":
            le = float("inf") if labels["le"] == "+Inf" else float(labels["le"])
            buckets[labels["route"]][le] = buckets[labels["route"]].get(le, 0) + value
    return counts, buckets


def quantile(cum, q):
    """Upper bucket bound containing quantile q (Prometheus-style, no interpolation)."""
    total = cum[max(cum)]
    for le in sorted(cum):
        if cum[le] >= q * total:
            return le
    return float("inf")


def fmt(s):
    return "inf" if s == float("inf") else (f"{s * 1000:g} ms" if s < 1 else f"{s:g} s")


def main():
    c0, b0 = parse(sys.argv[1])
    c1, b1 = parse(sys.argv[2])
    routes = sorted({r for r, _ in c1})
    print(f"  {'route':28} {'requests':>9} {'statuses':24} {'p50 <=':>9} {'p99 <=':>9}")
    for route in routes:
        st = {s: c1[(route, s)] - c0.get((route, s), 0) for (r, s) in c1 if r == route}
        n = sum(st.values())
        if n == 0:
            continue
        cum = {le: v - b0.get(route, {}).get(le, 0) for le, v in b1.get(route, {}).items()}
        p50 = fmt(quantile(cum, 0.5)) if cum else "-"
        p99 = fmt(quantile(cum, 0.99)) if cum else "-"
        sts = " ".join(f"{s}:{int(v)}" for s, v in sorted(st.items()) if v)
        print(f"  {route:28} {int(n):9d} {sts:24} {p50:>9} {p99:>9}")


if __name__ == "__main__":
    main()
