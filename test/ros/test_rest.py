"""The platform at rest (NEAR_TAUT), the per-segment work bound, hostile segments, immutable segments.

Soundness is checked against the 50-digit mpmath oracle of ``test/oracles`` (no code shared
with cdpr_monitor): at rest a segment has constant lengths (V0 = Vc = 0), so the exact lengths
are the segment's floats and the oracle's pose, tensions and margins of the configuration are
exact to ~45 digits.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mpmath
import numpy as np
import pytest

from cdpr_monitor import analysis, runner
from cdpr_monitor.certify import Data, Status, Verdict, certify_configuration_reference, worse
from cdpr_monitor.fastcert import certify_configuration_fast
from cdpr_monitor.kinematics import inverse_kinematics, unknowns_from_pose
from cdpr_monitor.model import Model
from cdpr_monitor.params import load_case, load_robot
from cdpr_monitor.tracker import TrackerSettings, initial_tracker
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_lengths, mp_solve_configuration

PARAMS = Path(__file__).resolve().parents[2] / "params"
DPS = 50
C = (2, 3, 4, 5, 6, 7)  # the paper's CC 345678, zero-based
P0 = np.array([1.0, 0.0, 2.0])
DELTA = 1e-8


@pytest.fixture(scope="module")
def model() -> Model:
    return Model.from_params(load_robot(PARAMS / "cogiro.yaml"))


@pytest.fixture(scope="module")
def robot() -> dict:
    return load_robot_yaml(PARAMS / "cogiro.yaml")


def rest_segment(model: Model, seq: int = 0, offsets: dict[int, float] | None = None) -> WinchSegment:
    """A 1 ms segment at rest: every cable at its inverse-kinematics length at (1, 0, 2), R = I,
    plus ``offsets`` (m) on some cables."""
    rho = inverse_kinematics(model, P0, np.eye(3))
    for c, d in (offsets or {}).items():
        rho[c] += d
    z = np.zeros(model.n_cables)
    return WinchSegment(seq, 1e-3 * seq, 1e-3, 0.005, rho, z, z)


def mp_check(v: Verdict, robot: dict, seg: WinchSegment, delta: float) -> list[mpmath.mpf]:
    """v's box, tensions and margins hold the 50-digit solution of v's configuration for the
    segment's (constant) lengths; the status agrees with the exact margins.  Returns them."""
    rho = [mpmath.mpf(float(r)) for r in seg.length]
    sol = mp_solve_configuration(robot, v.taut, rho, P0, np.eye(3), dps=DPS)
    assert v.box is not None and v.tensions is not None and v.margins is not None
    for i in range(12):
        assert mpmath.mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpmath.mpf(v.box.hi[i]), i
    for c in v.taut:
        t = sol.tensions[c]
        assert 0 < mpmath.mpf(v.tensions.lo[c]) <= t <= mpmath.mpf(v.tensions.hi[c]), (c, t)
    for c in range(len(sol.margins)):
        if c in v.taut:
            continue
        g = sol.margins[c]
        assert mpmath.mpf(v.margins.lo[c]) <= g <= mpmath.mpf(v.margins.hi[c]), (c, g)
        if c in v.near_taut:
            assert -delta <= v.margins.lo[c] and v.margins.hi[c] <= delta
            assert abs(g) <= delta
        elif c in v.violated:
            assert g < 0
        else:
            assert g > 0, (c, g, v.status)
    return list(sol.margins)


# -- the certificate ---------------------------------------------------------------------------


OFFSETS = [0.0, 1e-13, -1e-13, 2e-12, -2e-12, 3e-9, -3e-9, 5e-8, -5e-8]


@pytest.mark.parametrize("offset", OFFSETS)
def test_near_taut_certificate_against_mpmath(model: Model, robot: dict, offset: float) -> None:
    """Slack cables 1 and 2 at (about) their inverse-kinematics lengths: the kernel and the numpy
    reference agree, and their enclosures hold the 50-digit oracle's pose, tensions and margins;
    NEAR_TAUT exactly when a margin's sign is undecided within [-delta, delta]."""
    seg = rest_segment(model, offsets={0: offset, 1: -offset})
    x0 = unknowns_from_pose(model, P0, np.eye(3))
    for s_lo, s_hi in ((0.0, 1e-3), (0.0, 0.0), (2e-4, 7e-4)):
        fast = certify_configuration_fast(model, Data(model), C, seg, s_lo, s_hi, x0, near_taut=DELTA)
        ref = certify_configuration_reference(model, Data(model), C, seg, s_lo, s_hi, x0, near_taut=DELTA)
        assert (fast.status, fast.near_taut, fast.violated) == (ref.status, ref.near_taut, ref.violated)
        assert fast.reason == ref.reason and fast.failure == ref.failure
        for v in (fast, ref):
            assert v.status in (Status.FEASIBLE, Status.NEAR_TAUT, Status.UNFEASIBLE), v.reason
            margins = mp_check(v, robot, seg, DELTA)
            if v.status == Status.NEAR_TAUT:
                assert v.near_taut and set(v.near_taut) <= {0, 1} and set(v.near_taut) <= set(v.straddling)
                assert "within 1e-08 m of taut" in v.reason
            if offset == 0.0 and s_hi > s_lo:  # at rest the margins are undecided over an interval
                assert v.status == Status.NEAR_TAUT
            if abs(offset) >= 1e-9:  # far above the enclosures' widths: the sign is decided
                assert v.status != Status.NEAR_TAUT
                assert (v.status == Status.UNFEASIBLE) == any(g < 0 for g in margins)


