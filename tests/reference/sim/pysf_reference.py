#!/usr/bin/env python3
"""Reference trajectories from pysocialforce 1.1.2 for crates/sim's cross-check.

usage: pysf_reference.py SCENARIO.json OUT.json

Writes {"pysocialforce_version", "steps", "positions": [step][agent][x, y], "stable_steps"}.
`stable_steps` is how long the reference is numerically stable: the number of steps for which a
run whose start positions are perturbed by 1e-12 m stays within 1e-6 m of the unperturbed run.
"""
import json
import logging
import os
import sys

import numpy as np
import pysocialforce as psf

# pysocialforce's logger setup turns on numba's debug output
logging.getLogger("numba").setLevel(logging.WARNING)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pysf_common import build, steps_of  # noqa: E402


def trajectories(sc, perturb=0.0):
    state, groups, obs, cfg = build(sc, perturb)
    try:
        sim = psf.Simulator(state, groups=groups, obstacles=obs, config_file=cfg)
        sim.step(steps_of(sc))
    finally:
        if cfg:
            os.unlink(cfg)
    return sim.get_states()[0][:, :, 0:2]


def main():
    if psf.__version__ != "1.1.2":
        raise SystemExit(f"need pysocialforce 1.1.2, found {psf.__version__}")
    with open(sys.argv[1]) as f:
        sc = json.load(f)
    ref = trajectories(sc)
    per = trajectories(sc, perturb=1e-12)
    dev = np.nanmax(np.abs(ref - per).reshape(ref.shape[0], -1), axis=1)
    bad = np.nonzero(~(dev <= 1e-6))[0]
    stable = int(bad[0]) if len(bad) else int(ref.shape[0])
    out = {
        "pysocialforce_version": psf.__version__,
        "steps": int(ref.shape[0] - 1),
        "stable_steps": stable,
        "positions": ref.tolist(),
    }
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
