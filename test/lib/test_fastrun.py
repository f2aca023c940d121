"""The compiled run of segments (``Tracker.process_run``, :mod:`cdpr_monitor.fastrun`) gives what
one ``Tracker.process`` per segment gives, bit for bit: every report (status, configuration,
verdict with its box, tensions, margins and z, events, reasons, work), every segment's packed
state, the certification count, the changes and the tracker's state after each period, on runs
through holds (near-taut segments at rest, accepted in the compiled loop) that take every way out
of the compiled loop (a segment certified neither FEASIBLE nor near-taut at rest, a carried step
too short for the segment, the end of the outer-loop period) on 6-cable, 5-cable (II-E) and
12-cable robots, exact and with measurement bounds.  Its step rule and its segment checks are
compared with the Python ones they replace.
"""

from __future__ import annotations

import math
import pathlib
from collections import Counter
from typing import Any

import numpy as np
import pytest

from cdpr_monitor import fastrun, runner
from cdpr_monitor import tracker as tracker_module
from cdpr_monitor.interval import Interval
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import StepCeiling
from cdpr_monitor.verdict import Status
from cdpr_monitor.winch import SegmentError, WinchSegment

PARAMS = pathlib.Path(__file__).resolve().parents[2] / "params"

#: (case file, seconds, measurement bounds): the paper circle (changes), the high-gain circle
#: (5-cable stretches), a pick-and-place with holds (NEAR_TAUT, a lost track), 12 cables; the
#: circle measured (bounds LE, VE, SPREAD as ``cdpr-monitor bench --bounds``: mostly FEASIBLE, and
#: mostly UNCERTAIN)
CASES = (
    ("paper_case.yaml", 20.0, None),
    ("case_paper_high_gain.yaml", 12.0, None),
    ("case_pick_place.yaml", 10.0, None),
    ("case_ring12.yaml", 3.0, None),
    ("paper_case.yaml", 8.0, (1e-9, 2e-6, 0.05)),
    ("paper_case.yaml", 1.0, (1e-6, 2e-3, 0.05)),
)


def _same(a: Any, b: Any, where: str) -> None:
    """a and b equal bit for bit (arrays by their bytes, NaN equal to NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert isinstance(a, np.ndarray) and isinstance(b, np.ndarray), where
        assert a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes(), where
    elif isinstance(a, Interval):
        assert isinstance(b, Interval), where
        _same(a.lo, b.lo, where + ".lo")
        _same(a.hi, b.hi, where + ".hi")
    elif isinstance(a, tuple):
        assert isinstance(b, tuple) and type(a) is type(b) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), where
    else:
        assert type(a) is type(b) and a == b, (where, a, b)


@pytest.fixture(scope="module")
def stops() -> Counter[int]:
    return Counter()


@pytest.mark.parametrize(("name", "duration", "bounds"), CASES)
def test_a_compiled_run_gives_every_report_of_the_segment_by_segment_run(
    name: str, duration: float, bounds: tuple[float, float, float] | None, stops: Counter[int],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    run_segments = tracker_module.run_segments

    def counted(*args: Any) -> Any:
        out = run_segments(*args)
        stops[out[0]] += 1
        return out

    case = load_case(PARAMS / name)
    plain = runner.run_case(case, duration, keep=True, compiled_run=False, bounds=bounds)
    monkeypatch.setattr(tracker_module, "run_segments", counted)
    before = sum(stops.values())
    fast = runner.run_case(case, duration, keep=True, compiled_run=True, bounds=bounds)
    assert sum(stops.values()) > before  # the compiled path ran
    assert len(plain.reports) == len(fast.reports) == round(duration / case.controller.inner_period)
    for i, (a, b) in enumerate(zip(plain.reports, fast.reports, strict=True)):
        _same(tuple(a), tuple(b), f"{name}: report {i}")
    for a, b in zip(plain.segments, fast.segments, strict=True):
        assert (a.sequence, a.start, a.duration, a.time_constant) == (b.sequence, b.start, b.duration, b.time_constant)
        assert a.bounded == b.bounded == (bounds is not None)
        assert a.time_constant_range == b.time_constant_range
        _same(a.packed, b.packed, f"{name}: segment {a.sequence}")
    _same(tuple(plain.events), tuple(fast.events), f"{name}: changes")
    assert plain.certifications == fast.certifications
    assert plain.status_counts == fast.status_counts
    assert plain.notes == fast.notes
    assert (plain.final, plain.simulated) == (fast.final, fast.simulated)


def _tracker_state(tr: tracker_module.Tracker) -> tuple[Any, ...]:
    """What the tracker carries from one segment to the next."""
    ce = tr._ceiling
    last = [(v.z.tobytes() if v is not None and v.z is not None else None, s)
            for v, s in ((tr._last, tr._last_start), (tr._prev, tr._prev_start))]
    return (tr.taut, np.asarray(tr.guess).tobytes(), tr._continuous, tr._step, tr._near_end, tr.hole_since,
            tr._rest_taut, tr._prev_uncertain, tr.segments, tr.last_sequence, tr.data.certifications,
            (ce.length, ce.streak, ce.backoff, ce.probe), last, tr._work,
            {k: v.tobytes() for k, v in tr.data.preconditioners.items()})


@pytest.mark.parametrize(("name", "duration"), [("case_pick_place.yaml", 8.0), ("case_paper_high_gain.yaml", 4.0)])
def test_the_tracker_carries_the_same_state_after_each_compiled_run(name: str, duration: float) -> None:
    """Through holds (near-taut at rest, a lost track) and 5-cable stretches: after every period
    the tracker's state is the one of one process() per segment."""
    case = load_case(PARAMS / name)
    a, b = runner.build(case), runner.build(case)
    total = round(duration / case.controller.inner_period)
    done = 0
    while done < total:
        seg = b.controller.next_segment()
        run = b.tracker.process_run(seg, min(total - done, b.controller.period_left(seg.sequence)),
                                    case.controller.inner_period)
        if run.end_state is not None:
            b.controller.resume(seg.sequence + run.processed, run.end_state)
        for _ in range(run.processed):
            a.tracker.process(a.controller.next_segment())
        done += run.processed
        assert _tracker_state(a.tracker) == _tracker_state(b.tracker), done
        assert a.controller._k == b.controller._k
        assert a.controller._state.tobytes() == b.controller._state.tobytes(), done