def test_near_taut_needs_the_tolerance(model: Model) -> None:
    """delta = 0: the undecided margins of the platform at rest stay UNCERTAIN (the paper's
    statuses), and a margin certified negative is never NEAR_TAUT."""
    seg = rest_segment(model)
    x0 = unknowns_from_pose(model, P0, np.eye(3))
    v = certify_configuration_fast(model, Data(model), C, seg, 0.0, 1e-3, x0)
    assert v.status == Status.UNCERTAIN and not v.near_taut and set(v.straddling) <= {0, 1}
    assert v.box is not None
    neg = rest_segment(model, offsets={0: -3e-9})
    v = certify_configuration_fast(model, Data(model), C, neg, 0.0, 1e-3, x0, near_taut=1.0)
    assert v.status == Status.UNFEASIBLE and v.violated == (0,) and not v.near_taut


def test_status_ranking() -> None:
    assert worse(Status.FEASIBLE, Status.NEAR_TAUT) == Status.NEAR_TAUT
    assert worse(Status.NEAR_TAUT, Status.UNCERTAIN) == Status.UNCERTAIN
    assert worse(Status.FAILED, Status.NEAR_TAUT) == Status.FAILED


# -- the tracker at rest -------------------------------------------------------------------------


def test_tracker_at_rest_gives_near_taut_at_motion_cost(model: Model, robot: dict) -> None:
    settings = TrackerSettings()
    tr = initial_tracker(model, settings, C, unknowns_from_pose(model, P0, np.eye(3)))
    reports = [tr.process(rest_segment(model, k)) for k in range(30)]
    assert [r.status for r in reports] == [Status.NEAR_TAUT] * 30, [r.reason for r in reports]
    assert all(r.work <= settings.max_certifications for r in reports)
    assert max(r.work for r in reports[1:]) == 1  # entering rest costs more, once
    for r in reports:
        assert r.taut == C and not r.events and r.near_taut_tolerance == settings.near_taut
        assert r.verdict is not None and r.verdict.status == Status.NEAR_TAUT
        assert (r.verdict.s_lo, r.verdict.s_hi) == (0.0, 1e-3)
    mp_check(reports[-1].verdict, robot, rest_segment(model, 29), settings.near_taut)
    # the near-taut time is not certified FEASIBLE continuity
    assert tr.hole_since is not None and not tr._continuous


def _small_circle_case(tmp_path: Path):
    """A 2 cm circle in 0.2 s, then the platform held still (the trajectory stays at its end)."""
    for name in ("cogiro.yaml", "controller.yaml", "tracker.yaml"):
        (tmp_path / name).write_text((PARAMS / name).read_text())
    (tmp_path / "traj.yaml").write_text(
        "trajectory:\n  kind: circle\n  centre: [0.0, 0.0, 2.0]\n  radius: 0.02\n  duration: 0.2\n"
        "  start_angle: 0.0\n  orientation_rpy: [0.0, 0.0, 0.0]\n  timing: constant_speed\n"
        "initial_state:\n  configuration: [1, 3, 4, 6, 7, 8]\n  extra_length:\n    1: 0.001\n    2: 0.001\n"
        "  actuator_velocity: 0.0\n"
    )
    (tmp_path / "case.yaml").write_text(
        "case:\n  name: small_circle_rest\n  robot: cogiro.yaml\n  controller: controller.yaml\n"
        "  trajectory: traj.yaml\n  tracker: tracker.yaml\n"
    )
    return load_case(tmp_path / "case.yaml")


