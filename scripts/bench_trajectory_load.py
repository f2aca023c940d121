"""Cost of loading a CSV trajectory of timed poses (issue 21 target: a 10 000-row CSV within 0.5 s).

    .venv/bin/cdpr-python scripts/bench_trajectory_load.py [--rows 10000] [--repeat 5] [--velocities]

Writes a CSV of ``--rows`` rows (a figure of eight over rows / 100 s at 100 Hz, columns
t,x,y,z,qx,qy,qz,qw; with ``--velocities`` also vx,vy,vz,wx,wy,wz) to a temporary folder and a
trajectory file pointing at it, then prints the best wall time of ``--repeat`` runs of each step:
reading the CSV (``posetable.read_pose_csv``), loading the trajectory file with the range check
against CoGiRo (``params.load_trajectory``, which reads the CSV), building the interpolation
(``trajectory.trajectory_from_params``), and both (what a user waits for), and the time of one
``pose(t)`` call.  A benchmark that prints figures, not a timed test.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import tempfile
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from cdpr_monitor import params
from cdpr_monitor.kinematics import quaternion_from_rotation, rotation_from_rpy
from cdpr_monitor.posetable import read_pose_csv
from cdpr_monitor.trajectory import trajectory_from_params


def write_csv(path: pathlib.Path, rows: int, velocities: bool) -> None:
    """A figure of eight around (1, 0, 2) m at 100 Hz, yaw and roll turning with it."""
    period = rows / 100.0
    lines = ["t,x,y,z,qx,qy,qz,qw" + (",vx,vy,vz,wx,wy,wz" if velocities else "")]
    for k in range(rows):
        t = k * period / (rows - 1)
        s = 2.0 * math.pi * t / period
        q = quaternion_from_rotation(rotation_from_rpy(np.array([0.03 * math.sin(2 * s), 0.0, 0.2 * math.sin(s)])))
        vals = [t, 1.0 - 0.25 * (1.0 - math.cos(s)), 0.5 * math.sin(s), 2.0 + 0.1 * math.sin(2 * s), *q]
        if velocities:
            w = 2.0 * math.pi / period
            vals += [-0.25 * w * math.sin(s), 0.5 * w * math.cos(s), 0.2 * w * math.cos(2 * s), 0.0, 0.0, 0.0]
        lines.append(",".join(f"{v:.12g}" for v in vals))
    path.write_text("\n".join(lines) + "\n")


def best(f: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """The smallest wall time (s) of ``repeat`` calls of ``f`` and its last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=int, default=10_000, help="CSV rows (default 10000)")
    ap.add_argument("--repeat", type=int, default=5, help="runs of each step; the best is printed")
    ap.add_argument("--velocities", action="store_true", help="also velocity columns (nothing estimated)")
    args = ap.parse_args()
    robot = params.load_robot(params.default_params_dir() / "cogiro.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        csv = folder / "poses.csv"
        write_csv(csv, args.rows, args.velocities)
        traj_file = folder / "traj.yaml"
        traj_file.write_text("trajectory:\n  kind: csv\n  file: poses.csv\n"
                             "initial_state:\n  configuration: [3, 4, 5, 6, 7, 8]\n")
        size = csv.stat().st_size
        t_read, _ = best(lambda: read_pose_csv(csv), args.repeat)
        t_load, (traj, _) = best(lambda: params.load_trajectory(traj_file, robot.n_cables, robot), args.repeat)
        t_build, built = best(lambda: trajectory_from_params(traj), args.repeat)

        def both() -> Any:
            return trajectory_from_params(params.load_trajectory(traj_file, robot.n_cables, robot)[0])

        t_both, _ = best(both, args.repeat)
        ts = np.linspace(0.0, built.duration, 2000)
        t_pose, _ = best(lambda: [built.pose(float(t)) for t in ts], args.repeat)
    print(f"CSV: {args.rows} rows, {size / 1e6:.2f} MB, {traj.duration:g} s of trajectory, "
          f"derivatives {'given (velocity columns)' if args.velocities else 'estimated'}; best of {args.repeat}:")
    print(f"  read_pose_csv                       {1e3 * t_read:8.1f} ms")
    print(f"  load_trajectory (+ range check)     {1e3 * t_load:8.1f} ms")
    print(f"  trajectory_from_params (interp.)    {1e3 * t_build:8.1f} ms")
    print(f"  load + build                        {1e3 * t_both:8.1f} ms  (target 500 ms)")
    print(f"  pose(t)                             {1e6 * t_pose / len(ts):8.1f} us per call")


if __name__ == "__main__":
    main()
