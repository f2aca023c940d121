"""Case files written for a test: a waypoint trajectory on CoGiRo from the paper's start state."""

from __future__ import annotations

import pathlib

import yaml

PARAMS = pathlib.Path(__file__).resolve().parents[2] / "params"
PAPER_START = {"configuration": [3, 4, 5, 6, 7, 8], "extra_length": {1: 0.05, 2: 0.05}}
#: the 5 s waypoint plan of scripts/bench_forecast.py (``five_second_plan``) as trajectory-file
#: waypoints: two legs with a hold after each, then a last leg; tests take its first waypoints
BENCH_PLAN = (
    {"t": 0.0, "position": [1.0, 0.0, 2.0], "rpy": [0.0, 0.0, 0.0]},
    {"t": 1.2, "position": [0.4, 0.5, 2.3], "rpy": [0.0, 0.0, 0.0]},
    {"hold": 0.5},
    {"t": 3.0, "position": [-0.3, 0.2, 1.8], "rpy": [0.0, 0.0, 0.08]},
    {"hold": 0.5},
    {"t": 5.0, "position": [0.5, -0.4, 2.0], "rpy": [0.0, 0.0, 0.0]},
)


def waypoint_case(folder: pathlib.Path, name: str, waypoints: list[dict] | tuple[dict, ...]) -> pathlib.Path:
    """Write ``traj.yaml`` (kind waypoints, the paper's start state: CC 345678, 5 cm of slack on
    cables 1 and 2) and ``case.yaml`` (CoGiRo, the shipped controller and tracker) into
    ``folder``; the case file's path."""
    (folder / "traj.yaml").write_text(yaml.safe_dump({
        "trajectory": {"kind": "waypoints", "waypoints": list(waypoints)}, "initial_state": PAPER_START}))
    (folder / "case.yaml").write_text(yaml.safe_dump({"case": {
        "name": name, "robot": str(PARAMS / "cogiro.yaml"), "controller": str(PARAMS / "controller.yaml"),
        "trajectory": "traj.yaml", "tracker": str(PARAMS / "tracker.yaml")}}))
    return folder / "case.yaml"
