"""Exceptions that carry their structure as fields (issue 22, item 4), used where the text was
parsed back before: WinchSegment.check's SegmentError (stream.validate names the message field),
JointInputError (the joint_input node names the parameter), PlanError (the plan follower's
reason without the plan's name), ParamsError (file, key, reason).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cdpr_monitor import joint_input as ji
from cdpr_monitor import params
from cdpr_monitor.plan import PlanError
from cdpr_monitor.stream import Plausibility, StreamMonitor
from cdpr_monitor.winch import SegmentError, WinchSegment

CASE = params.load_case()
N = CASE.robot.n_cables


def _segment(**changes: object) -> WinchSegment:
    base: dict[str, object] = {"sequence": 4, "start": 0.1, "duration": 0.001, "time_constant": 0.01,
                               "length": np.full(N, 1.5), "velocity": np.zeros(N), "commanded": np.zeros(N)}
    base.update(changes)
    return WinchSegment(**base)  # type: ignore[arg-type]


@pytest.mark.parametrize(("changes", "field", "message"), [
    ({"start": math.nan}, "start", "segment 4: segment_start is nan"),
    ({"time_constant": math.inf}, "time_constant", "segment 4: actuator_time_constant is inf"),
    ({"duration": 0.0}, "duration", "segment 4: segment_duration 0.0 s and time constant 0.01 s must be positive"),
    ({"velocity": np.full(N, math.nan)}, "velocity", "segment 4: actuator_velocity of cable(s) [1, 2, 3, 4, 5, 6, 7, "
     "8] is not finite"),
    ({"commanded": np.zeros(3)}, "commanded", f"segment 4: commanded_velocity has 3 values, the robot {N} cables"),
    ({"length": np.r_[np.full(N - 1, 1.5), -1.0]}, "length", f"segment 4: length of cable(s) [{N}] is not positive"),
])
def test_segment_error_fields_and_the_stream_message(changes: dict[str, object], field: str, message: str) -> None:
    seg = _segment(**changes)
    with pytest.raises(SegmentError) as err:
        seg.check(N)
    assert (err.value.sequence, err.value.field) == (4, field)
    assert str(err.value) == f"segment 4: {err.value.named} {err.value.problem}"
    mon = StreamMonitor(N, Plausibility.of_robot(CASE.robot))
    assert mon.validate(seg) == message


def test_bounds_error_names_its_phrase() -> None:
    seg = _segment().with_bounds(2.0, 0.0)
    with pytest.raises(SegmentError) as err:
        seg.check(N)
    assert err.value.field == "length_error" and err.value.named == "length - length_error"
    assert str(err.value).startswith("segment 4: length - length_error of cable(s)")


def test_joint_input_error_fields() -> None:
    with pytest.raises(ji.JointInputError) as err:
        ji.JointInputSettings.create(["a", "b"], 0.01, length_scale=[1.0, 2.0, 3.0])
    assert err.value.setting == "length_scale" and err.value.reason.startswith("3 values for 2 joints")
    assert str(err.value) == f"length_scale: {err.value.reason}"
    with pytest.raises(ji.JointInputError) as err:
        ji.JointInputSettings.create(["a"], 0.01, time_constant_range=(0.02, 0.03))
    assert err.value.setting == "time_constant_min/max"


def test_plan_error_fields() -> None:
    e = PlanError("starts at 1 s, in the past", "plan 3")
    assert (e.plan, e.reason, str(e)) == ("plan 3", "starts at 1 s, in the past", "plan 3: starts at 1 s, in the past")
    assert str(PlanError("no name")) == "no name"


def test_params_error_fields(tmp_path: Path) -> None:
    f = tmp_path / "robot.yaml"
    f.write_text("robot: {name: x}\nextra: 1\n")
    with pytest.raises(params.ParamsError) as err:
        params.load_robot(f)
    assert err.value.file == str(f) and err.value.key and err.value.reason
    assert str(err.value) == f"{f}: key '{err.value.key}': {err.value.reason}"
