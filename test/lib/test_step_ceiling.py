"""The step rule's ceiling (tracker.StepCeiling): failed pose tests are not repeated step after step.

A step whose Krawczyk test fails is halved; without a memory of it, the step grown after the
halves' success is the one that failed, in every segment of a fast stretch of motion.  The
ceiling keeps the grown steps below a failed length until a probe tries it again.  It saves
certifications only: the same run with and without it must reach the same statuses and the same
configuration changes (every certificate is checked as usual, whatever the step: the oracle
tests of test_caspr_tracking.py and test_trajectory_soundness.py run through this rule).
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import pytest

from cdpr_monitor import runner
from cdpr_monitor import tracker as tracker_module
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import StepCeiling
from cdpr_monitor.verdict import Failure

PARAMS = Path(__file__).resolve().parents[2] / "params"


def test_a_failed_length_caps_the_growth_below_it() -> None:
    c = StepCeiling()
    assert c.grown(0.25e-3, 2.0, 0.25e-3) == 0.5e-3  # no failure yet: plain growth
    c.failed(0.5e-3)
    assert c.grown(0.25e-3, 2.0, 0.25e-3) == pytest.approx(0.375e-3)  # 0.75 of the failed length
    c = StepCeiling()
    c.failed(0.5e-3)
    assert c.grown(0.45e-3, 2.0, 0.45e-3) == 0.45e-3  # never shorter than the certified step
    assert c.grown(0.1e-3, 1.2, 0.1e-3) == pytest.approx(0.12e-3)  # growth under the cap is kept


def test_the_failed_length_is_probed_again_with_a_growing_backoff() -> None:
    c = StepCeiling()
    c.failed(1e-3)
    c.grown(0.5e-3, 2.0, 0.5e-3)
    assert c.length == 1e-3
    assert c.grown(0.5e-3, 2.0, 0.5e-3) == 1e-3  # the 2nd certified step: the probe
    assert c.length == math.inf and c.probe == 1e-3
    c.failed(1e-3)  # the probe failed: twice as many steps before the next one
    assert c.backoff == 4
    for _ in range(3):
        assert c.grown(0.5e-3, 2.0, 0.5e-3) == pytest.approx(0.75e-3)  # capped while the ceiling holds
    assert c.length < math.inf
    c.grown(0.5e-3, 2.0, 0.5e-3)
    assert c.length == math.inf  # 4th: probe again
    for _ in range(10):
        c.failed(1e-3)
        for _ in range(c.backoff):
            c.grown(0.5e-3, 2.0, 0.5e-3)
    assert c.backoff == 64  # bounded


def test_only_a_probe_certified_over_the_failed_length_resets_the_backoff() -> None:
    c = StepCeiling(length=math.inf, streak=0, backoff=8, probe=1e-3)
    c.grown(1e-3, 2.0, 0.4e-3)  # the probe's step was cut at the segment's end: proves nothing
    assert (c.backoff, c.probe) == (8, 1e-3)
    c.grown(1e-3, 2.0, 1e-3)
    assert (c.backoff, c.probe) == (2, 0.0)


def _run(case: str, duration: float) -> tuple[Counter[int], list[tuple[object, ...]], Counter[str]]:
    """Failure codes of every certification, the changes and the segments' statuses of a run."""
    st = runner.build(load_case(PARAMS / case))
    codes: Counter[int] = Counter()
    certify = tracker_module.certify_configuration_fast

    def counted(*args: object, **kwargs: object) -> object:
        v = certify(*args, **kwargs)  # type: ignore[arg-type]
        codes[int(v.failure)] += 1
        return v

    changes: list[tuple[object, ...]] = []
    statuses: Counter[str] = Counter()
    mp = pytest.MonkeyPatch()
    mp.setattr(tracker_module, "certify_configuration_fast", counted)
    try:
        for seg in st.controller.segments(duration):
            r = st.tracker.process(seg)
            statuses[r.status.name] += 1
            changes += [(e.before, e.after, e.cause, e.certified) for e in r.events]
    finally:
        mp.undo()
    return codes, changes, statuses


def test_a_fast_stretch_repeats_few_failed_pose_tests_and_concludes_the_same(monkeypatch: pytest.MonkeyPatch) -> None:
    # the first 3 s of CASPR's CoGiRo trajectory: Krawczyk fails over steps of more than a
    # fraction of a segment, for hundreds of segments in a row (2026-12-25, with the moving
    # centre: 4570 of 14384 certifications fail it without the ceiling, 145 of 9644 with it;
    # the first second alone, the stretch of this test before, no longer holds enough)
    with_ceiling = _run("case_caspr_cogiro.yaml", 3.0)

    def no_cap(self: StepCeiling, h: float, growth: float, length: float) -> float:
        return growth * h

    monkeypatch.setattr(StepCeiling, "grown", no_cap)
    without = _run("case_caspr_cogiro.yaml", 3.0)
    failed = with_ceiling[0][Failure.KRAWCZYK_FAILED]
    failed_before = without[0][Failure.KRAWCZYK_FAILED]
    total, total_before = sum(with_ceiling[0].values()), sum(without[0].values())
    assert failed_before > 0.15 * total_before  # the stretch this is about
    assert failed < 0.05 * total
    assert total < 0.75 * total_before
    assert with_ceiling[1] == without[1]  # the same changes, in the same order
    assert with_ceiling[2] == without[2]
