"""Latency of the live forecast: from a plan's arrival to its FORECAST alarms.

    taskset -c 0 .venv/bin/cdpr-python scripts/bench_live_forecast.py [--repeat 3]

What trajectory_checker (``nodes/plan_forecast.py``) and the certifier
(``nodes/forecast_alarms.py``) do between a plan's ``trajectory_msgs/MultiDOFJointTrajectory``
and the certifier's FORECAST alarms, in one thread of this process (no ROS transport: add the
delivery of two messages, well under a millisecond each on one machine): the message converted
(``plan_msgs.plan_from_msg``), the forecast from winch_sim's initial state
(``forecast.check_trajectory``), its changes as ``ConfigurationChange`` messages in simulated
time and the ``Forecast`` message, then the alarm rule (``forecast_warning.slack_warnings``).
Plans: the paper's circle (CoGiRo, 20 s for a turn) as a planner would send it, a point every
0.1 s with its velocity and acceleration: its first 5 s (51 points) and the whole 20 s (201
points).  Prints the best and median wall time and the best CPU time of ``--repeat`` runs after a
warm-up.  Targets (issue 21): a 20 s plan within 1 s on one core, a 5 s plan within 0.3 s.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
from geometry_msgs.msg import Transform, Twist
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from cdpr_monitor import fastcert
from cdpr_monitor.forecast import LiveState, check_trajectory
from cdpr_monitor.forecast_warning import slack_warnings, to_simulated_time
from cdpr_monitor.kinematics import inverse_kinematics, quaternion_from_rotation
from cdpr_monitor.model import Model
from cdpr_monitor.nodes import messages
from cdpr_monitor.nodes.forecast_alarms import forecast_change
from cdpr_monitor.nodes.plan_msgs import plan_from_msg
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import TrackerSettings
from cdpr_monitor.trajectory import CircleTrajectory
from cdpr_msgs.msg import Forecast


def circle_message(circle: CircleTrajectory, duration: float, step: float = 0.1) -> MultiDOFJointTrajectory:
    """The first ``duration`` s of ``circle`` as a planner's message (a point every ``step`` s)."""
    omega = 2.0 * math.pi / circle.duration
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = "world"
    msg.joint_names = ["platform"]
    q = quaternion_from_rotation(circle.rotation)
    for k in range(round(duration / step) + 1):
        t = k * step
        a = circle.start_angle + omega * t
        p, _ = circle.pose(t)
        pt = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        tf.translation.x, tf.translation.y, tf.translation.z = (float(v) for v in p)
        tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = (float(v) for v in q)
        v, acc = Twist(), Twist()
        v.linear.x, v.linear.y = -circle.radius * omega * math.sin(a), circle.radius * omega * math.cos(a)
        acc.linear.x, acc.linear.y = (-circle.radius * omega**2 * math.cos(a), -circle.radius * omega**2 * math.sin(a))
        pt.transforms, pt.velocities, pt.accelerations = [tf], [v], [acc]
        pt.time_from_start.sec, pt.time_from_start.nanosec = int(t), round((t - int(t)) * 1e9)
        msg.points.append(pt)
    return msg


def plan_to_alarms(msg: MultiDOFJointTrajectory, model: Model, case: object, settings: TrackerSettings,
                   start: LiveState) -> tuple[Forecast, int]:
    """A plan message to its Forecast message and the number of FORECAST alarms."""
    traj = plan_from_msg(msg).trajectory
    f = check_trajectory(model, case.controller, settings, traj, start, float(traj.duration))  # type: ignore[attr-defined]
    out = Forecast()
    out.kind, out.plan, out.outcome_name = Forecast.FORECAST, 1, f.verdict.outcome.name
    changes = []
    for c in f.changes:
        m = messages.change_msg(c.event, model.n_cables)
        m.t_lower, m.t_upper = to_simulated_time(0.0, m.t_lower, m.t_upper)
        changes.append(m)
    out.changes = changes
    warnings = slack_warnings([forecast_change(c) for c in out.changes], 0.0, 1, out.outcome_name)
    return out, len(warnings)


def main() -> None:
    """Print the figures of both plans."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per plan (after one warm-up run)")
    args = ap.parse_args()
    fastcert.warm_up()
    case = load_case()
    model = Model.from_params(case.robot)
    settings = TrackerSettings.from_params(case.tracker)
    circle = CircleTrajectory.from_params(case.trajectory)
    p, rot = circle.pose(0.0)
    init = case.initial_state
    start = LiveState(inverse_kinematics(model, p, rot) + init.extra_length, np.asarray(init.actuator_velocity),
                      tuple(init.configuration), p, rot)
    for duration, target in ((5.0, 0.3), (20.0, 1.0)):
        msg = circle_message(circle, duration)
        plan_to_alarms(msg, model, case, settings, start)  # warm-up
        walls, cpus = [], []
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            out, n_alarms = plan_to_alarms(msg, model, case, settings, start)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        print(f"{duration:g} s plan ({len(msg.points)} points): plan arrival -> FORECAST alarms: wall best "
              f"{min(walls):.3f} s, median {statistics.median(walls):.3f} s; CPU best {min(cpus):.3f} s over "
              f"{args.repeat} runs (target {target:g} s: {'met' if min(walls) <= target else 'NOT met'} in wall "
              f"time); {len(out.changes)} changes, {n_alarms} FORECAST alarms, verdict {out.outcome_name}")


if __name__ == "__main__":
    main()
