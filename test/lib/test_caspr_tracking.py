"""CoGiRo and IPAnema_2 tracked on one of their own CASPR trajectories (issue 21, item 2).

The robot comes from CASPR's model files (cdpr_monitor.caspr), the desired trajectory from
CASPR's trajectory XML; the paper's controller (params/controller.yaml) follows it and the
tracker certifies the winch segments.  The start is not declared: the robot is assumed at rest
at the trajectory's first pose with every cable at its inverse-kinematics length there
(docs/caspr.md), and the tracker acquires the configuration itself.

Soundness is checked against the independent oracles of test/oracles: the 50-digit mpmath solver
(robot numbers read here straight from the XML text, not through cdpr_monitor.caspr) must lie
inside every sampled certified verdict (pose box, tensions, slack margins), and the float
quasi-static solvers (6-subset enumeration, energy minimisation) must agree on the configuration.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mpmath
import numpy as np
import pytest

from cdpr_monitor import caspr
from cdpr_monitor.certify import Status
from cdpr_monitor.controller import WinchController
from cdpr_monitor.kinematics import inverse_kinematics, pose_from_unknowns, unknowns_from_pose
from cdpr_monitor.model import Model
from cdpr_monitor.params import load_controller, load_tracker
from cdpr_monitor.tracker import Tracker, TrackerSettings
from cdpr_monitor.verdict import Cause, SegmentReport, Verdict
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import mp_event_time, mp_lengths, mp_solve_configuration
from oracles.quasi_static import equilibrium_by_energy, feasible_six_subsets

PARAMS = Path(__file__).resolve().parents[2] / "params"
MODELS = PARAMS / "caspr" / "models"
DPS = 50
REST = 0.5  # s tracked after the trajectory's end (the platform comes to rest)
SAMPLES = 14  # certified segments checked against the oracles per run

#: (model, trajectory id): CoGiRo's general_1 (3 points, 4 s, 0.5 rad of roll) and general_3 (its
#: certified changes, 5-cable configurations among them), IPAnema_2's traj_y_up_slow (1.5 m along y in 5 s)
RUNS = [("CoGiRo", "general_1"), ("CoGiRo", "general_3"), ("IPAnema_2", "traj_y_up_slow")]
CERTIFIED_CHANGES = {("CoGiRo", "general_1"): 0, ("CoGiRo", "general_3"): 5, ("IPAnema_2", "traj_y_up_slow"): 0}


def _vec(text: str | None) -> list[float]:
    return [float(v) for v in (text or "").split()]


def oracle_robot(name: str, reference: list[Any]) -> dict[str, Any]:
    """The oracle's robot dict (test/oracles/mp_reference.load_robot_yaml's fields) read from the
    CASPR XML text with xml.etree (attachment_reference "joint": platform frame)."""
    folder = MODELS / name
    body = ET.parse(folder / f"{name}_bodies.xml").getroot()
    phys = body.find("links/link_rigid/physical")
    assert phys is not None
    root = ET.parse(folder / f"{name}_cables.xml").getroot()
    cset = next(s for s in root.findall("cable_set") if s.get("id") == root.get("default_cable_set"))
    a, b = [], []
    for cable in cset.findall("cable_ideal"):
        assert cable.get("attachment_reference") == "joint"
        atts = {int(x.findtext("link") or -1): _vec(x.findtext("location")) for x in cable.iter("attachment")}
        a.append(atts[0])
        b.append(atts[1])
    A, B = np.array(a), np.array(b)
    com = np.array(_vec(phys.findtext("com_location")))
    mass = float(phys.findtext("mass") or "nan")
    grav = np.array([0.0, 0.0, -9.81])
    return {"name": name, "m": len(a), "A": A, "b": B, "mass": mass, "com": com, "gravity": grav, "ref": reference,
            "A_mp": [mpmath.matrix(list(x)) for x in A], "b_mp": [mpmath.matrix(list(x)) for x in B],
            "mass_mp": mpmath.mpf(mass), "com_mp": mpmath.matrix(list(com)), "gravity_mp": mpmath.matrix(list(grav))}


@dataclass
class Run:
    name: str
    trajectory_id: str
    model: Model
    tracker: Tracker
    duration: float
    reports: list[SegmentReport]
    segments: list[WinchSegment]


def _track(name: str, trajectory_id: str) -> Run:
    bodies, cables, trajectories = caspr.caspr_model_files(MODELS / name)
    robot = caspr.load_caspr_robot(bodies, cables)
    traj = caspr.load_caspr_trajectory(trajectories, trajectory_id, caspr.joint_range(bodies))
    model = Model.from_params(robot)
    p, rot = traj.pose(0.0)
    rho0 = inverse_kinematics(model, p, rot)  # assumed: at rest at the first pose, every cable at length
    ctl = WinchController(model, load_controller(PARAMS / "controller.yaml"), traj, rho0, np.zeros(model.n_cables))
    settings = TrackerSettings.from_params(load_tracker(PARAMS / "tracker.yaml"))
    tracker = Tracker(model=model, settings=settings, taut=None, guess=unknowns_from_pose(model, p, rot))
    reports, segments = [], []
    for seg in ctl.segments(traj.duration + REST):
        reports.append(tracker.process(seg))
        segments.append(seg)
    return Run(name, trajectory_id, model, tracker, traj.duration, reports, segments)


@pytest.fixture(scope="module", params=RUNS, ids=[f"{m}-{t}" for m, t in RUNS])
def run(request: pytest.FixtureRequest) -> Run:
    return _track(*request.param)


def _seg(seg: WinchSegment) -> dict[str, Any]:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


def _robot_for(run: Run, name: str) -> dict[str, Any]:
    m = run.model
    ref: list[Any] = [list(map(float, m.reference_points[i])) for i in range(4)]
    return oracle_robot(name, ref)


def _check(v: Verdict, sol: Any, where: str) -> None:
    assert v.box is not None and v.tensions is not None and v.margins is not None
    for i in range(12):
        assert mpmath.mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpmath.mpf(v.box.hi[i]), f"{where}: pose coordinate {i}"
    for c in range(len(sol.margins)):
        if c in v.taut:
            t = sol.tensions[c]
            assert t > 0, f"{where}: taut cable {c + 1} has tension {t}"
            assert mpmath.mpf(v.tensions.lo[c]) <= t <= mpmath.mpf(v.tensions.hi[c]), f"{where}: tension {c + 1}"
        else:
            g = sol.margins[c]
            assert mpmath.mpf(v.margins.lo[c]) <= g <= mpmath.mpf(v.margins.hi[c]), f"{where}: margin {c + 1}"
            if v.status == Status.FEASIBLE or c not in v.near_taut:
                assert g > 0, f"{where}: slack cable {c + 1} has margin {g}"
            else:
                assert abs(g) <= run_delta, f"{where}: near-taut cable {c + 1} margin {g}"


run_delta = 1e-8  # the tracker's near_taut tolerance (params/tracker.yaml), checked below


def test_tracked_from_rest_and_mostly_certified(run: Run) -> None:
    """The start is acquired at rest at t = 0 (NEAR_TAUT: every cable at length, the sign of two
    slack margins not decided), then the motion is certified FEASIBLE on most segments."""
    assert run.tracker.settings.near_taut == run_delta
    first = run.reports[0]
    assert first.status == Status.NEAR_TAUT and first.taut is not None and len(first.taut) == 6, first
    assert first.events and first.events[0].after == first.taut
    counts = Counter(Status(r.status).name for r in run.reports)
    moving = [r for r, s in zip(run.reports, run.segments, strict=True) if s.end <= run.duration]
    feasible = sum(r.status == Status.FEASIBLE for r in moving)
    print(f"\n[caspr tracking] {counts}, FEASIBLE {feasible}/{len(moving)} while moving")
    # measured: CoGiRo general_1 3961/4000, general_3 3944/4000, IPAnema_2 traj_y_up_slow 4884/5000 (not a soundness
    # claim: a bound on regressions of the tracking of CASPR's own trajectories)
    assert feasible >= 0.95 * len(moving)
    assert counts.get("FAILED", 0) + counts.get("UNCERTAIN", 0) + counts.get("OVERCONSTRAINED", 0) <= 10


def _samples(run: Run) -> list[int]:
    ok = [i for i, r in enumerate(run.reports)
          if r.verdict is not None and r.verdict.status in (Status.FEASIBLE, Status.NEAR_TAUT)]
    near_events = {j for i, r in enumerate(run.reports) if r.events for j in (i - 1, i, i + 1) if j in ok}
    spread = {ok[int(k)] for k in np.linspace(0, len(ok) - 1, SAMPLES)}
    return sorted(near_events | spread | {0})


@pytest.mark.slow
def test_certified_verdicts_contain_the_50_digit_solution(run: Run) -> None:
    name = run.name
    robot = _robot_for(run, name)
    rng = np.random.default_rng(21)
    checked = floats = 0
    for k in _samples(run):
        rep, seg = run.reports[k], run.segments[k]
        v = rep.verdict
        assert v is not None
        for s in sorted({v.s_lo, v.s_hi, float(v.s_lo + rng.random() * (v.s_hi - v.s_lo))}):
            x = np.asarray(0.5 * (np.asarray(v.box.lo[:12]) + np.asarray(v.box.hi[:12])))  # type: ignore[union-attr]
            p0, r0 = pose_from_unknowns(run.model, x)
            rho = mp_lengths(_seg(seg), s, DPS)
            sol = mp_solve_configuration(robot, v.taut, rho, p0, r0, dps=DPS)
            where = f"{name} segment {k} (t = {seg.start + s:.9f} s, {Status(v.status).name} {v.taut})"
            _check(v, sol, where)
            checked += 1
            if v.status != Status.FEASIBLE or len(v.taut) != 6:
                continue
            rho_f = [float(r) for r in rho]
            margins = [float(sol.margins[c]) for c in range(len(rho_f)) if c not in v.taut]
            if min(margins) < 1e-8 or min(float(t) for t in sol.tensions.values()) < 1.0:
                continue  # closer to a change than the float solvers resolve
            start = sol.p_float() + np.array([1e-3, -1e-3, 1e-3])
            subsets = [sub for sub, *_ in feasible_six_subsets(robot, rho_f, start, sol.R_float())]
            assert v.taut in subsets, f"{where}: the enumeration finds {subsets}"
            _, _, taut_e, _ = equilibrium_by_energy(robot, rho_f, start, sol.R_float(),
                                                    active_tol=min(1e-7, 0.1 * min(margins)))
            assert tuple(sorted(taut_e)) == v.taut, f"{where}: the energy minimum has {sorted(taut_e)} taut"
            floats += 1
    print(f"\n[caspr tracking] {name}: {checked} 50-digit solutions inside the verdicts, {floats} float checks")
    assert checked >= 3 * SAMPLES and floats >= SAMPLES // 2


@pytest.mark.parametrize(("name", "trajectory_id", "rest", "wrong"),
                         [("CoGiRo", "general_1", (0, 1, 3, 4, 5, 7), (2, 3, 4, 5, 6, 7)),
                          ("IPAnema_2", "traj_y_up_slow", (0, 1, 2, 4, 5, 7), (2, 3, 4, 5, 6, 7))])
def test_declared_start_at_the_first_pose(name: str, trajectory_id: str, rest: tuple[int, ...],
                                          wrong: tuple[int, ...]) -> None:
    """The configuration the shipped CASPR cases declare (the rest configuration at the first
    pose, every cable at length) is proved NEAR_TAUT at t = 0; a wrong one is refused with the
    certified violation and the tracker acquires the rest configuration instead."""
    bodies, cables, trajectories = caspr.caspr_model_files(MODELS / name)
    model = Model.from_params(caspr.load_caspr_robot(bodies, cables))
    traj = caspr.load_caspr_trajectory(trajectories, trajectory_id)
    p, rot = traj.pose(0.0)
    ctl = WinchController(model, load_controller(PARAMS / "controller.yaml"), traj, inverse_kinematics(model, p, rot),
                          np.zeros(model.n_cables))
    seg = next(iter(ctl.segments(0.01)))
    settings = TrackerSettings.from_params(load_tracker(PARAMS / "tracker.yaml"))
    for declared, proved in ((rest, True), (wrong, False)):
        tracker = Tracker(model=model, settings=settings, taut=declared, guess=unknowns_from_pose(model, p, rot))
        rep = tracker.process(seg)
        start = tracker.declared_start
        assert start is not None and start.proved is proved and start.refused is (not proved), start
        assert rep.status == Status.NEAR_TAUT and rep.taut == rest, rep


@pytest.mark.slow
def test_certified_changes_bracket_the_50_digit_event_time(run: Run) -> None:
    """Every certified change (a cable becoming taut, a tension reaching zero) of the run: the
    50-digit event time of its 'before' configuration lies in the certified enclosure."""
    robot = _robot_for(run, run.name)
    checked = 0
    for k, rep in enumerate(run.reports):
        for ev in rep.events:
            if not ev.certified or ev.cause not in (Cause.CABLE_BECAME_TAUT, Cause.TENSION_REACHED_ZERO):
                continue
            seg = run.segments[k]
            prev = run.reports[k - 1].verdict if k else None
            ref = prev if prev is not None and prev.taut == ev.before else rep.verdict
            assert ref is not None and ref.box is not None
            p0, r0 = pose_from_unknowns(run.model, 0.5 * (np.asarray(ref.box.lo[:12]) + np.asarray(ref.box.hi[:12])))
            with mpmath.mp.workdps(DPS):
                lo = max(mpmath.mpf(0), mpmath.mpf(ev.t_lower) - mpmath.mpf(seg.start) - mpmath.mpf(1e-6))
                hi = min(mpmath.mpf(seg.duration), mpmath.mpf(ev.t_upper) - mpmath.mpf(seg.start) + mpmath.mpf(1e-6))
            start = mp_solve_configuration(robot, ev.before, mp_lengths(_seg(seg), lo, DPS), p0, r0, dps=DPS)
            kind = "taut" if ev.cause == Cause.CABLE_BECAME_TAUT else "zero_tension"
            t = mp_event_time(robot, ev.before, _seg(seg), ev.cable, kind, lo, hi, start.p, start.R, dps=DPS)
            with mpmath.mp.workdps(DPS):
                t_abs = mpmath.mpf(seg.start) + t
                assert mpmath.mpf(ev.t_lower) <= t_abs <= mpmath.mpf(ev.t_upper), (
                    f"{run.name}: change {ev.before} -> {ev.after} (cable {ev.cable + 1}, {ev.cause.name}): "
                    f"50-digit time {mpmath.nstr(t_abs, 20)} s outside [{ev.t_lower!r}, {ev.t_upper!r}]")
            checked += 1
    print(f"\n[caspr tracking] {run.name}: {checked} certified changes bracket the 50-digit event time")
    # measured: general_3 has 5 certified changes (the others none: their changes are simultaneous
    # changes of two cables or losses then re-acquisitions, docs/caspr.md); at least those are checked
    assert checked >= CERTIFIED_CHANGES[(run.name, run.trajectory_id)]
