"""records.state_of_report builds its State without the dataclass's generated __init__ (speed):
the record is the one the constructor gives (fields, equality, frozen), for every kind of
report of the paper case's first 50 ms and a report without a verdict."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cdpr_monitor import params, records, runner
from cdpr_monitor.verdict import SegmentReport, Status


@pytest.fixture(scope="module")
def reports() -> tuple[int, list[SegmentReport]]:
    setup = runner.build(params.load_case())
    out = [setup.tracker.process(seg) for seg in setup.controller.segments(0.05)]
    out.append(SegmentReport(7, 0.5, 0.501, Status.FAILED, None, None, (), 0, "no configuration"))
    return setup.model.n_cables, out


def test_state_of_report_is_the_constructor_s_record(reports: tuple[int, list[SegmentReport]]) -> None:
    n, reps = reports
    for rep in reps:
        got = records.state_of_report(rep, n)
        values = [getattr(got, f.name) for f in dataclasses.fields(records.State)]
        want = records.State(*values)
        assert type(got) is records.State and got == want and repr(got) == repr(want)
        assert vars(got) == vars(want)
        assert isinstance(got.status, Status) and got.status == rep.status
        with pytest.raises(dataclasses.FrozenInstanceError):
            got.sequence = 1  # type: ignore[misc]
        assert dataclasses.replace(got, reason="x").reason == "x"
        if rep.verdict is not None and rep.verdict.tensions is not None:
            assert np.array_equal(got.tension_lo, rep.verdict.tensions.lo)


def test_status_values_without_a_status_stay_ints() -> None:
    assert records._status(3) is Status(3) and records._status(np.uint8(0)) is Status(0)
    assert records._status(records.WITHDRAWN) == records.WITHDRAWN and type(records._status(200)) is int
