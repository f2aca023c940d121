"""Reaching a hold: the walk enters rest once a segment's margin settles inside [-delta, delta]
(``Tracker._enters_rest``).

As the platform comes to a hold, the controller brings a slack cable's margin to within nanometres
of 0, where a certification at one instant encloses it in [-delta, delta] but cannot decide its
sign.  The walk found a near-taut stretch (halving to epsilon, the bracket end moved on until the
margin was certified positive at an instant), and since that instant was not near-taut, took it for
a tangential contact and walked on in motion, into the next stretch: 5 to 8 stretches and up to 422
certifications for one segment of the 5 s waypoint plan of scripts/bench_forecast.py.  Now the
segment's second near-taut stretch enters rest if C is near-taut at the segment's end too.  It
chooses where the certifications are made: the statuses of every segment and every change
(configurations, cause, cable, certified, successor) are the same with and without it.  A crossing
in motion is not a settling margin: the high-gain circle's change at 9.798 s, preceded by near-taut
stretches in its segment, stays certified (a rule entering rest at every second stretch loses it).
"""

from __future__ import annotations

import pathlib
from collections import Counter

import pytest

from cdpr_monitor import runner
from cdpr_monitor import tracker as tracker_module
from cdpr_monitor.params import load_case
from cdpr_monitor.verdict import Status, Successor
from helpers.cases import BENCH_PLAN, waypoint_case

PARAMS = pathlib.Path(__file__).resolve().parents[2] / "params"
HOLDS = ((1.2, 1.7), (3.0, 3.5))  # s: BENCH_PLAN's holds
DURATION = 3.2  # s


@pytest.fixture(scope="module")
def case(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    return waypoint_case(tmp_path_factory.mktemp("rest_entry"), "rest_entry", BENCH_PLAN)


def _run(case: pathlib.Path, duration: float) -> tuple[list[tuple[float, Status, int]], list[tuple[object, ...]]]:
    """Each segment's (start, status, certifications) and every change of the run."""
    st = runner.build(load_case(case))
    segments = []
    changes: list[tuple[object, ...]] = []
    for seg in st.controller.segments(duration):
        r = st.tracker.process(seg)
        segments.append((seg.start, r.status, r.work))
        changes += [(e.before, e.after, e.cause, e.cable, e.certified, e.successor, e.t_lower, e.t_upper)
                    for e in r.events]
    return segments, changes


def _first_stretch_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """The rule before: rest only where the stretch's own end is near-taut."""
    enters = tracker_module.Tracker._enters_rest
    monkeypatch.setattr(tracker_module.Tracker, "_enters_rest", lambda self, seg, b, again: enters(self, seg, b, False))


def test_a_hold_is_entered_in_fewer_certifications_with_the_same_statuses_and_changes(
    case: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    now, now_changes = _run(case, DURATION)
    _first_stretch_only(monkeypatch)
    before, before_changes = _run(case, DURATION)
    assert [s[:2] for s in now] == [s[:2] for s in before]
    assert len(now_changes) == len(before_changes) > 0
    for a, b in zip(now_changes, before_changes, strict=True):
        assert a[:6] == b[:6]
        assert max(a[6], b[6]) <= min(a[7], b[7])  # type: ignore[operator]
    for hold in HOLDS:
        held = [i for i, (t, st, _) in enumerate(now)
                if hold[0] <= t < min(hold[1], DURATION) and st == Status.NEAR_TAUT]
        assert held, Counter(st.name for _, st, _ in now)
        entry = held[0]
        # the segment reaching rest: several stretches before, far fewer certifications now
        assert now[entry][2] < 0.85 * before[entry][2], (now[entry], before[entry])
        # then at rest: the next segments near-taut, in at most 3 certifications each
        rest = now[entry + 1 : entry + 51]
        assert all(st == Status.NEAR_TAUT and w <= 3 for _, st, w in rest), rest
    assert sum(w for *_, w in now) < sum(w for *_, w in before)


def test_a_crossing_after_near_taut_stretches_stays_certified() -> None:
    _, changes = _run(PARAMS / "case_paper_high_gain.yaml", 9.81)
    at = [c for c in changes if 9.798 <= c[6] <= 9.7982]  # type: ignore[operator]
    assert len(at) == 1, changes[-3:]
    assert at[0][4] is True and at[0][5] == Successor.UNIQUE, at[0]
