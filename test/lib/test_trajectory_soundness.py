"""Soundness of the certificates on trajectories that are not the circle (issue 21, item 1):
CoGiRo, from the paper's start state (CC 345678, 5 cm of slack on cables 1 and 2), on

* a waypoint trajectory with two holds and orientation changes (quaternion and roll-pitch-yaw
  waypoints, one crossed at speed), written to a temporary file;
* the shipped CSV figure of eight (params/case_figure_eight.yaml, derivatives estimated).

Checked against the references that share no code with cdpr_monitor (test/oracles): at sample
times of FEASIBLE verdicts the 50-digit solution of the verdict's configuration lies inside its
pose box, tensions and slack margins, and the float quasi-static solvers (energy minimisation,
6-subset enumeration) find its taut set; every certified change's enclosure contains the
50-digit event time.  The mp solver is walked from the first pose (1, 0, 2), R = I.
"""

from __future__ import annotations

import pathlib

import mpmath
import numpy as np
import pytest
import yaml
from mpmath import mp

from cdpr_monitor import runner
from cdpr_monitor.params import configuration_label, load_case
from helpers.soundness import DPS, check_verdicts, mp_event, mpf, sample_segments
from oracles.mp_reference import load_robot_yaml

PARAMS = pathlib.Path(__file__).resolve().parents[2] / "params"
DURATION = 0.32  # s: the start state's changes of the first 0.3 s
N_SEGMENTS = 40

WAYPOINTS = [
    {"t": 0.0, "position": [1.0, 0.0, 2.0], "rpy": [0.0, 0.0, 0.0]},
    {"dt": 0.1, "position": [0.985, 0.01, 1.99], "quaternion": [0.0, 0.0, 0.0099998, 0.99995]},  # yaw 0.02
    {"hold": 0.05},
    {"dt": 0.08, "position": [0.97, 0.02, 2.0], "rpy": [0.01, -0.01, 0.0],
     "velocity": [-0.1, 0.05, 0.05], "angular_velocity": [0.0, 0.0, -0.1]},
    {"dt": 0.05, "position": [0.965, 0.025, 2.002], "rpy": [0.01, -0.01, -0.005]},
    {"hold": 0.1},
]


def _waypoint_case(folder: pathlib.Path) -> pathlib.Path:
    (folder / "traj.yaml").write_text(yaml.safe_dump({
        "trajectory": {"kind": "waypoints", "waypoints": WAYPOINTS},
        "initial_state": {"configuration": [3, 4, 5, 6, 7, 8], "extra_length": {1: 0.05, 2: 0.05}},
    }))
    (folder / "case.yaml").write_text(yaml.safe_dump({"case": {
        "name": "waypoints_soundness", "robot": str(PARAMS / "cogiro.yaml"),
        "controller": str(PARAMS / "controller.yaml"), "trajectory": "traj.yaml",
        "tracker": str(PARAMS / "tracker.yaml")}}))
    return folder / "case.yaml"


@pytest.fixture(scope="module", params=["waypoints", "csv"])
def run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> runner.RunResult:
    if request.param == "waypoints":
        case = load_case(_waypoint_case(tmp_path_factory.mktemp("waypoints")))
        assert case.trajectory.kind == "waypoints" and sum("(hold)" in r for r in case.trajectory.table.rows) == 2
    else:
        case = load_case(PARAMS / "case_figure_eight.yaml")
        assert case.trajectory.kind == "csv"
    res = runner.run_case(case, DURATION, keep=True)
    print(f"\n[test_trajectory_soundness] {request.param}: {dict(res.status_counts)}, events "
          f"{[(round(e.t_lower, 7), configuration_label(e.after) if e.after else None) for e in res.events]}")
    return res


@pytest.fixture(scope="module")
def robot() -> dict:
    return load_robot_yaml(PARAMS / "cogiro.yaml")


@pytest.mark.slow
def test_feasible_verdicts_contain_the_mp_solution_and_the_float_solvers_agree(
        run: runner.RunResult, robot: dict) -> None:
    assert dict(run.status_counts) == {"FEASIBLE": len(run.reports)}, run.status_counts
    rng = np.random.default_rng(21)
    # the mp solution at 3 times of each verdict, the float solvers at the middle one
    tally = check_verdicts(run, robot, sample_segments(run, N_SEGMENTS, around=(-1, 1)),
                           lambda v: [v.s_lo, float(v.s_lo + rng.random() * (v.s_hi - v.s_lo)), v.s_hi],
                           float_at=(1,))
    checked, floats = tally.mp, tally.energy
    print(f"\n[test_trajectory_soundness] {checked} mp solutions inside verdicts, {floats} float solver checks")
    assert checked >= 3 * N_SEGMENTS and floats >= N_SEGMENTS // 2


@pytest.mark.slow
def test_certified_changes_contain_the_mp_event_time(run: runner.RunResult, robot: dict) -> None:
    certified = [e for e in run.events if e.certified]
    assert len(certified) >= 4 and len(certified) == len(run.events)
    for ev in certified:
        k, t, _ = mp_event(run, robot, ev)
        seg = run.segments[k]
        with mp.workdps(DPS):
            t_abs = mpf(seg.start) + t
            assert mpf(ev.t_lower) <= t_abs <= mpf(ev.t_upper), (
                f"change {configuration_label(ev.before)} -> {configuration_label(ev.after)} (cable {ev.cable + 1}): "
                f"mp time {mpmath.nstr(t_abs, 20)} s outside [{ev.t_lower!r}, {ev.t_upper!r}]")