def test_tracker_circle_then_rest(tmp_path: Path) -> None:
    """After the motion the verdict is NEAR_TAUT at 1 certification per segment, not UNCERTAIN;
    a certified change is never preceded by a near-taut stretch that its bracket does not cover
    (such a change is reported uncertified)."""
    res = runner.run_case(_small_circle_case(tmp_path), 0.8, keep=True)
    tail = res.reports[-300:]
    assert [r.status for r in tail] == [Status.NEAR_TAUT] * 300
    assert max(r.work for r in tail) == 1
    settings = TrackerSettings()
    assert max(r.work for r in res.reports) <= settings.max_certifications
    for r in res.reports:
        v = r.verdict
        if r.status == Status.NEAR_TAUT and v is not None and v.margins is not None and v.tensions is not None:
            assert v.near_taut and all(v.margins.lo[c] >= -settings.near_taut for c in v.near_taut)
            assert all(v.tensions.lo[c] > 0 for c in v.taut)
    bad = sum(r.status not in (Status.FEASIBLE, Status.NEAR_TAUT) for r in res.reports)
    assert bad <= 5, [r.reason for r in res.reports if r.status not in (Status.FEASIBLE, Status.NEAR_TAUT)]
    near_since: float | None = None  # start of the near-taut stretch since the last change
    for r in res.reports:
        for e in r.events:
            if e.certified and near_since is not None:
                assert e.t_lower <= near_since, (e, near_since)
            near_since = None
        if r.status == Status.NEAR_TAUT and near_since is None and not r.events:
            near_since = r.t_start


# -- the work bound and hostile segments ------------------------------------------------------------


@pytest.fixture(scope="module")
def circle() -> tuple[runner.Setup, list[WinchSegment]]:
    setup = runner.build(load_case())
    return setup, list(setup.controller.segments(0.03))


def _hostile(g: WinchSegment, kind: str) -> WinchSegment:
    big = np.full_like(g.commanded, 1e6)
    if kind == "commanded":
        return dataclasses.replace(g, commanded=big)
    if kind == "velocity":
        return dataclasses.replace(g, velocity=big, commanded=-big)
    if kind == "length":
        return dataclasses.replace(g, length=g.length * 1e3)
    return dataclasses.replace(g, time_constant=1e-300, commanded=g.commanded + 1e3)


@pytest.mark.parametrize("kind", ["commanded", "velocity", "length", "time_constant"])
def test_hostile_segment_bounded_then_good_segments_sound(
    circle: tuple[runner.Setup, list[WinchSegment]], robot: dict, kind: str
) -> None:
    setup, segs = circle
    settings = TrackerSettings()
    tr = initial_tracker(setup.model, settings, setup.tracker.taut, setup.tracker.guess)
    for g in segs[:10]:
        assert tr.process(g).status == Status.FEASIBLE
    rep = tr.process(_hostile(segs[10], kind))
    assert rep.work <= settings.max_certifications
    assert tr.data.certifications > 0
    assert rep.status != Status.FEASIBLE or rep.verdict is None, rep
    for g in segs[11:14]:
        r = tr.process(g)
        assert r.work <= settings.max_certifications
        assert all(not e.certified for e in r.events)  # no continuity across the hostile segment
        if r.status == Status.FEASIBLE:  # never a false certificate
            v = r.verdict
            assert v is not None and v.taut == r.taut
            s = 0.5 * (v.s_lo + v.s_hi)
            exact = {"rho0": g.length, "V0": g.velocity, "Vc": g.commanded, "t_a": g.time_constant}
            sol = mp_solve_configuration(robot, v.taut, mp_lengths(exact, s, DPS), P0, np.eye(3), dps=DPS)
            assert v.box is not None and v.tensions is not None
            for i in range(12):
                assert mpmath.mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpmath.mpf(v.box.hi[i])
            for c in v.taut:
                assert 0 < mpmath.mpf(v.tensions.lo[c]) <= sol.tensions[c] <= mpmath.mpf(v.tensions.hi[c])


def test_work_bound_gives_uncertain_and_breaks_continuity(
    circle: tuple[runner.Setup, list[WinchSegment]],
) -> None:
    """A bound too small for the event segment at 0.093 s: that segment is UNCERTAIN ("work bound"),
    the tracker goes on, and the change it could not certify is not reported as certified."""
    setup, segs = circle
    small = TrackerSettings(max_certifications=4)
    tr = initial_tracker(setup.model, small, setup.tracker.taut, setup.tracker.guess)
    reports = []
    for g in runner.build(load_case()).controller.segments(0.1):
        reports.append(tr.process(g))
    assert all(r.work <= 4 for r in reports)
    hit = [r for r in reports if "work bound of 4 certifications reached" in r.reason]
    assert hit and all(r.status == Status.UNCERTAIN for r in hit)
    first = reports.index(hit[0])
    for r in reports[first + 1 :]:
        assert all(not e.certified for e in r.events)
        assert r.status != Status.FAILED or "lost track" in r.reason or r.events


