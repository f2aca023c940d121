"""Time to forecast a plan (cdpr_monitor.forecast.check_trajectory, ROS-free, one thread).

    taskset -c 0 .venv/bin/cdpr-python scripts/bench_forecast.py [--repeat 5]

Forecasts the paper's 20 s circle (CoGiRo, from its initial state), its first 5 s, and a 5 s
waypoint plan (a pick-and-place-like path through 6 waypoints with two holds, from rest at its
first pose with the paper's 5 cm of slack on cables 1 and 2), ``--repeat`` times each after one
warm-up run (compiled kernel loaded), and prints the best and the median wall and CPU times,
the changes and the verdict; then the same plan tracked by ``runner.run_case`` (what
``cdpr-monitor track`` / ``bench`` run) for the circle, so that the forecast's own overhead shows
on a loaded machine too.  Targets (issue 21): a 20 s plan within 1 s on one core, a 5 s plan
within 0.3 s.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from cdpr_monitor import fastcert, fastrun, runner
from cdpr_monitor.forecast import AtRest, check_trajectory
from cdpr_monitor.kinematics import rotation_from_rpy
from cdpr_monitor.model import Model
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import TrackerSettings
from cdpr_monitor.trajectory import CircleTrajectory
from cdpr_monitor.waypoints import WaypointTrajectory


def five_second_plan() -> WaypointTrajectory:
    """6 waypoints over 5 s around CoGiRo's workspace centre, with two holds and a yaw."""
    times = np.array([0.0, 1.2, 1.7, 3.0, 3.5, 5.0])
    positions = np.array([[1.0, 0.0, 2.0], [0.4, 0.5, 2.3], [0.4, 0.5, 2.3],
                          [-0.3, 0.2, 1.8], [-0.3, 0.2, 1.8], [0.5, -0.4, 2.0]])
    yaw = [0.0, 0.0, 0.0, 0.08, 0.08, 0.0]
    rotations = np.stack([rotation_from_rpy(np.array([0.0, 0.0, a])) for a in yaw])
    return WaypointTrajectory.through(times, positions, rotations)


def main() -> None:
    """Print the figures of both plans."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed runs per plan (after one warm-up run)")
    args = ap.parse_args()
    fastcert.warm_up()
    fastrun.warm_up()
    case = load_case()
    model = Model.from_params(case.robot)
    settings = TrackerSettings.from_params(case.tracker)
    start = AtRest(case.initial_state.configuration, case.initial_state.extra_length)
    circle = CircleTrajectory.from_params(case.trajectory)
    plans = [("20 s circle (paper case)", circle, 20.0, 1.0),
             ("5 s of the circle", circle, 5.0, 0.3),
             ("5 s waypoint plan with holds", five_second_plan(), 5.0, 0.3)]
    for name, traj, duration, target in plans:
        check_trajectory(model, case.controller, settings, traj, start, duration)  # warm-up
        walls, cpus = [], []
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            f = check_trajectory(model, case.controller, settings, traj, start, duration)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        print(f"{name}: {f.checked:.3f} s plan, {f.segments} segments: wall best {min(walls):.3f} s, median "
              f"{statistics.median(walls):.3f} s; CPU best {min(cpus):.3f} s over {args.repeat} runs "
              f"(target {target:g} s: {'met' if min(walls) <= target else 'NOT met'} in wall time); "
              f"{len(f.changes)} changes, verdict {f.verdict.outcome.name}, segments {dict(f.status_counts)}")
        if traj is circle:
            walls, cpus = [], []
            for _ in range(args.repeat):
                t0, c0 = time.perf_counter(), time.process_time()
                runner.run_case(case, duration)
                walls.append(time.perf_counter() - t0)
                cpus.append(time.process_time() - c0)
            print(f"  the same plan by runner.run_case (cdpr-monitor track): wall best {min(walls):.3f} s, "
                  f"median {statistics.median(walls):.3f} s; CPU best {min(cpus):.3f} s")


if __name__ == "__main__":
    main()
