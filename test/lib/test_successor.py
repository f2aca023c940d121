"""Successor certification at configuration changes (tracker II-H, II-E), its uniqueness
near the pose, the quasi-static end event, re-acquisitions and the acquisition bound.

* The high-gain paper circle (params/case_paper_high_gain.yaml) enters the 5-cable
  configuration 12568 near 1.5545 s; the cable that becomes taut ends it, and the
  successor 123568 is certified after the bracket (where the new cable's tension is
  enclosed around 0), unique near the pose.  With the Farkas exclusion switched off the
  other candidates (Newton does not converge for them) are not excluded: the event says
  AMBIGUOUS and names them; with a second candidate made feasible (the certifier's
  verdict for it replaced) the event names both and the segment is OVERCONSTRAINED.
* The sweep's run 6 of seed 3 (the tracker alone): the two changes that were FAILED
  "no successor" are certified QUASI_STATIC_END events (the 5-cable set without the
  cable whose tension reached zero has that cable's margin certified negative), each
  followed by a REACQUIRED event.
* statics.no_equilibrium_near against scipy's non-negative least squares at poses of
  the box (independent of the interval code).
* Tracker.acquire on the 12-cable robot: at most acquisition_limit certifications.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog, nnls

from cdpr_monitor import params, runner, statics
from cdpr_monitor.certify import Status, Verdict
from cdpr_monitor.kinematics import unknowns_from_pose
from cdpr_monitor.model import Model
from cdpr_monitor.tracker import Cause, Successor, Tracker, TrackerSettings, initial_tracker
from cdpr_tools import sweep

PARAMS = Path(__file__).resolve().parents[2] / "params"
T_END = 1.556  # just after the 5-cable stretch 12568 of the high-gain case (1.5545 s)
C5, C6 = (0, 1, 4, 5, 7), (0, 1, 2, 4, 5, 7)  # 12568, 123568


def _high_gain() -> runner.Setup:
    """The high-gain case with its default work bound (1000 certifications per segment):
    its 5-cable segments need about 110 (the approach of a tension to 0, with the
    tensions' mean-value form in time; about 4000 without it, see docs/performance.md)."""
    return runner.build(params.load_case(PARAMS / "case_paper_high_gain.yaml"))


def _run(setup: runner.Setup, t_end: float, trk: Tracker | None = None) -> list:
    trk = trk or setup.tracker
    reps = []
    for seg in setup.controller.segments(t_end):
        reps.append(trk.process(seg))
    return reps


def _change(reps: list, before: tuple[int, ...] | None = None, after: tuple[int, ...] | None = None):
    evs = [(r, e) for r in reps for e in r.events if before in (None, e.before) and after in (None, e.after)]
    assert len(evs) == 1, [e for r in reps for e in r.events]
    return evs[0]


def test_five_to_six_successor_certified() -> None:
    setup = _high_gain()
    reps = _run(setup, T_END)
    _, e_in = _change(reps, after=C5)
    assert e_in.after == C5 and e_in.certified and e_in.cause == Cause.TENSION_REACHED_ZERO
    rep, ev = _change(reps, C5)
    assert ev.after == C6 and ev.cause == Cause.CABLE_BECAME_TAUT and ev.cable == 2
    assert ev.certified and ev.successor == Successor.UNIQUE and ev.candidates == ()
    # the successor certified at the bracket's end b or after it (II-H): t_upper is b rounded
    # outward, t_successor b rounded to nearest, so t_successor may be t_upper's lower neighbour
    assert ev.t_lower < ev.t_successor <= ev.t_upper + 1e-5, ev
    assert rep.status == Status.FEASIBLE and rep.taut == C6
    assert all(r.status == Status.FEASIBLE for r in reps)


def test_ambiguous_when_others_not_excluded(monkeypatch: pytest.MonkeyPatch) -> None:
    setup = _high_gain()
    monkeypatch.setattr(Tracker, "_excluded", lambda self, taut, x, seg, s: False)
    reps = _run(setup, T_END)
    rep, ev = _change(reps, C5)
    assert ev.successor == Successor.AMBIGUOUS and not ev.certified and ev.after == C6
    assert ev.candidates and C6 not in ev.candidates
    assert "successor ambiguous" in ev.reason and "not excluded" in ev.reason
    assert rep.status == Status.UNCERTAIN
    assert all(r.status == Status.FEASIBLE for r in reps[rep.sequence + 1 :])  # 123568 followed


def test_two_feasible_successors_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    """13568 is made FEASIBLE at the successor's time (its verdict replaced by 123568's
    with its own cables): two feasible successors, named; no configuration after."""
    setup = _high_gain()
    other = (0, 2, 4, 5, 7)
    real = Tracker._certify

    def certify(self: Tracker, taut: tuple[int, ...], seg, s_lo: float, s_hi: float, guess) -> Verdict:
        if taut == other and s_lo == s_hi and self.taut == C5:
            v = real(self, C6, seg, s_lo, s_hi, guess)
            return v._replace(taut=other) if v.status == Status.FEASIBLE else v
        return real(self, taut, seg, s_lo, s_hi, guess)

    monkeypatch.setattr(Tracker, "_certify", certify)
    reps = _run(setup, T_END)
    rep, ev = _change(reps, C5)
    assert ev.successor == Successor.AMBIGUOUS and not ev.certified and ev.after == ()
    assert set(ev.candidates) == {C6, other}, ev
    assert "several configurations certified feasible: 123568, 13568" in ev.reason
    assert rep.status == Status.OVERCONSTRAINED and rep.taut is None


def _sweep_run(seed: int, index: int, duration: float, work: int | None = 20000) -> tuple[Tracker, list, list]:
    """The sweep's run ``index`` of ``seed`` (the tracker alone); ``work``: the work bound
    (None: tracker.yaml's)."""
    robots = [PARAMS / "cogiro.yaml", PARAMS / "robot_6cable.yaml"]
    rng = np.random.default_rng(seed)
    for i in range(index + 1):
        spec = sweep.random_spec(i, rng, robots[i % 2], duration)
    robot_params = params.load_robot(spec.robot_file)
    ref = sweep.Reference(sweep.robot_dict(robot_params))
    model = Model.from_params(robot_params)
    settings = TrackerSettings.from_params(params.load_tracker(PARAMS / "tracker.yaml"))
    if work is not None:
        settings = replace(settings, max_certifications=work)
    p, rot = spec.trajectory.pose(0.0)
    from cdpr_monitor.controller import WinchController
    from cdpr_monitor.kinematics import inverse_kinematics

    rho0 = inverse_kinematics(model, p, rot) + spec.extra_length
    eq0 = ref.equilibrium(rho0, p, rot)
    ctl = WinchController(
        model, sweep._Controller(spec.gain, spec.time_constant, spec.inner_period, spec.inner_per_outer),  # type: ignore[arg-type]
        spec.trajectory, rho0, np.zeros(model.n_cables),
    )
    trk = initial_tracker(model, settings, tuple(sorted(eq0.taut)), unknowns_from_pose(model, eq0.p, eq0.R))
    segs, reps = [], []
    for _ in range(round(duration / spec.inner_period)):
        seg = ctl.next_segment()
        segs.append(seg)
        reps.append(trk.process(seg))
    return trk, segs, reps


def test_sweep_seed3_run6_quasi_static_end() -> None:
    _, _, reps = _sweep_run(3, 6, 0.5)
    events = [e for r in reps for e in r.events]
    ends = [e for e in events if e.cause == Cause.QUASI_STATIC_END]
    assert [round(e.t_lower, 4) for e in ends] == [0.2409, 0.4669], events
    assert ends[0].certified and ends[0].successor == Successor.NO_QUASI_STATIC and ends[0].after == ()
    assert all("leaves the quasi-static regime" in e.reason for e in ends)
    reacq = [e for e in events if e.cause == Cause.REACQUIRED]
    assert len(reacq) == 2 and all(e.after for e in reacq)
    assert not any(r.status == Status.FAILED for r in reps)
    assert not any("no successor configuration certified" in e.reason for e in events)


def test_sweep_seed3_run6_default_work_bound() -> None:
    """With the default work bound (1000 certifications per segment) the approach of the
    tension to 0 fits in it (the tensions' mean-value form in time): the same certified
    quasi-static ends as with a bound of 20000, every segment within the bound."""
    _, _, reps = _sweep_run(3, 6, 0.5, work=None)
    events = [e for r in reps for e in r.events]
    ends = [e for e in events if e.cause == Cause.QUASI_STATIC_END]
    assert [round(e.t_lower, 4) for e in ends] == [0.2409, 0.4669], events
    assert all(e.certified and e.successor == Successor.NO_QUASI_STATIC for e in ends), ends
    assert not any("work bound" in r.reason for r in reps)
    assert not any(r.status == Status.FAILED for r in reps)
    assert any(e.cause == Cause.REACQUIRED and e.certified for e in events)


def test_no_equilibrium_near_is_sound(setup_paper: runner.Setup) -> None:
    """Excluded candidates have no non-negative equilibrium at poses of the box (nnls,
    float, independent of the interval code); a configuration holding the platform
    there is never excluded."""
    model = setup_paper.model
    x0 = setup_paper.tracker.guess[:12]
    rng = np.random.default_rng(11)
    from itertools import combinations

    excluded = kept = 0
    for taut in list(combinations(range(8), 5))[::3] + list(combinations(range(8), 6))[::2]:
        t = np.array(taut)
        if statics.no_equilibrium_near(model, x0, 1e-3, t):
            excluded += 1
            for _ in range(5):
                x = x0 + rng.uniform(-1e-3, 1e-3, 12)
                _, resid = nnls(statics.wrench_matrix(model, x, t), statics.gravity_wrench(model, x))
                assert resid > 1e-6, (taut, resid)
        else:
            kept += 1
    assert excluded >= 5 and kept >= 1
    assert not statics.no_equilibrium_near(model, x0, 1e-3, np.array((2, 3, 4, 5, 6, 7)))


def _lp_margin(model: object, x: np.ndarray, t: np.ndarray) -> float:
    """The largest t of ``u . g_k + t <= 0`` for the columns ``g = [-h_j/|h_j|, w/|w|]``, |u_i| <= 1
    (scipy's HiGHS linear programme: a method independent of statics.farkas_direction)."""
    h = statics.wrench_matrix(model, x, t)
    w = statics.gravity_wrench(model, x)
    g = np.column_stack([-h / np.linalg.norm(h, axis=0), w / np.linalg.norm(w)])
    n = g.shape[1]
    res = linprog(c=np.r_[np.zeros(6), -1.0], A_ub=np.hstack([g.T, np.ones((n, 1))]), b_ub=np.zeros(n),
                  bounds=[(-1.0, 1.0)] * 6 + [(None, 1.0)], method="highs")
    assert res.success
    return float(res.x[6])


def test_farkas_direction_separates_where_a_linear_programme_does(setup_paper: runner.Setup) -> None:
    """statics.farkas_direction (the nearest point of the columns' hull to 0) finds a separating
    direction wherever the linear programme's margin is positive, and none where it is not (0 in
    the hull: an equilibrium with tensions >= 0 at the pose), at the paper's start and 1 cm off."""
    model = setup_paper.model
    x0 = setup_paper.tracker.guess[:12]
    rng = np.random.default_rng(5)
    from itertools import combinations

    found = none = 0
    for x in (x0, x0 + rng.uniform(-1e-2, 1e-2, 12)):
        for taut in list(combinations(range(8), 5)) + list(combinations(range(8), 6)):
            t = np.array(taut)
            u = statics.farkas_direction(model, x, t)
            margin = _lp_margin(model, x, t)
            if u is None:
                assert margin < 1e-9, (taut, margin)
                none += 1
                continue
            assert margin > 0.0, (taut, margin)
            h = statics.wrench_matrix(model, x, t)
            assert np.all(u @ h > 0.0) and u @ statics.gravity_wrench(model, x) < 0.0, taut
            found += 1
    assert found >= 100 and none >= 2, (found, none)


@pytest.fixture(scope="module")
def setup_paper() -> runner.Setup:
    return runner.build(params.load_case())


def test_acquisition_is_bounded() -> None:
    """12 cables: C(12, 6) + C(12, 5) = 1716 candidates; within the default limit all are
    tried, with a limit of 30 only those of the 7 cables nearest to taut (28)."""
    case = params.load_case(PARAMS / "case_ring12.yaml")
    for limit in (2000, 30):
        setup = runner.build(case)
        trk = setup.tracker
        trk.settings = TrackerSettings(acquisition_limit=limit)
        seg = setup.controller.next_segment()
        before = trk.data.certifications
        found = trk.acquire(seg, 0.0)
        n_acq = trk.data.certifications - before
        acq = trk.acquisition
        assert acq is not None and acq.cause == Cause.REACQUIRED and acq.after == (found or ())
        assert n_acq <= limit
        if limit == 2000:
            assert n_acq >= 924 and found is not None and "nearest" not in acq.reason
        else:
            assert "only the 7 cables nearest to taut tried" in acq.reason and not acq.certified
        trk.taut = None
        rep = trk.process(seg)
        assert rep.events and rep.events[0].cause == Cause.REACQUIRED
