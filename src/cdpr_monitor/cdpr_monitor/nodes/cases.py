"""Loading the case (robot, controller, trajectory, tracker) a node runs with, and the
controller overrides of its parameters.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from .. import params

# --------------------------------------------------------------------------- case loading


def add_case_arguments_help(parser: argparse.ArgumentParser) -> None:
    """Add the epilog on ``--ros-args`` and parameter files to a node's ``--help``."""
    parser.epilog = (
        "ROS arguments follow --ros-args, e.g. --ros-args --params-file params/nodes/<node>.yaml "
        "-p duration:=0.1 (parameters are listed in docs/nodes.md)."
    )


def load_case(
    case_file: str = "",
    robot_file: str = "",
    controller_file: str = "",
    trajectory_file: str = "",
    tracker_file: str = "",
) -> Any:
    """The case file (``''``: params/paper_case.yaml) with any of its files replaced."""
    case = params.load_case(case_file or None)
    changes: dict[str, Any] = {}
    if robot_file:
        changes["robot"] = params.load_robot(robot_file)
    robot = changes.get("robot", case.robot)
    if controller_file:
        changes["controller"] = params.load_controller(controller_file)
    if trajectory_file:
        changes["trajectory"], changes["initial_state"] = params.load_trajectory(
            trajectory_file, robot.n_cables
        )
    elif robot_file and robot.n_cables != case.robot.n_cables:
        raise params.ParamsError(
            f"robot {robot_file} has {robot.n_cables} cables but the trajectory's initial state "
            f"is for {case.robot.n_cables}: give trajectory_file too"
        )
    if tracker_file:
        changes["tracker"] = params.load_tracker(tracker_file)
    return dataclasses.replace(case, **changes) if changes else case


def override_controller(
    case: Any,
    gain: float = 0.0,
    actuator_time_constant: float = 0.0,
    inner_period: float = 0.0,
    outer_period: float = 0.0,
) -> Any:
    """The case with controller values replaced where the argument is > 0 (0 keeps the file's)."""
    ctl = case.controller
    inner = inner_period if inner_period > 0 else ctl.inner_period
    outer = outer_period if outer_period > 0 else ctl.outer_period
    n = params.inner_per_outer(outer, inner)
    if n is None:
        raise params.ParamsError(
            f"outer_period {outer} s must be an integer multiple (>= 2) of inner_period {inner} s"
        )
    new = dataclasses.replace(
        ctl,
        gain=gain if gain > 0 else ctl.gain,
        actuator_time_constant=actuator_time_constant if actuator_time_constant > 0
        else ctl.actuator_time_constant,
        inner_period=inner,
        outer_period=outer,
        inner_per_outer=n,
    )
    return dataclasses.replace(case, controller=new)


