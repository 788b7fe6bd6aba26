#!/usr/bin/env python3
"""Regenerate tests/reference/osm/expected/*.json and print the results table.

Usage:
    python tests/reference/osm/regenerate.py [--small-only] [--table-only]

Runs osmnx_import.py (one fresh process per run, so each peak RSS is that
run's own) for every file x filter x {plain, --simplify-by-way} x {weak, --scc}.
--table-only rebuilds the Markdown table from the JSON files already there.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
EXPECTED = HERE / "expected"

SMALL = [
    REPO / "tests/fixtures/kotka_clipped.osm.pbf",
    REPO / "tests/fixtures/delhi_ina.osm.pbf",
    REPO / "tests/fixtures/aguascalientes.osm.pbf",
]
LARGE = [Path("/work/shared/osm/milan.osm.pbf")]
FILTERS = ["bike", "type1", "type2"]
VARIANTS = [(False, False), (True, False), (False, True), (True, True)]  # (byway, scc)


def out_name(pbf: Path, flt: str, byway: bool, scc: bool) -> str:
    stem = pbf.name.removesuffix(".osm.pbf")
    return f"{stem}-{flt}" + ("-byway" if byway else "") + ("-scc" if scc else "") + ".json"


def run(pbf: Path, flt: str, byway: bool, scc: bool) -> dict:
    cmd = [sys.executable, str(HERE / "osmnx_import.py"), str(pbf), "--filter", flt, "--json"]
    if byway:
        cmd.append("--simplify-by-way")
    if scc:
        cmd.append("--scc")
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(res.stdout)


def table(files: list[Path]) -> str:
    rows = [
        "| file | filter | flags | nodes | edges | length (km) | self-loops | parallel groups | s | peak RSS MiB (before) |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for pbf in files:
        for flt in FILTERS:
            for byway, scc in VARIANTS:
                p = EXPECTED / out_name(pbf, flt, byway, scc)
                if not p.exists():
                    continue
                d = json.loads(p.read_text())
                flags = " ".join(f for f, on in (("--simplify-by-way", byway), ("--scc", scc)) if on) or "-"
                rows.append(
                    f"| {pbf.name.removesuffix('.osm.pbf')} | {flt} | {flags} | {d['nodes']:,} | {d['edges']:,} "
                    f"| {d['length_m'] / 1000:,.3f} | {d['self_loops']} | {d['parallel_edge_groups']} "
                    f"| {d['seconds']:.2f} | {d['peak_rss_mb']:.0f} ({d['peak_rss_mb_before']:.0f}) |"
                )
    return "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--small-only", action="store_true")
    ap.add_argument("--table-only", action="store_true")
    args = ap.parse_args()
    files = SMALL + ([] if args.small_only else LARGE)
    EXPECTED.mkdir(exist_ok=True)
    if not args.table_only:
        for pbf in files:
            if not pbf.exists():
                print(f"skip {pbf} (missing)", file=sys.stderr)
                continue
            for flt in FILTERS:
                for byway, scc in VARIANTS:
                    d = run(pbf, flt, byway, scc)
                    name = out_name(pbf, flt, byway, scc)
                    (EXPECTED / name).write_text(json.dumps(d, indent=2) + "\n")
                    print(f"{name}: {d['nodes']} nodes, {d['edges']} edges, {d['seconds']} s", file=sys.stderr)
    print(table(files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
