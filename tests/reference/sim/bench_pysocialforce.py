#!/usr/bin/env python3
"""Time pysocialforce 1.1.2 on shyway-sim scenarios.

usage: bench_pysocialforce.py [--steps N] [--warmup N] SCENARIO.json...

Prints one JSON object per line: {"file", "agents", "steps", "ms_per_step"}.
Warm-up steps (numba compilation) are not timed.
"""
import argparse
import json
import logging
import os
import sys
import time

import pysocialforce as psf

# pysocialforce's logger setup turns on numba's debug output
logging.getLogger("numba").setLevel(logging.WARNING)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pysf_common import build  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    for path in a.files:
        with open(path) as f:
            sc = json.load(f)
        state, groups, obs, cfg = build(sc)
        sim = psf.Simulator(state, groups=groups, obstacles=obs, config_file=cfg)
        sim.step(a.warmup)
        t0 = time.perf_counter()
        sim.step(a.steps)
        dt = time.perf_counter() - t0
        if cfg:
            os.unlink(cfg)
        print(json.dumps({"file": path, "agents": len(sc["agents"]), "steps": a.steps,
                          "ms_per_step": 1000.0 * dt / a.steps}), flush=True)


if __name__ == "__main__":
    main()
