"""Soundness sweep (cdpr_tools.sweep), short variant: random smooth trajectories on CoGiRo and
on the 6-cable robot; every FEASIBLE verdict checked by float quasi-static solvers.

The full sweep (20 trajectories) is scripts/sweep.sh.  Here:

* 3 random runs x 0.05 s (with configuration changes) with the sweep's own float reference
  (energy minimisation + Newton on the verdict's configuration + 6-subset enumeration);
* 2 random runs x 0.02 s with the test suite's independent oracle (test/oracles/quasi_static.py,
  no cdpr_monitor import) injected as the reference;
* a short run on the 12-cable robot;
* the check is not vacuous: perturbed verdicts (box moved by 1 um, wrong taut set, tension
  range moved) are reported as disagreements;
* the random trajectories stay inside their box and start at (start, I).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cdpr_monitor import params
from cdpr_monitor.certify import Status
from cdpr_monitor.interval import Interval
from cdpr_monitor.kinematics import inverse_kinematics, unknowns_from_pose
from cdpr_monitor.model import Model
from cdpr_monitor.tracker import TrackerSettings, initial_tracker
from cdpr_monitor.winch import WinchSegment
from cdpr_tools import sweep
from helpers.sweep_reference import ROBOTS, OracleReference
from helpers.sweep_reference import report as _report

PARAMS = Path(__file__).resolve().parents[2] / "params"


@pytest.mark.slow
def test_short_sweep_has_no_disagreement() -> None:
    t0 = time.perf_counter()
    # seed 4 and 0.1-2 mm of slack: configuration changes within the 0.05 s
    res = sweep.run_sweep(ROBOTS, 3, 0.05, seed=4, samples_per_segment=3, enumerate_every=10,
                          slack_range=(0.0001, 0.002))
    _report("3 trajectories x 0.05 s, sweep reference", res, time.perf_counter() - t0)
    assert res.runs == 3
    assert res.checked_segments >= 100 and res.samples >= 3 * 100
    assert res.certified_events >= 1  # verdicts right after certified configuration changes are checked too
    assert not res.disagreements, res.summary()
    assert not res.solver_failures, res.summary()
    assert len(res.undecidable) <= res.samples // 20, res.summary()  # near-tangency samples stay rare
    assert res.status_counts.get("FEASIBLE", 0) >= 0.9 * res.segments
    assert res.summary().splitlines()[0] == (
        f"checked {res.checked_segments} segments ({res.samples} samples), disagreements 0")


def test_short_sweep_against_the_test_oracle() -> None:
    t0 = time.perf_counter()
    res = sweep.run_sweep(ROBOTS, 2, 0.02, seed=5, samples_per_segment=3, reference=OracleReference,
                          enumerate_every=5)
    _report("2 trajectories x 0.02 s, test/oracles/quasi_static.py as the reference", res,
            time.perf_counter() - t0)
    assert res.checked_segments >= 20
    assert not res.disagreements, res.summary()
    assert not res.solver_failures, res.summary()


def test_short_run_on_the_twelve_cable_robot() -> None:
    """ring12 (12 cables, 6 of them given extra length): one random run of 0.01 s."""
    rng = np.random.default_rng(8)
    spec = sweep.random_spec(0, rng, PARAMS / "robot_12cable.yaml", 0.01)
    assert np.count_nonzero(spec.extra_length) == 6
    t0 = time.perf_counter()
    res = sweep.run_one(spec, samples_per_segment=3)
    _report("ring12, 0.01 s", res, time.perf_counter() - t0)
    assert res.checked_segments >= 5
    assert not res.disagreements and not res.solver_failures, res.summary()


@pytest.fixture(scope="module")
def one_verdict() -> tuple[Any, WinchSegment, dict[str, Any], sweep.Reference, sweep.Solution]:
    """A FEASIBLE verdict of CoGiRo (paper's start pose, CC 345678) and the float solution."""
    rp = params.load_robot(PARAMS / "cogiro.yaml")
    model = Model.from_params(rp)
    p, R = np.array([1.0, 0.0, 2.0]), np.eye(3)
    rho = inverse_kinematics(model, p, R)
    rho[:2] += 0.05
    seg = WinchSegment(0, 0.0, 1e-3, 0.005, rho, np.zeros(8), np.full(8, 0.01))
    settings = TrackerSettings.from_params(params.load_tracker(PARAMS / "tracker.yaml"))
    tr = initial_tracker(model, settings, (2, 3, 4, 5, 6, 7), unknowns_from_pose(model, p, R))
    rep = tr.process(seg)
    assert rep.status == Status.FEASIBLE and rep.verdict is not None
    robot = sweep.robot_dict(rp)
    ref = sweep.Reference(robot)
    sol = ref.solve(rep.verdict.taut, seg.length_at(rep.verdict.s_hi), p, R)
    assert sol is not None
    return rep.verdict, seg, robot, ref, sol


def test_check_agrees_on_a_true_verdict(one_verdict: Any) -> None:
    v, seg, robot, ref, sol = one_verdict
    for s in (v.s_lo, 0.5 * (v.s_lo + v.s_hi), v.s_hi):
        outcome, detail, taut, _ = sweep.check_verdict(ref, robot, v, seg.length_at(s), sol.p, sol.R,
                                                       sweep.Tolerances())
        assert outcome == "agree", detail
        assert taut == v.taut


def _shift(iv: Interval, i: int, by: float) -> Interval:
    lo, hi = iv.lo.copy(), iv.hi.copy()
    lo[i] += by
    hi[i] += by
    return Interval(lo, hi)


@pytest.mark.parametrize("mutation", ["box", "taut", "tension", "margin"])
def test_check_detects_a_wrong_verdict(one_verdict: Any, mutation: str) -> None:
    """The comparison is not vacuous: a verdict whose box is moved by 1 um (more than its
    width), which names another configuration, or whose tension / margin range is moved off
    the solution, is a disagreement."""
    v, seg, robot, ref, sol = one_verdict
    if mutation == "box":
        bad = v._replace(box=_shift(v.box, 4, 1e-6 + float(v.box.hi[4] - v.box.lo[4])))
    elif mutation == "taut":
        bad = v._replace(taut=(1, 3, 4, 5, 6, 7))
    elif mutation == "tension":
        bad = v._replace(tensions=_shift(v.tensions, 5, 1.0))
    else:
        bad = v._replace(margins=_shift(v.margins, 0, 1e-6 + float(v.margins.hi[0] - v.margins.lo[0])))
    outcome, detail, _, _ = sweep.check_verdict(ref, robot, bad, seg.length_at(v.s_hi), sol.p, sol.R,
                                                sweep.Tolerances())
    assert outcome == "disagree", (mutation, outcome, detail)
    print(f"\n[test_sweep] mutated {mutation}: {detail[:160]}")


class _StretchedMinimum(sweep.Reference):
    """A reference whose energy minimiser stops outside the feasible set (as SLSQP did in the
    bounded sweep of seed 4: two cables 6e-7 m too long), with another taut set."""

    def equilibrium(self, rho: Any, p0: Any, R0: Any, active_tol: float | None = None) -> sweep.Solution:
        eq = super().equilibrium(rho, p0, R0, active_tol)
        margins = eq.margins.copy()
        margins[[2, 4]] = -6e-7
        return sweep.Solution((3, 5, 6), eq.p, eq.R, eq.tensions, margins, eq.residual)


def test_infeasible_energy_minimum_is_a_solver_failure(one_verdict: Any) -> None:
    """An energy minimum that stretches a cable by more than the reference's taut tolerance is
    no quasi-static state: a solver failure, not a disagreement; the verdict's own solution is
    still checked (a wrong box remains a disagreement)."""
    v, seg, robot, _, sol = one_verdict
    ref = _StretchedMinimum(robot)
    rho = seg.length_at(v.s_hi)
    outcome, detail, _, _ = sweep.check_verdict(ref, robot, v, rho, sol.p, sol.R, sweep.Tolerances())
    assert outcome == "solver_failed" and "stretched by 6e-07 m" in detail, detail
    bad = v._replace(box=_shift(v.box, 4, 1e-6 + float(v.box.hi[4] - v.box.lo[4])))
    outcome, detail, _, _ = sweep.check_verdict(ref, robot, bad, rho, sol.p, sol.R, sweep.Tolerances())
    assert outcome == "disagree" and "reference coordinate 4" in detail, detail


def test_random_trajectory_is_smooth_and_inside_its_box() -> None:
    rng = np.random.default_rng(0)
    centre, half = np.array([0.0, 0.0, 2.0]), np.array([0.6, 0.6, 0.3])
    for _ in range(20):
        tr = sweep.FourierTrajectory.random(rng, centre, half, 0.5)
        p0, r0 = tr.pose(0.0)
        np.testing.assert_array_equal(p0, tr.start)
        np.testing.assert_allclose(r0, np.eye(3), atol=1e-15)
        ts = np.linspace(0.0, 0.5, 501)
        ps = np.array([tr.pose(t)[0] for t in ts])
        assert np.all(np.abs(ps - centre) <= half + 1e-12)
        speed = np.linalg.norm(np.diff(ps, axis=0), axis=1) / (ts[1] - ts[0])
        assert speed.max() < 0.6  # max_speed 0.5 m/s (plus the discretisation)
        for t in (0.1, 0.3):
            rot = tr.pose(t)[1]
            np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
            angle = np.arccos(np.clip(0.5 * (np.trace(rot) - 1.0), -1.0, 1.0))
            assert angle <= 0.08 + 1e-9
        np.testing.assert_array_equal(tr.pose(0.7)[0], tr.pose(0.5)[0])  # clamped after the end