def test_without_reports_the_counts_are_the_same(monkeypatch: pytest.MonkeyPatch) -> None:
    case = load_case(PARAMS / "case_pick_place.yaml")
    plain = runner.run_case(case, 6.0, compiled_run=False)
    accepted = tracker_module.Tracker._accepted_run
    near: list[int] = []

    def counted(self: tracker_module.Tracker, *args: Any) -> Any:
        out = accepted(self, *args)
        near.extend(r.sequence for r in out[0] if r.status == Status.NEAR_TAUT)
        return out

    monkeypatch.setattr(tracker_module.Tracker, "_accepted_run", counted)
    fast = runner.run_case(case, 6.0, compiled_run=True)
    assert len(near) > 500  # the holds' segments accepted near-taut in the compiled loop (708 of 6000)
    assert (plain.status_counts, plain.certifications, plain.notes) == (fast.status_counts, fast.certifications,
                                                                       fast.notes)
    _same(tuple(plain.events), tuple(fast.events), "changes")
    assert len(fast.latencies) == len(plain.latencies) == 6000


def test_the_runs_above_left_the_compiled_loop_every_way(stops: Counter[int]) -> None:
    """(after the parametrized runs: a run that never took a way out would not test it)"""
    if not stops:
        pytest.skip("run with the compiled-run comparisons")
    assert stops[fastrun.STOP_COUNT] > 0 and stops[fastrun.STOP_STEP] > 0 and stops[fastrun.STOP_VERDICT] > 0


def test_the_compiled_constants_are_the_trackers() -> None:
    assert fastrun._BELOW == tracker_module._BELOW and fastrun._TAIL == tracker_module._TAIL
    assert fastrun._FEAS == Status.FEASIBLE and fastrun._NEAR == Status.NEAR_TAUT


def test_the_step_rule_is_the_trackers() -> None:
    rng = np.random.default_rng(7)
    py = StepCeiling()
    floats = np.array([py.length, py.streak, py.backoff, py.probe])
    h = 1e-3
    for i in range(4000):
        if rng.random() < 0.1:
            py.failed(h * rng.uniform(0.5, 2.0))
            floats[:] = (py.length, py.streak, py.backoff, py.probe)
        growth = float(rng.choice([1.2, 1.5, 2.0]))
        length = h * float(rng.uniform(0.2, 1.5))
        want = py.grown(h, growth, length)
        got = fastrun._grown(floats, h, growth, length)
        assert got == want, i
        assert (floats[0], floats[1], floats[2], floats[3]) == (py.length, py.streak, py.backoff, py.probe), i
        h = min(max(want, 1e-6), 1e-2)


@pytest.mark.parametrize("bounded", [False, True])
@pytest.mark.parametrize("fault", ["nan_length", "inf_velocity", "nan_command", "zero_length", "negative_length",
                                   "zero_time_constant", "nan_time_constant", "zero_duration", "length_below_error",
                                   "good"])
def test_the_compiled_segment_check_is_winch_segment_check(fault: str, bounded: bool) -> None:
    m = 8
    packed = np.concatenate([np.full(m, 5.0), np.full(m, 0.01), np.full(m, -0.02), [0.005]])
    duration = 1e-3
    if fault == "length_below_error" and not bounded:
        pytest.skip("an error needs bounds")
    if fault == "nan_length":
        packed[3] = math.nan
    elif fault == "inf_velocity":
        packed[m + 2] = math.inf
    elif fault == "nan_command":
        packed[2 * m + 7] = math.nan
    elif fault == "zero_length":
        packed[0] = 0.0
    elif fault == "negative_length":
        packed[5] = -1e-9
    elif fault == "zero_time_constant":
        packed[3 * m] = 0.0
    elif fault == "nan_time_constant":
        packed[3 * m] = math.nan
    elif fault == "zero_duration":
        duration = 0.0
    errors = np.full(m, 1e-3)
    if fault == "length_below_error":
        errors[4] = 5.0
    t_a = float(packed[3 * m])
    seg = WinchSegment(3, 3e-3, duration, t_a, packed[:m], packed[m : 2 * m], packed[2 * m : 3 * m],
                       errors if bounded else None, np.full(m, 1e-4) if bounded else None,
                       (0.004, 0.006) if bounded and math.isfinite(t_a) and t_a > 0 else None)
    assert seg.bounded == bounded
    try:
        seg.check(m)
        valid = True
    except SegmentError:
        valid = False
    assert fastrun._state_ok(np.array(seg.packed), m, duration) == valid
    assert valid == (fault == "good")
