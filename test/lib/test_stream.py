"""The stream rules of cdpr_monitor.stream: deterministic, no DDS, no sleeps.

Segments come from the paper case's controller (the exact stream winch_sim publishes); each test
corrupts, drops, repeats, reorders or interleaves some and checks the monitor's decisions, and
(test_never_certified_*) that the tracker fed through the monitor certifies nothing from them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cdpr_monitor import params, runner, stream
from cdpr_monitor.certify import Status
from cdpr_monitor.stream import Plausibility, StreamMonitor, StreamSettings
from cdpr_monitor.winch import WinchSegment

CASE = params.load_case()
N = CASE.robot.n_cables
SLACK = 0  # cable 1 is slack in the initial configuration 345678


@pytest.fixture(scope="module")
def segments() -> list[WinchSegment]:
    return list(runner.build(CASE).controller.segments(0.03))


def monitor(**settings: float) -> StreamMonitor:
    return StreamMonitor(N, Plausibility.of_robot(CASE.robot), StreamSettings(**settings))  # type: ignore[arg-type]


def changed(seg: WinchSegment, **fields: object) -> WinchSegment:
    return dataclasses.replace(seg, **fields)  # type: ignore[arg-type]


def with_value(arr: np.ndarray, i: int, value: float) -> np.ndarray:
    out = np.array(arr, dtype=np.float64)
    out[i] = value
    return out


def run(mon: StreamMonitor, segs: list[WinchSegment]) -> list[stream.Decision]:
    return [mon.accept(s) for s in segs]


def kinds(d: stream.Decision) -> list[str]:
    return [f.kind for f in d.faults]


def test_clean_stream_all_certified(segments: list[WinchSegment]) -> None:
    mon = monitor()
    out = run(mon, segments)
    assert all(d.certify and not d.reacquire and not d.faults and d.missing is None for d in out)
    assert (mon.accepted, mon.faults, mon.gaps, mon.missing, mon.runs) == (len(segments), 0, 0, 0, 1)


def test_robot_defaults_and_keys(tmp_path: object) -> None:
    robot = CASE.robot
    span = float(np.max(np.linalg.norm(robot.exit_points[:, None] - robot.exit_points[None], axis=-1)))
    assert robot.cable_length_range == (0.0, params.DEFAULT_LENGTH_FACTOR * span)
    assert robot.max_cable_speed == params.DEFAULT_MAX_CABLE_SPEED


@pytest.mark.parametrize(("key", "value", "words"), [
    ("cable_length_range", "[5.0, 1.0]", "0 <= min < max"),
    ("cable_length_range", "[-1.0, 10.0]", "0 <= min < max"),
    ("cable_length_range", "[1.0]", "expected 2 numbers"),
    ("cable_length_range", "[1.0, .inf]", "robot.cable_length_range"),
    ("max_cable_speed", "0.0", "positive"),
    ("max_cable_speed", "fast", "robot.max_cable_speed"),
])
def test_robot_bounds_validated(tmp_path: object, key: str, value: str, words: str) -> None:
    import pathlib

    src = pathlib.Path(CASE.robot.path).read_text()
    path = pathlib.Path(str(tmp_path)) / "robot.yaml"
    path.write_text(src.replace("robot:\n", f"robot:\n  {key}: {value}\n", 1))
    with pytest.raises(params.ParamsError) as err:
        params.load_robot(path)
    assert "robot.yaml" in str(err.value) and key in str(err.value) and words in str(err.value)


def test_robot_bounds_read(tmp_path: object) -> None:
    import pathlib

    src = pathlib.Path(CASE.robot.path).read_text()
    path = pathlib.Path(str(tmp_path)) / "robot.yaml"
    path.write_text(src.replace("robot:\n", "robot:\n  cable_length_range: [0.5, 30]\n  max_cable_speed: 2\n", 1))
    robot = params.load_robot(path)
    assert robot.cable_length_range == (0.5, 30.0) and robot.max_cable_speed == 2.0


def test_length_glitch_of_one_cm(segments: list[WinchSegment]) -> None:
    """-1 cm on one cable of one segment: that segment is a GAP (discontinuous), the next
    re-acquires, every other one is certified."""
    segs = list(segments)
    segs[10] = changed(segs[10], length=with_value(segs[10].length, 3, segs[10].length[3] - 0.01))
    mon = monitor()
    out = run(mon, segs)
    d = out[10]
    assert not d.certify and d.gap_self and kinds(d) == [stream.DISCONTINUOUS]
    assert "length of cable 4" in d.faults[0].message and "length_tolerance" in d.faults[0].message
    assert out[11].certify and out[11].reacquire and not out[11].faults
    assert all(o.certify and not o.reacquire for i, o in enumerate(out) if i not in (10, 11))
    assert (mon.gaps, mon.faults, mon.rejected) == (1, 1, 1)


def test_length_glitch_below_tolerance_accepted(segments: list[WinchSegment]) -> None:
    """-0.5 mm: a discontinuity by default (what rounding explains is about 1e-14 m); accepted
    only with a length_tolerance that covers it."""
    segs = list(segments)
    segs[10] = changed(segs[10], length=with_value(segs[10].length, 3, segs[10].length[3] - 0.5e-3))
    out = run(monitor(), segs)
    assert not out[10].certify and out[10].withdraw == 9
    assert all(d.certify for d in run(monitor(length_tolerance=1e-3), segs))
    assert not run(monitor(length_tolerance=1e-4), segs)[10].certify


def test_velocity_discontinuity(segments: list[WinchSegment]) -> None:
    segs = list(segments)
    segs[7] = changed(segs[7], velocity=with_value(segs[7].velocity, 5, segs[7].velocity[5] + 0.05))
    out = run(monitor(), segs)
    assert not out[7].certify and "actuator_velocity of cable 6" in out[7].faults[0].message
    assert out[8].certify and out[8].reacquire


def test_commanded_velocity_1e3(segments: list[WinchSegment]) -> None:
    segs = list(segments)
    segs[5] = changed(segs[5], commanded=with_value(segs[5].commanded, 2, 1e3))
    out = run(monitor(), segs)
    assert not out[5].certify and out[5].gap_self and kinds(out[5]) == [stream.BAD]
    msg = out[5].faults[0].message
    assert "commanded_velocity of cable(s) [3]" in msg and "max_cable_speed" in msg
    assert out[6].certify and out[6].reacquire


def test_length_1e300_on_a_slack_cable(segments: list[WinchSegment]) -> None:
    segs = list(segments)
    segs[4] = changed(segs[4], length=with_value(segs[4].length, SLACK, 1e300))
    out = run(monitor(), segs)
    assert not out[4].certify and "length of cable(s) [1]" in out[4].faults[0].message
    assert "cable_length_range" in out[4].faults[0].message
    assert out[5].certify and out[5].reacquire


@pytest.mark.parametrize(("field", "value", "words"), [
    ("velocity", math.nan, "not finite"), ("commanded", math.inf, "not finite"),
    ("length", 0.0, "not positive"), ("length", -1.0, "not positive"),
])
def test_invalid_values(segments: list[WinchSegment], field: str, value: float, words: str) -> None:
    segs = list(segments[:6])
    segs[3] = changed(segs[3], **{field: with_value(getattr(segs[3], field), 1, value)})
    out = run(monitor(), segs)
    assert not out[3].certify and out[3].gap_self and words in out[3].faults[0].message
    assert out[4].certify and out[4].reacquire


@pytest.mark.parametrize(("field", "value"), [("duration", 0.0), ("duration", -1e-3), ("time_constant", 0.0),
                                              ("start", math.nan), ("start", -1.0)])
def test_invalid_times(segments: list[WinchSegment], field: str, value: float) -> None:
    segs = list(segments[:6])
    segs[3] = changed(segs[3], **{field: value})
    out = run(monitor(), segs)
    assert not out[3].certify and out[3].gap_self and out[3].faults[0].error
    assert out[4].certify and out[4].reacquire


def test_wrong_cable_count(segments: list[WinchSegment]) -> None:
    segs = list(segments[:6])
    segs[2] = changed(segs[2], commanded=np.append(segs[2].commanded, 0.0))
    out = run(monitor(), segs)
    assert not out[2].certify and "9 values" in out[2].faults[0].message


def test_restart_from_sequence_0(segments: list[WinchSegment]) -> None:
    """The controller restarted: sequence 0 at t = 0 again, a new run, re-acquired; the
    restarted stream is then checked for continuity as before."""
    mon = monitor()
    out = run(mon, segments[:20] + segments[:15])
    d = out[20]
    assert d.certify and d.reacquire and kinds(d) == [stream.RESTART] and not d.faults[0].error
    assert all(o.certify and not o.faults for o in out[21:])
    assert (mon.restarts, mon.runs, mon.gaps, mon.duplicates) == (1, 2, 0, 0)


def test_restart_with_time_jump_back(segments: list[WinchSegment]) -> None:
    """The sequence goes on but the time goes back: a new run."""
    late = [changed(s, sequence=s.sequence + 20) for s in segments[:10]]
    out = run(monitor(), segments[:20] + late)
    assert out[20].certify and out[20].reacquire and kinds(out[20]) == [stream.RESTART]
    assert all(o.certify and not o.reacquire for o in out[21:])


def test_late_start(segments: list[WinchSegment]) -> None:
    mon = monitor()
    out = run(mon, segments[5:10])
    assert out[0].certify and out[0].reacquire and kinds(out[0]) == [stream.LATE_START]
    assert (mon.gaps, mon.faults) == (1, 0)
    assert all(o.certify and not o.reacquire for o in out[1:])


def test_duplicates_ignored(segments: list[WinchSegment]) -> None:
    mon = monitor()
    segs = segments[:8] + [segments[7], segments[3]] + segments[8:12]
    out = run(mon, segs)
    for d in out[8:10]:
        assert not d.certify and not d.gap_self and kinds(d) == [stream.DUPLICATE]
    assert out[10].certify and not out[10].reacquire  # 8 continues 7: nothing lost
    assert mon.duplicates == 2 and mon.gaps == 0


def test_bad_late_copy_ignored(segments: list[WinchSegment]) -> None:
    late = changed(segments[3], length=with_value(segments[3].length, 0, math.nan))
    out = run(monitor(), segments[:8] + [late] + segments[8:10])
    assert not out[8].certify and not out[8].gap_self and "already past" in out[8].faults[0].message
    assert out[9].certify and not out[9].reacquire


def test_missing_segments(segments: list[WinchSegment]) -> None:
    mon = monitor()
    out = run(mon, segments[:5] + segments[9:15])
    d = out[5]
    assert d.certify and d.reacquire and d.missing == (5, 9) and kinds(d) == [stream.MISSING]
    assert d.gap_times == (segments[4].end, segments[9].start)
    assert list(stream.gap_sequences(d, 100)) == [5, 6, 7, 8] and list(stream.gap_sequences(d, 2)) == [5, 6]
    assert mon.missing == 4 and mon.gaps == 1


def test_missing_after_a_bad_segment(segments: list[WinchSegment]) -> None:
    bad = changed(segments[9], length=with_value(segments[9].length, 0, math.nan))
    out = run(monitor(), segments[:5] + [bad] + segments[10:12])
    assert out[5].gap_self and out[5].missing == (5, 9)
    assert out[6].certify and out[6].reacquire and out[6].missing is None


def test_reordering(segments: list[WinchSegment]) -> None:
    """k+1 before k: k is missing when k+1 arrives (GAP, re-acquire at k+1), then ignored."""
    segs = segments[:6] + [segments[7], segments[6]] + segments[8:12]
    out = run(monitor(), segs)
    assert out[6].certify and out[6].reacquire and out[6].missing == (6, 7)
    assert kinds(out[7]) == [stream.DUPLICATE] and not out[7].certify
    assert out[8].certify and not out[8].reacquire


def test_time_gap(segments: list[WinchSegment]) -> None:
    """Consecutive sequence numbers, start 1 us after the previous end: discontinuous."""
    segs = list(segments[:10])
    for i in range(5, 10):
        segs[i] = changed(segs[i], start=segs[i].start + 1e-6)
    out = run(monitor(), segs)
    msg = out[5].faults[0].message
    assert not out[5].certify and "starts at" in msg and "time_tolerance" in msg
    assert out[6].certify and out[6].reacquire
    assert all(o.certify and not o.reacquire for o in out[7:])


def test_time_within_tolerance(segments: list[WinchSegment]) -> None:
    segs = list(segments[:10])
    segs[5] = changed(segs[5], start=segs[5].start + 5e-10)
    assert not run(monitor(), segs)[5].certify  # (rounding explains about 1e-16 s here)
    assert all(d.certify for d in run(monitor(time_tolerance=1e-9), segs))


def test_two_interleaved_streams(segments: list[WinchSegment]) -> None:
    """Two publishers from sequence 0 with different data, interleaved: detected, and nothing
    from a mixture certified (each accepted segment continues the one accepted before it)."""
    other = [changed(s, length=s.length + 0.05) for s in segments[:20]]
    mixed = [x for pair in zip(segments[:20], other) for x in pair]
    mon = monitor()
    out = run(mon, mixed)
    assert mon.interleaved
    assert sum(1 for d in out for f in d.faults if f.kind == stream.INTERLEAVED) == 1
    accepted = [s for s, d in zip(mixed, out) if d.certify]
    decisions = [d for d in out if d.certify]
    for prev, (seg, d) in zip(accepted, zip(accepted[1:], decisions[1:])):
        if not d.reacquire:
            assert seg.sequence == prev.sequence + 1 and not mon.discontinuity(prev, seg)


def test_settings_validated() -> None:
    with pytest.raises(ValueError, match="length_tolerance"):
        StreamSettings(length_tolerance=-1.0)
    with pytest.raises(ValueError, match="time_tolerance"):
        StreamSettings(time_tolerance=math.nan)


def test_never_certified_through_the_tracker(segments: list[WinchSegment]) -> None:
    """The monitor in front of the tracker, as the node and analyze --recertify use it: no
    verdict from a corrupted segment, re-acquired (FEASIBLE, offline configuration) after each."""
    offline = runner.run_case(CASE, 0.03, keep=True)
    segs = list(segments)
    glitches = {
        4: changed(segs[4], length=with_value(segs[4].length, SLACK, 1e300)),
        9: changed(segs[9], commanded=with_value(segs[9].commanded, 2, 1e3)),
        14: changed(segs[14], length=with_value(segs[14].length, 3, segs[14].length[3] - 0.01)),
    }
    for k, s in glitches.items():
        segs[k] = s
    tracker = runner.build(CASE).tracker
    mon = monitor()
    statuses: dict[int, Status] = {}
    for seg in segs:
        d = mon.accept(seg)
        if d.certify:
            if d.reacquire:
                tracker.taut = None
            rep = tracker.process(seg)
            statuses[seg.sequence] = rep.status
            assert rep.taut == offline.reports[seg.sequence].taut
        elif d.gap_self:
            statuses[seg.sequence] = Status.GAP
    for k in glitches:
        assert statuses[k] == Status.GAP
        assert statuses[k + 1] == Status.FEASIBLE
    assert sorted(statuses) == list(range(len(segs)))


def test_analyze_counts_sequences_missing_from_a_bag() -> None:
    from cdpr_monitor import analysis

    acc = analysis._sequence_accounting([0, 1, 2, 5, 6, 6, 9])
    assert acc == {"messages": 7, "distinct": 6, "first": 0, "last": 9, "missing": 4, "repeated": 1}
    assert analysis._sequence_accounting([]) is None


def test_break_continuity(segments: list[WinchSegment]) -> None:
    """The caller could not handle segment 5 (e.g. not deserializable) and gave it a GAP: 6
    re-acquires and 5 is not reported missing; a bogus sequence number is not trusted."""
    mon = monitor()
    run(mon, segments[:5])
    mon.break_continuity(5)
    d = mon.accept(segments[6])
    assert d.certify and d.reacquire and d.missing is None and not d.faults
    mon.break_continuity(10**12)
    d = mon.accept(segments[7])
    assert d.certify and d.reacquire and d.missing is None


def test_continuity_against_a_non_finite_model_end_is_a_fault(segments: list[WinchSegment]) -> None:
    """A previous segment whose model end is not finite (time constant 5e-324 s: dt / t_a
    overflows; with Vc = V0 on one cable its length is 0 * inf = NaN, the others' are infinite)
    never lets the next segment through; the NaN cable is named (as numpy's argmax did)."""
    for cable in (0, 5, N - 1):
        first = changed(segments[0], time_constant=5e-324,
                        commanded=with_value(segments[0].commanded, cable, float(segments[0].velocity[cable])))
        mon = monitor()
        assert mon.accept(first).certify
        d = mon.accept(segments[1])
        assert not d.certify and d.gap_self and kinds(d) == [stream.DISCONTINUOUS]
        assert f"cable {cable + 1} " in d.faults[0].message


def test_continuity_names_the_worst_cable(segments: list[WinchSegment]) -> None:
    nxt = segments[1]
    bumped = changed(nxt, length=with_value(with_value(nxt.length, 2, nxt.length[2] + 0.002), 6,
                                            nxt.length[6] - 0.005))
    mon = monitor()
    mon.accept(segments[0])
    d = mon.accept(bumped)
    assert not d.certify and "length of cable 7 " in d.faults[0].message
    assert "allowed: rounding + length_tolerance" in d.faults[0].message
    # within the tolerance on every cable although the differences add up beyond it
    mon = monitor(length_tolerance=0.0009)
    mon.accept(segments[0])
    spread = nxt.length + np.array([0.0008, -0.0008] * (N // 2) + [0.0008] * (N % 2))
    assert mon.accept(changed(nxt, length=spread)).certify


def bounded(seg: WinchSegment, length_error: float = 0.0, velocity_error: float = 0.0,
            spread: float = 0.0) -> WinchSegment:
    """``seg`` with the same error on every cable and a time-constant range of +- spread."""
    t = seg.time_constant
    return changed(seg, length_error=np.full(N, length_error), velocity_error=np.full(N, velocity_error),
                   time_constant_range=(t * (1 - spread), t * (1 + spread)) if spread else None)


def test_bounds_widen_the_continuity_tolerance(segments: list[WinchSegment]) -> None:
    """A start length 2 mm off the previous model's end (length_tolerance 1 mm) continues the
    stream only if the segments' length errors cover the other 1 mm; the same for velocities."""
    mon = monitor(length_tolerance=1e-3, velocity_tolerance=1e-2)
    prev, seg = segments[4], segments[5]
    glitch = changed(seg, length=with_value(seg.length, 2, seg.length[2] + 2e-3))
    assert "length of cable 3" in mon.discontinuity(prev, glitch)
    assert mon.discontinuity(bounded(prev, 0.6e-3), bounded(glitch, 0.6e-3)) == ""
    assert "length of cable 3" in mon.discontinuity(bounded(prev, 0.4e-3), bounded(glitch, 0.4e-3))
    # the previous segment's velocity error moves its end length by e_V dt (dt = 1 ms)
    assert mon.discontinuity(bounded(prev, 0.0, 1.1), glitch) == ""
    vel = changed(seg, velocity=with_value(seg.velocity, 0, seg.velocity[0] + 0.015))
    assert "actuator_velocity of cable 1" in mon.discontinuity(prev, vel)
    assert mon.discontinuity(prev, bounded(vel, 0.0, 0.006)) == ""


def test_time_constant_range_widens_the_continuity_tolerance(segments: list[WinchSegment]) -> None:
    """A start length explained by a time constant inside the previous segment's range."""
    mon = monitor(length_tolerance=1e-12, velocity_tolerance=1e-9)
    prev = next(s for s in segments if np.max(np.abs(s.commanded - s.velocity)) > 1e-3)
    other = changed(prev, time_constant=prev.time_constant * 1.08)
    nxt = WinchSegment(prev.sequence + 1, prev.end, prev.duration, prev.time_constant,
                       other.length_at(prev.duration), other.velocity_at(prev.duration), prev.commanded)
    assert mon.discontinuity(prev, nxt) != ""
    assert mon.discontinuity(bounded(prev, spread=0.1), nxt) == ""
    assert mon.discontinuity(bounded(prev, spread=0.03), nxt) != ""  # (tolerance: the whole spread of the range)


@pytest.mark.parametrize(("fields", "words"), [
    ({"length_error": np.full(N, math.nan)}, "length_error of cable(s) [1, 2, 3, 4, 5, 6, 7, 8] is not finite"),
    ({"velocity_error": -np.ones(N)}, "velocity_error of cable(s)"),
    ({"length_error": np.ones(3)}, "length_error has 3 values, the robot 8 cables"),
    ({"time_constant_range": (0.006, 0.01)}, "time constant range [0.006, 0.01] s must be finite, positive and "
                                             "contain time_constant 0.005 s"),
    ({"time_constant_range": (0.0, 0.01)}, "must be finite, positive"),
    ({"length_error": np.full(N, 1e3)}, "length - length_error of cable(s)"),
])
def test_invalid_bounds_named(segments: list[WinchSegment], fields: dict[str, object], words: str) -> None:
    why = monitor().validate(changed(segments[3], **fields))
    assert why.startswith("segment 3: ") and words in why, why
