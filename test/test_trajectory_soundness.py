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
from cdpr_monitor.certify import Status
from cdpr_monitor.params import configuration_label, load_case
from cdpr_monitor.tracker import Cause
from cdpr_monitor.verdict import Verdict
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_event_time, mp_lengths, mp_solve_configuration
from oracles.quasi_static import equilibrium_by_energy, feasible_six_subsets

PARAMS = pathlib.Path(__file__).resolve().parents[1] / "params"
DPS = 50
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


def mpf(x: float) -> mpmath.mpf:
    return mpmath.mpf(float(x))


def seg_dict(seg: WinchSegment) -> dict:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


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


class Walker:
    """50-digit solutions along increasing times, each warm-started from the previous one."""

    def __init__(self, robot: dict) -> None:
        self.robot = robot
        self.p: object = np.array([1.0, 0.0, 2.0])
        self.R: object = np.eye(3)

    def solve(self, taut: tuple[int, ...], seg: WinchSegment, s: object):
        res = mp_solve_configuration(self.robot, taut, mp_lengths(seg_dict(seg), s, DPS), self.p, self.R, dps=DPS)
        self.p, self.R = res.p, res.R
        return res

    def pose_float(self) -> tuple[np.ndarray, np.ndarray]:
        p = np.array([float(v) for v in self.p])  # type: ignore[attr-defined]
        r = np.array([[float(self.R[i, j]) for j in range(3)] for i in range(3)])  # type: ignore[index]
        return p, r


def check_verdict_contains(v: Verdict, sol, where: str) -> None:
    assert v.box is not None and v.tensions is not None and v.margins is not None
    for i in range(12):
        assert mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpf(v.box.hi[i]), f"{where}: pose coordinate {i} outside the box"
    for c in range(len(sol.margins)):
        if c in v.taut:
            t = sol.tensions[c]
            assert t > 0 and mpf(v.tensions.lo[c]) <= t <= mpf(v.tensions.hi[c]), (
                f"{where}: tension of cable {c + 1} = {mpmath.nstr(t, 20)} N outside "
                f"[{v.tensions.lo[c]!r}, {v.tensions.hi[c]!r}]")
        else:
            g = sol.margins[c]
            assert g > 0 and mpf(v.margins.lo[c]) <= g <= mpf(v.margins.hi[c]), (
                f"{where}: margin of cable {c + 1} = {mpmath.nstr(g, 20)} m outside "
                f"[{v.margins.lo[c]!r}, {v.margins.hi[c]!r}]")


def _samples(run: runner.RunResult) -> list[int]:
    ok = [i for i, r in enumerate(run.reports) if r.verdict is not None and r.verdict.status == Status.FEASIBLE]
    chosen = {j for i, r in enumerate(run.reports) if r.events for j in (i - 1, i + 1) if j in ok}
    rest = [i for i in ok if i not in chosen]
    chosen |= {rest[int(k)] for k in np.linspace(0, len(rest) - 1, max(0, N_SEGMENTS - len(chosen)))}
    return sorted(chosen)


@pytest.mark.slow
def test_feasible_verdicts_contain_the_mp_solution_and_the_float_solvers_agree(
        run: runner.RunResult, robot: dict) -> None:
    assert dict(run.status_counts) == {"FEASIBLE": len(run.reports)}, run.status_counts
    rng = np.random.default_rng(21)
    walker = Walker(robot)
    checked = floats = 0
    for k in _samples(run):
        rep, seg = run.reports[k], run.segments[k]
        v = rep.verdict
        assert v is not None
        times = [v.s_lo, float(v.s_lo + rng.random() * (v.s_hi - v.s_lo)), v.s_hi]
        for j, s in enumerate(times):
            sol = walker.solve(v.taut, seg, s)
            where = f"segment {k} (t = {seg.start + s:.9f} s, CC {configuration_label(v.taut)})"
            check_verdict_contains(v, sol, where)
            checked += 1
            if j != 1:
                continue
            rho = [float(x) for x in mp_lengths(seg_dict(seg), s, DPS)]
            min_margin = min(float(sol.margins[c]) for c in range(len(rho)) if c not in v.taut)
            min_tension = min(float(t) for t in sol.tensions.values())
            if min_margin < 1e-8 or min_tension < 1.0:
                continue  # closer to a change than the float solvers resolve
            p0, r0 = walker.pose_float()
            p0 = p0 + np.array([1e-3, -1e-3, 1e-3])  # do not start on the answer
            if len(v.taut) == 6:
                subsets = [sub for sub, *_ in feasible_six_subsets(robot, rho, p0, r0)]
                assert v.taut in subsets, f"{where}: enumeration finds {subsets}"
            _, _, taut_e, _ = equilibrium_by_energy(robot, rho, p0, r0, active_tol=min(1e-7, 0.1 * min_margin))
            assert tuple(sorted(taut_e)) == v.taut, f"{where}: energy minimisation finds {sorted(taut_e)}"
            floats += 1
    print(f"\n[test_trajectory_soundness] {checked} mp solutions inside verdicts, {floats} float solver checks")
    assert checked >= 3 * N_SEGMENTS and floats >= N_SEGMENTS // 2


@pytest.mark.slow
def test_certified_changes_contain_the_mp_event_time(run: runner.RunResult, robot: dict) -> None:
    certified = [e for e in run.events if e.certified]
    assert len(certified) >= 4 and len(certified) == len(run.events)
    for ev in certified:
        k = next(i for i, r in enumerate(run.reports) if ev in r.events)
        seg = run.segments[k]
        kind = "taut" if ev.cause == Cause.CABLE_BECAME_TAUT else "zero_tension"
        with mp.workdps(DPS):
            lo = max(mpf(0), mpf(ev.t_lower) - mpf(seg.start) - mpf(1e-6))
            hi = min(mpf(seg.duration), mpf(ev.t_upper) - mpf(seg.start) + mpf(1e-6))
        walker = Walker(robot)
        walker.solve(ev.before, seg, 0.0)  # from (1, 0, 2), I: the platform is within cm of it here
        walker.solve(ev.before, seg, lo)
        t = mp_event_time(robot, ev.before, seg_dict(seg), ev.cable, kind, lo, hi, walker.p, walker.R, dps=DPS)
        with mp.workdps(DPS):
            t_abs = mpf(seg.start) + t
            assert mpf(ev.t_lower) <= t_abs <= mpf(ev.t_upper), (
                f"change {configuration_label(ev.before)} -> {configuration_label(ev.after)} (cable {ev.cable + 1}): "
                f"mp time {mpmath.nstr(t_abs, 20)} s outside [{ev.t_lower!r}, {ev.t_upper!r}]")
