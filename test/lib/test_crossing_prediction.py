"""The walk's crossing prediction (tracker._crossing_distance, Tracker._shorter_step / _approach).

A step that leaves one cable's sign undecided was halved until the halves certified, again and
again up to the crossing: about two certifications per halving of the step, from a millisecond
down to the located length (1 ns).  The prediction extrapolates that cable's margin or tension
through the midpoints of its enclosures on the last two certified steps and steps to a share of
the time to its zero instead.  It chooses where steps end, not what they certify: the same run
with and without it must reach the same statuses and the same changes (every certificate is
checked as usual; the oracle tests of test_trajectory_soundness.py run through this rule).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from cdpr_monitor import runner
from cdpr_monitor import tracker as tracker_module
from cdpr_monitor.interval import Interval
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import _crossing_distance
from cdpr_monitor.verdict import Failure, Status, Verdict

PARAMS = Path(__file__).resolve().parents[2] / "params"
TAUT = (2, 3, 4, 5, 6, 7)


def _verdict(s_lo: float, s_hi: float, margin: float, tension: float, half_width: float = 1e-9) -> Verdict:
    """A FEASIBLE verdict on [s_lo, s_hi] whose cable 0 (slack) has its margin enclosed around
    ``margin`` (m) and cable 2 (taut) its tension around ``tension`` (N)."""
    m = np.zeros(8)
    m[0] = margin
    t = np.zeros(8)
    t[2] = tension
    box = Interval(np.zeros(12), np.zeros(12))
    return Verdict(
        Status.FEASIBLE, Status.FEASIBLE, Status.FEASIBLE, TAUT, s_lo, s_hi, box,
        Interval(t - half_width, t + half_width), Interval(m - half_width, m + half_width), (), (), "",
        np.zeros(12), 1.0, (), Failure.NONE,
    )


def _line(t: float) -> float:
    return 1e-6 - 4e-3 * t  # m: 0 at t = 2.5e-4 s


def test_the_zero_of_the_line_through_two_certified_steps() -> None:
    prev = _verdict(0.0, 1e-4, _line(0.5e-4), 10.0 - 4e4 * 0.5e-4)
    last = _verdict(1e-4, 2e-4, _line(1.5e-4), 10.0 - 4e4 * 1.5e-4)
    assert _crossing_distance(prev, 0.0, last, 0.0, 0, TAUT, 2e-4) == pytest.approx(0.5e-4, rel=1e-9)
    # a taut cable: its tension, 0 at 2.5e-4 s as well
    assert _crossing_distance(prev, 0.0, last, 0.0, 2, TAUT, 2e-4) == pytest.approx(0.5e-4, rel=1e-9)
    # the same steps in two segments (segment offsets, absolute starts)
    last_next = _verdict(0.0, 1e-4, _line(1.5e-4), 4.0)
    assert _crossing_distance(prev, 0.0, last_next, 1e-4, 0, TAUT, 2e-4) == pytest.approx(0.5e-4, rel=1e-9)


def test_no_prediction_without_a_line_falling_towards_zero() -> None:
    prev = _verdict(0.0, 1e-4, _line(0.5e-4), 1.0)
    last = _verdict(1e-4, 2e-4, _line(1.5e-4), 1.0)
    assert _crossing_distance(last, 0.0, prev, 0.0, 0, TAUT, 1e-4) == 0.0  # rising
    assert _crossing_distance(prev, 0.0, last, 0.0, 2, TAUT, 2e-4) == 0.0  # constant
    assert _crossing_distance(None, 0.0, last, 0.0, 0, TAUT, 2e-4) == 0.0
    assert _crossing_distance(prev, 0.0, last, 0.0, 0, (1, 2, 3, 4, 5, 6), 2e-4) == 0.0  # another configuration
    gap = _verdict(1.5e-4, 2e-4, _line(1.75e-4), 1.0)
    assert _crossing_distance(prev, 0.0, gap, 0.0, 0, TAUT, 2e-4) == 0.0  # not adjacent
    assert _crossing_distance(prev, 0.0, last, 0.0, 0, TAUT, 3e-4) == 0.0  # the walk is not where last ends
    below = _verdict(1e-4, 2e-4, -1e-7, 1.0)
    assert _crossing_distance(prev, 0.0, below, 0.0, 0, TAUT, 2e-4) == 0.0  # (not a certified margin)
    nan = _verdict(1e-4, 2e-4, float("nan"), 1.0)
    assert _crossing_distance(prev, 0.0, nan, 0.0, 0, TAUT, 2e-4) == 0.0


def _run(case: str, duration: float) -> tuple[int, int, list[tuple[object, ...]], Counter[str]]:
    """The certifications of a run, those in segments with a change, the changes (with their
    enclosures) and the segments' statuses."""
    st = runner.build(load_case(PARAMS / case))
    n = [0]
    certify = tracker_module.certify_configuration_fast

    def counted(*args: object, **kwargs: object) -> object:
        n[0] += 1
        return certify(*args, **kwargs)  # type: ignore[arg-type]

    changes: list[tuple[object, ...]] = []
    statuses: Counter[str] = Counter()
    at_changes = 0
    mp = pytest.MonkeyPatch()
    mp.setattr(tracker_module, "certify_configuration_fast", counted)
    try:
        for seg in st.controller.segments(duration):
            before = n[0]
            r = st.tracker.process(seg)
            statuses[r.status.name] += 1
            if r.events:
                at_changes += n[0] - before
            changes += [(e.before, e.after, e.cause, e.cable, e.certified, e.successor, e.t_lower, e.t_upper)
                        for e in r.events]
    finally:
        mp.undo()
    return n[0], at_changes, changes, statuses


@pytest.mark.parametrize("case", ["paper_case.yaml", "case_ring12.yaml"])
def test_changes_are_reached_in_fewer_steps_and_are_the_same(case: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # the circle's first changes (0.09-0.19 s), the ring's first three
    predicted = _run(case, 0.3)
    monkeypatch.setattr(tracker_module, "_crossing_distance", lambda *args: 0.0)
    halved = _run(case, 0.3)
    assert predicted[3] == halved[3]
    assert len(predicted[2]) == len(halved[2]) > 0
    for a, b in zip(predicted[2], halved[2], strict=True):
        assert a[:6] == b[:6]  # configurations, cause, cable, certified, successor
        assert max(a[6], b[6]) <= min(a[7], b[7])  # both enclosures hold the change: they intersect
    assert predicted[1] < 0.9 * halved[1]
    assert predicted[0] < halved[0]
