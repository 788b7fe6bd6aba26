"""Density and speed of a fundamental-diagram run measured with PedPy (PyPI `pedpy`), for
crates/sim/tests/validation.rs and docs/simulation-validation.md.

    python3 pedpy_fd.py TRAJ.txt FPS WALK_X0 WALK_X1 WIDTH X0 X1 T0 T1

TRAJ.txt: one line per agent and frame, `id frame x y` (metres, frame = time * FPS), written by
the test from a Shyway run. The walkable area is the corridor [WALK_X0, WALK_X1] x [0, WIDTH],
the measurement area [X0, X1] x [0, WIDTH], the time window frames [T0 * FPS, T1 * FPS).
Prints one JSON object, each value averaged over the window's frames:

* `classic_density`: agents inside the measurement area / its area (PedPy's classic method);
* `mean_speed`: the mean speed of the agents inside, PedPy's individual speed with frame step 1
  (central differences, `SpeedCalculation.BORDER_SINGLE_SIDED` at the ends of a trajectory);
* `voronoi_density`, `voronoi_speed`: the Voronoi method (Steffen & Seyfried 2010), each agent's
  Voronoi cell in the walkable area intersected with the measurement area.
"""

import json
import sys

import pandas as pd
import pedpy


def main():
    path, fps, wx0, wx1, width, x0, x1, t0, t1 = sys.argv[1], *map(float, sys.argv[2:])
    data = pd.read_csv(path, sep=" ", names=["id", "frame", "x", "y"])
    traj = pedpy.TrajectoryData(data=data, frame_rate=fps)
    walkable = pedpy.WalkableArea([(wx0, 0.0), (wx1, 0.0), (wx1, width), (wx0, width)])
    area = pedpy.MeasurementArea([(x0, 0.0), (x1, 0.0), (x1, width), (x0, width)])
    f0, f1 = round(t0 * fps), round(t1 * fps)

    def window(df):
        return df[(df["frame"] >= f0) & (df["frame"] < f1)]

    classic = pedpy.compute_classic_density(traj_data=traj, measurement_area=area)
    speed = pedpy.compute_individual_speed(
        traj_data=traj, frame_step=1, speed_calculation=pedpy.SpeedCalculation.BORDER_SINGLE_SIDED)
    mean_speed = pedpy.compute_mean_speed_per_frame(
        traj_data=traj, individual_speed=speed, measurement_area=area)
    # Voronoi cells only where they are measured (the window), for time
    in_window = pedpy.TrajectoryData(data=window(data), frame_rate=fps)
    cells = pedpy.compute_individual_voronoi_polygons(traj_data=in_window, walkable_area=walkable)
    vdensity, intersecting = pedpy.compute_voronoi_density(
        individual_voronoi_data=cells, measurement_area=area)
    vspeed = pedpy.compute_voronoi_speed(
        traj_data=in_window, individual_speed=window(speed),
        individual_voronoi_intersection=intersecting, measurement_area=area)
    mean = lambda df, col: float(window(df.reset_index())[col].mean())
    print(json.dumps({
        "classic_density": mean(classic, "density"),
        "mean_speed": mean(mean_speed, "speed"),
        "voronoi_density": mean(vdensity, "density"),
        "voronoi_speed": mean(vspeed, "speed"),
        "frames": f1 - f0,
        "pedpy_version": pedpy.__version__,
    }))


if __name__ == "__main__":
    main()
