"""Turn a shyway-sim scenario (JSON) into pysocialforce 1.1.2 inputs."""
import math
import os
import tempfile

import numpy as np

# Table 2 social / obstacle factors of the built-in kinds (the only two Table 2 factors that
# pysocialforce's stock force list uses).
BUILTIN = {"pedestrian": (5.1, 10.0), "type1": (5.1, 10.0), "type2": (6.6, 18.0)}


def steps_of(sc):
    dt = sc.get("dt") or 0.4
    if sc.get("steps") is not None:
        return int(sc["steps"])
    t = sc.get("max_time_s") or 300.0
    return max(1, math.ceil(t / dt - 1e-9))


def factors_of(sc):
    table = dict(BUILTIN)
    for name, t in (sc.get("types") or {}).items():
        table[name] = (t["factors"]["social"], t["factors"]["obstacle"])
    fs = {table[a.get("kind", "pedestrian")] for a in sc["agents"]}
    if len(fs) != 1:
        raise SystemExit("pysocialforce has global factors: all agents need the same social/obstacle factors")
    return fs.pop()


def build(sc, perturb=0.0):
    """Return (state, groups, obstacles, config_path_or_None)."""
    rows = []
    for k, a in enumerate(sc["agents"]):
        x, y = a["position"]
        if perturb:
            x += perturb * (1 if k % 2 == 0 else -1)
            y -= perturb * (1 if k % 3 == 0 else -1)
        vx, vy = a.get("velocity", [0.0, 0.0])
        gx, gy = a["goal"]
        rows.append([x, y, vx, vy, gx, gy])
    state = np.array(rows, dtype=float)
    order, groups = [], {}
    for k, a in enumerate(sc["agents"]):
        g = a.get("group")
        if g is None:
            continue
        if g not in groups:
            groups[g] = []
            order.append(g)
        groups[g].append(k)
    group_list = [groups[g] for g in order]
    obs = []
    xxyy = sc.get("obstacle_order") == "x1x2y1y2"
    for o in sc.get("obstacles") or []:
        if xxyy:
            obs.append(list(o))  # already (x1, x2, y1, y2)
        else:
            x1, y1, x2, y2 = o
            obs.append([x1, x2, y1, y2])  # pysocialforce's tuple order
    social, obstacle = factors_of(sc)
    dt = sc.get("dt") or 0.4
    cfg = None
    if (social, obstacle) != (5.1, 10.0) or dt != 0.4:
        # load_config replaces whole top-level sections, so write them completely
        text = (
            f"step_width = {dt!r}\n"
            "[social_force]\n"
            f"factor = {social!r}\nlambda_importance = 2.0\ngamma = 0.35\nn = 2\nn_prime = 3\n"
            "[obstacle_force]\n"
            f"factor = {obstacle!r}\nsigma = 0.2\nthreshold = 3.0\n"
        )
        fd, cfg = tempfile.mkstemp(suffix=".toml")
        with os.fdopen(fd, "w") as f:
            f.write(text)
    return state, (group_list if group_list else None), (obs if obs else None), cfg