def test_max_subdivision_depth_is_wired(circle: tuple[runner.Setup, list[WinchSegment]]) -> None:
    """max_depth 1: a step is halved at most once before the change is located, so the event
    segment costs fewer certifications (the brackets become wider or the event uncertified)."""
    setup, _ = circle
    segs = list(runner.build(load_case()).controller.segments(0.094))
    ev = next(i for i in range(len(segs)) if 0.093 <= segs[i].start < 0.094)
    counts = []
    for depth in (40, 1):
        tr = initial_tracker(setup.model, TrackerSettings(max_depth=depth), setup.tracker.taut, setup.tracker.guess)
        for g in segs[: ev + 1]:
            r = tr.process(g)
        counts.append(r.subdivisions)
    assert counts[1] < counts[0]


# -- immutable segments -----------------------------------------------------------------------------


def test_segment_is_immutable(model: Model) -> None:
    rho = inverse_kinematics(model, P0, np.eye(3))
    z = np.zeros(model.n_cables)
    seg = WinchSegment(0, 0.0, 1e-3, 0.005, rho, z, z)
    seg.check(model.n_cables)
    packed = seg.packed.copy()
    rho[0] += 1.0  # the caller's array: the segment holds a copy
    z[0] = 5.0
    assert seg.length[0] == packed[0] and seg.velocity[0] == 0.0
    for name in ("length", "velocity", "commanded"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(seg, name)[0] = 1.0
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(seg, name, rho)
    with pytest.raises(ValueError, match="read-only"):
        seg.packed[0] = 1.0
    np.testing.assert_array_equal(seg.packed, packed)


# -- the analysis ----------------------------------------------------------------------------------


def test_analysis_counts_near_taut(model: Model) -> None:
    tr = initial_tracker(model, TrackerSettings(), C, unknowns_from_pose(model, P0, np.eye(3)))
    states = [analysis.state_of_report(tr.process(rest_segment(model, k)), model.n_cables) for k in range(4)]
    assert [s.status_name for s in states] == ["NEAR_TAUT"] * 4
    assert all(s.near_taut and set(s.near_taut) <= {1, 2} and s.near_taut_tolerance == DELTA for s in states)
    runs = analysis.near_taut_stretches(states)
    assert len(runs) == 1 and runs[0]["segments"] == 4 and runs[0]["configurations"] == ["345678"]
    assert analysis.uncertain_stretches(states) == []
    stretches = analysis.timeline(states, [])
    assert len(stretches) == 1 and stretches[0].configuration.startswith("345678 (near taut: ")
    assert not stretches[0].certified



def test_reacquisition_is_bounded_for_many_cables() -> None:
    """12 cables: a re-acquisition (924 six-cable and 792 five-cable candidates) inside
    process() stays within the work bound: only the configurations of the cables nearest
    to taut are tried (the REACQUIRED event says so and is not certified); a direct
    acquire() tries them all (within acquisition_limit)."""
    setup = runner.build(load_case(PARAMS / "case_ring12.yaml"))
    segs = list(setup.controller.segments(0.002))
    tr = setup.tracker
    want = tr.taut
    tr.taut = None
    rep = tr.process(segs[0])
    assert rep.work <= tr.settings.max_certifications
    acq = rep.events[0]
    assert acq.after == want and not acq.certified and "cables nearest to taut tried" in acq.reason
    assert tr.acquire(segs[0], 0.0) == want  # the public call, outside process(): all candidates
    assert tr.acquisition is not None and "nearest" not in tr.acquisition.reason


def test_cable_state_message_carries_near_taut(model: Model) -> None:
    pytest.importorskip("cdpr_msgs")
    from cdpr_monitor.nodes import common
    from cdpr_msgs.msg import CableState

    assert CableState.NEAR_TAUT == int(Status.NEAR_TAUT) == 6
    tr = initial_tracker(model, TrackerSettings(), C, unknowns_from_pose(model, P0, np.eye(3)))
    rep = tr.process(rest_segment(model))
    msg = common.cable_state_msg(rep, model)
    assert msg.status == CableState.NEAR_TAUT and msg.configuration == "345678"
    assert list(msg.near_taut_cables) == [c + 1 for c in rep.verdict.near_taut] and msg.near_taut_tolerance == DELTA
    assert all(lo >= -DELTA for lo in np.asarray(msg.slack_margin_lower)[[0, 1]])
    # other statuses carry none
    moving = tr.process(dataclasses.replace(rest_segment(model, 1), commanded=np.full(8, 1e6)))
    other = common.cable_state_msg(moving, model)
    assert list(other.near_taut_cables) == [] and other.near_taut_tolerance == 0.0
