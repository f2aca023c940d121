"""Continuity at the level of the proofs (issue 19, item 2): no ROS, no sleeps.

* Exact segments continue each other only to within what rounding explains
  (:func:`cdpr_monitor.stream.rounding_allowances`): every publisher of the suite (the controller
  behind winch_sim, on the 20 s circle, its rest and the high-gain case; joint_input's exact
  pass-through) is accepted with a margin, and glitches far below the slack margins being decided
  (1e-12 m) are discontinuities.
* A segment that does not continue its predecessor withdraws the predecessor's verdict and the
  changes certified on it (``Decision.withdraw``); fed as the node and ``analyze --recertify`` feed
  the tracker, the issue's two reproducers (a 9.9 m/s command on segment 92, below
  ``max_cable_speed``; a -0.9 mm glitch on cable 2's start length at segment 92) leave no standing
  verdict or certified change that the independent truth (the un-glitched run) does not have.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any, NamedTuple

import numpy as np
import pytest

from cdpr_monitor import joint_input as ji
from cdpr_monitor import params, runner, stream
from cdpr_monitor.certify import Status
from cdpr_monitor.stream import Plausibility, StreamMonitor, rounding_allowances
from cdpr_monitor.tracker import Cause
from cdpr_monitor.winch import WinchSegment, length_enclosure, velocity_enclosure

CASE = params.load_case()
N = CASE.robot.n_cables
GLITCHED = 92  # the segment
DURATION = 0.12  # s: the paper's first changes (0.0934 s, 0.0935 s) and some after


def monitor(case: Any = CASE, **settings: float) -> StreamMonitor:
    return StreamMonitor(case.robot.n_cables, Plausibility.of_robot(case.robot),
                         stream.StreamSettings(**settings))  # type: ignore[arg-type]


def with_value(arr: np.ndarray, i: int, value: float) -> np.ndarray:
    out = np.array(arr, dtype=np.float64)
    out[i] = value
    return out


# --------------------------------------------------------------------------- the rounding rule


def _worst(segs: list[WinchSegment]) -> tuple[float, float]:
    """Over consecutive pairs: the largest distance of the next start from the outward-rounded
    enclosure of the model end, and of the start time from the end, each as a fraction of its
    rounding allowance (1 = at the limit)."""
    enc_worst = time_worst = 0.0
    for a, b in itertools.pairwise(segs):
        d_t, r_allow, v_allow = rounding_allowances(a)
        time_worst = max(time_worst, abs(b.start - a.end) / d_t)
        dt = a.duration
        for enc, value, allow in ((length_enclosure(a, dt, dt), b.length, r_allow),
                                  (velocity_enclosure(a, dt, dt), b.velocity, v_allow)):
            dist = np.maximum(0.0, np.maximum(enc.lo - value, value - enc.hi))
            al = np.asarray(allow)
            assert np.all((al > 0) | (dist == 0)), b.sequence
            enc_worst = max(enc_worst, float(np.max(np.where(al > 0, dist / np.where(al > 0, al, 1.0), 0.0))))
    return enc_worst, time_worst


def _pass_through(segs: list[WinchSegment]) -> list[WinchSegment]:
    """joint_input's exact segments (``bounds`` false, unquantised encoders, drum radius 1/16 m)
    of what winch_sim publishes with ``output standard`` for ``segs`` (stamps rounded to ns as
    ``nodes.common.stamp``; the command of each outer update before its sample)."""
    sim = ji.JointInputSettings.create([f"winch_{i + 1}" for i in range(N)], segs[0].time_constant,
                                       length_scale=0.0625, length_offset=0.0, counts_per_revolution=0.0,
                                       bounds=False)
    conv = ji.JointStateConverter(sim)
    per = runner.build(CASE).controller.inner_per_outer
    out = []
    for k, seg in enumerate(segs):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k % per == 0:
            assert conv.command(enc.command.tolist()) is None
        o = conv.joint_state(max(0, math.floor(seg.start * 1e9 + 0.5)), list(sim.joints), enc.position.tolist(),
                             enc.velocity.tolist())
        assert not o.faults
        if o.segment is not None:
            out.append(o.segment)
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("case_file", "duration", "what"), [
    (None, 25.0, "the 20 s circle, then 5 s at rest"),
    ("params/case_paper_high_gain.yaml", 20.0, "the high-gain circle"),
    (None, 20.0, "joint_input's exact pass-through of the circle"),
])
def test_every_publisher_continues_within_a_quarter_of_the_allowance(repo_root: Any, case_file: str | None,
                                                                      duration: float, what: str) -> None:
    case = params.load_case(str(repo_root / case_file) if case_file else None)
    segs = list(runner.build(case).controller.segments(duration))
    if what.startswith("joint_input"):
        segs = _pass_through(segs)
    mon = monitor(case)
    refused = [d.faults[0].message for d in map(mon.accept, segs) if not d.certify]
    assert not refused and mon.accepted == len(segs) > 19_000, (what, refused[:3])
    enc, t = _worst(segs)
    assert enc <= 0.25 and t <= 0.25, (what, enc, t)  # measured: 0 / 0 (the controller), 0.036 / 0.0625


def test_rest_is_continuous_and_allows_nothing_more() -> None:
    """At rest (the circle's end held) the velocities are 1e-13 m/s: the allowances shrink with
    them, and a start velocity 1e-9 m/s off is a discontinuity."""
    segs = list(runner.build(CASE).controller.segments(21.0))[20_500:]
    assert max(float(np.max(np.abs(s.velocity))) for s in segs) < 1e-9
    mon = monitor()
    assert all(mon.accept(s).certify for s in segs)
    _, _, v_allow = rounding_allowances(segs[0])
    assert max(v_allow) < 1e-20
    bumped = dataclasses.replace(segs[1], velocity=with_value(segs[1].velocity, 2, segs[1].velocity[2] + 1e-9))
    assert "actuator_velocity of cable 3" in monitor().discontinuity(segs[0], bumped)


def test_glitches_far_below_the_margins_are_discontinuities() -> None:
    """1e-12 m on a length, 1e-12 m/s on a velocity, 1e-12 s on the start: discontinuities
    (the default tolerances before were 1e-3 m, 1e-2 m/s, 1e-9 s); one ulp is rounding."""
    segs = list(runner.build(CASE).controller.segments(0.2))
    mon = monitor()
    for prev, seg in zip(segs[:-1:37], segs[1::37]):
        assert mon.discontinuity(prev, seg) == ""
        for i in (0, 3, N - 1):
            up = with_value(seg.length, i, math.nextafter(seg.length[i], math.inf))
            assert mon.discontinuity(prev, dataclasses.replace(seg, length=up)) == ""
            for bump, field in ((1e-12, "length"), (-1e-12, "length"), (1e-12, "velocity")):
                arr = getattr(seg, field)
                why = mon.discontinuity(prev, dataclasses.replace(seg, **{field: with_value(arr, i, arr[i] + bump)}))
                name = "length" if field == "length" else "actuator_velocity"
                assert f"{name} of cable {i + 1} starts at" in why and "allowed: rounding" in why, why
        assert "starts at" in mon.discontinuity(prev, dataclasses.replace(seg, start=seg.start + 1e-12))
    # the settings add to the rounding allowance
    seg = segs[1]
    off = dataclasses.replace(seg, length=with_value(seg.length, 0, seg.length[0] + 1e-9))
    assert monitor(length_tolerance=2e-9).discontinuity(segs[0], off) == ""


def test_the_enclosure_decides_near_the_limit() -> None:
    """Beyond half the allowance the float model end no longer decides: the outward-rounded
    enclosure widened by the allowance does (inside: continuous; outside: not)."""
    segs = list(runner.build(CASE).controller.segments(0.05))
    prev, seg = segs[30], segs[31]
    dt = prev.duration
    enc = length_enclosure(prev, dt, dt)
    _, r_allow, _ = rounding_allowances(prev)
    i = 4
    inside = dataclasses.replace(seg, length=with_value(seg.length, i, float(enc.hi[i]) + 0.9 * r_allow[i]))
    outside = dataclasses.replace(seg, length=with_value(seg.length, i, float(enc.hi[i]) + 1.5 * r_allow[i]))
    assert abs(inside.length[i] - seg.length[i]) > 0.5 * r_allow[i]  # past the float fast path
    assert monitor().discontinuity(prev, inside) == ""
    assert "length of cable 5" in monitor().discontinuity(prev, outside)


# --------------------------------------------------------------------------- withdrawal


class Run(NamedTuple):
    """A stream fed through the monitor to the tracker, as the certifier node does."""

    status: dict[int, Status]  # sequence -> status of its (last) verdict; GAP for refused ones
    taut: dict[int, tuple[int, ...] | None]
    changes: dict[int, list[Any]]  # sequence -> tracker events published with its verdict
    withdrawn: dict[int, int]  # withdrawn sequence -> the sequence that revealed it
    faults: list[stream.Fault]


def feed(segs: list[WinchSegment]) -> Run:
    tracker = runner.build(CASE).tracker
    mon = monitor()
    run = Run({}, {}, {}, {}, [])
    for seg in segs:
        d = mon.accept(seg)
        run.faults.extend(d.faults)
        if d.withdraw is not None:
            assert d.withdraw in run.status and d.withdraw not in run.withdrawn
            run.withdrawn[d.withdraw] = seg.sequence
        if d.certify:
            if d.reacquire:
                tracker.taut = None
            rep = tracker.process(seg)
            run.status[seg.sequence], run.taut[seg.sequence] = rep.status, rep.taut
            run.changes[seg.sequence] = list(rep.events)
        elif d.gap_self:
            run.status[seg.sequence], run.taut[seg.sequence] = Status.GAP, None
    return run


@pytest.fixture(scope="module")
def truth() -> runner.RunResult:
    """The independent truth: the un-glitched run of the paper case (the offline runner)."""
    return runner.run_case(CASE, DURATION, keep=True)


@pytest.fixture(scope="module")
def segments() -> list[WinchSegment]:
    return list(runner.build(CASE).controller.segments(DURATION))


def _standing_agrees_with_truth(run: Run, truth: runner.RunResult) -> None:
    """Every verdict that stands (not withdrawn, certified) is the truth's configuration, every
    certified change that stands is one of the truth's (same configurations, brackets overlap),
    none of them QUASI_STATIC_END (the truth has none)."""
    true_changes = [ev for r in truth.reports for ev in r.events if ev.cause != Cause.REACQUIRED]
    assert true_changes and not any(ev.cause == Cause.QUASI_STATIC_END for ev in true_changes)
    for k, status in run.status.items():
        if k in run.withdrawn or status not in (Status.FEASIBLE, Status.NEAR_TAUT):
            continue
        assert run.taut[k] == truth.reports[k].taut, k
        for ev in run.changes[k]:
            if not ev.certified or ev.cause == Cause.REACQUIRED:
                continue
            assert any(ev.before == t.before and ev.after == t.after and ev.t_lower <= t.t_upper
                       and t.t_lower <= ev.t_upper for t in true_changes), (k, ev)


def test_a_9_9_m_s_command_is_withdrawn(segments: list[WinchSegment], truth: runner.RunResult) -> None:
    """Cable 4 commanded 9.9 m/s over segment 92 (max_cable_speed 10: plausible): 92 is certified
    on its own data (235678 and a certified change 345678 -> 235678 at 0.09208 s; the truth stays
    in 345678 until 0.0934045 s), segment 93 does not continue it: 93 is a GAP and 92's verdict
    and change are withdrawn; nothing false stands."""
    segs = list(segments)
    seg = segs[GLITCHED]
    segs[GLITCHED] = dataclasses.replace(seg, commanded=with_value(seg.commanded, 3, 9.9))
    run = feed(segs)
    assert run.status[GLITCHED] == Status.FEASIBLE and run.taut[GLITCHED] == (1, 2, 4, 5, 6, 7)  # 235678
    assert truth.reports[GLITCHED].taut == (2, 3, 4, 5, 6, 7)
    false = [ev for ev in run.changes[GLITCHED] if ev.certified]
    assert len(false) == 1 and false[0].t_upper < 0.0934  # the false certificate of the issue
    assert run.status[GLITCHED + 1] == Status.GAP
    assert run.withdrawn == {GLITCHED: GLITCHED + 1}
    fault = next(f for f in run.faults if f.kind == stream.DISCONTINUOUS)
    assert fault.sequence == GLITCHED + 1 and "cable 4" in fault.message and "withdrawn" in fault.message
    _standing_agrees_with_truth(run, truth)


def test_a_0_9_mm_glitch_is_a_discontinuity(segments: list[WinchSegment], truth: runner.RunResult) -> None:
    """-0.9 mm on cable 2's start length at segment 92 (length_tolerance was 1 mm): a
    DATA_FAULT-worthy discontinuity, segment 92 is a GAP (was: a certified QUASI_STATIC_END),
    91's verdict (the predecessor it contradicts) is withdrawn, 93 re-acquires the truth's."""
    segs = list(segments)
    seg = segs[GLITCHED]
    segs[GLITCHED] = dataclasses.replace(seg, length=with_value(seg.length, 1, seg.length[1] - 0.9e-3))
    run = feed(segs)
    assert run.status[GLITCHED] == Status.GAP and GLITCHED not in run.changes
    fault = next(f for f in run.faults if f.kind == stream.DISCONTINUOUS)
    assert fault.error and fault.sequence == GLITCHED and "length of cable 2" in fault.message
    assert run.withdrawn == {GLITCHED - 1: GLITCHED}
    assert not any(ev.cause == Cause.QUASI_STATIC_END for evs in run.changes.values() for ev in evs)
    assert run.status[GLITCHED + 1] == Status.FEASIBLE and run.taut[GLITCHED + 1] == truth.reports[GLITCHED + 1].taut
    _standing_agrees_with_truth(run, truth)


def test_plausibility_limits_stay_for_absurd_data(segments: list[WinchSegment]) -> None:
    """A command above max_cable_speed is refused on its own (BAD), before any continuity: no
    verdict on it, so nothing to withdraw at the next segment."""
    segs = list(segments[:20])
    segs[10] = dataclasses.replace(segs[10], commanded=with_value(segs[10].commanded, 3, 10.5))
    out = _decisions(segs)
    assert [f.kind for f in out[10].faults] == [stream.BAD] and out[10].withdraw is None
    assert out[11].certify and out[11].reacquire and out[11].withdraw is None


def _decisions(segs: list[WinchSegment]) -> list[stream.Decision]:
    mon = monitor()
    return [mon.accept(s) for s in segs]


def test_no_withdrawal_without_a_predecessor(segments: list[WinchSegment]) -> None:
    """A gap, a restart or a rejected segment leaves nothing to withdraw; a duplicate neither."""
    segs = list(segments[:20])
    out = _decisions(segs[:5] + segs[6:10] + [segs[8]] + segs[10:12] + [dataclasses.replace(segs[0])])
    assert all(d.withdraw is None for d in out)


@pytest.mark.parametrize("back", [1e-12, 1e-6, 0.9e-3])
def test_a_start_inside_the_previous_segment_is_a_discontinuity(segments: list[WinchSegment], back: float) -> None:
    """Time going back less than one segment, the sequence going on: a discontinuity (ERROR,
    withdrawal), not a restart (WARN, nothing withdrawn) as any step back beyond 1 ns was."""
    segs = list(segments[:20])
    segs[10] = dataclasses.replace(segs[10], start=segs[10].start - back)
    out = _decisions(segs)
    assert [f.kind for f in out[10].faults] == [stream.DISCONTINUOUS] and out[10].withdraw == 9
    assert "starts at" in out[10].faults[0].message
    # back beyond the previous segment's start: a restart, as before
    segs[10] = dataclasses.replace(segments[10], start=segments[9].start - 1e-6)
    assert [f.kind for f in _decisions(segs)[10].faults] == [stream.RESTART]
