"""A forecast from a live state continues winch_sim's controller exactly, and its widened change
enclosures hold the live certifier's (issue 21 item 4: "in simulation the live run then must
find the same changes inside the forecast's enclosures"), without ROS processes.

Both paths run in this process on the live suite's scenario (test/test_forecast_live.py): winch_sim's
(its controller from the case, :class:`~cdpr_monitor.nodes.plan_follower.PlanFollower` itself
taking the plan messages, on a stand-in node that keeps what it would publish) and
trajectory_checker's (the WinchState and CableState of the segment ending at the plan's start,
through their ROS serialization, :func:`~cdpr_monitor.nodes.plan_forecast._live_state`, the
forecast's controller :func:`~cdpr_monitor.forecast.winch_controller`).  The certifier's tracker
(:func:`cdpr_monitor.runner.build`) certifies winch_sim's segments from the run's start.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from test_plan_msgs import _msg, _point

from cdpr_monitor import forecast, runner
from cdpr_monitor.forecast_warning import widen
from cdpr_monitor.kinematics import quaternion_from_rotation, rotation_from_rpy
from cdpr_monitor.nodes import messages
from cdpr_monitor.nodes.plan_follower import PlanFollower
from cdpr_monitor.nodes.plan_forecast import _live_state, update_time
from cdpr_monitor.nodes.plan_msgs import plan_from_msg, trajectory_from_msg
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import TrackerSettings, change_width_bound
from cdpr_monitor.winch import WinchSegment
from cdpr_msgs.msg import CableState, WinchState

REPO = Path(__file__).resolve().parents[2]
HOME = (1.0, 0.0, 2.0)  # the paper case's start pose
TOTAL = 800  # segments: winch_sim's duration 0.8 s


class _Stub:
    """What PlanFollower uses of a node, a publisher, a subscription, a logger and a clock."""

    topic_name = "/planned_trajectory"

    def __init__(self) -> None:
        self.published: list[Any] = []

    def create_publisher(self, *args: Any, **kwargs: Any) -> _Stub:
        return self

    def create_subscription(self, *args: Any, **kwargs: Any) -> _Stub:
        return self

    def publish(self, msg: Any) -> None:
        self.published.append(msg)

    def get_fully_qualified_name(self) -> str:
        return "/winch_sim"

    def get_logger(self) -> _Stub:
        return self

    def info(self, text: str) -> None:
        pass

    warning = error = info

    def get_clock(self) -> _Stub:
        return self

    def now(self) -> _Stub:
        return self

    def to_msg(self) -> Any:
        from builtin_interfaces.msg import Time

        return Time()


def _pick_and_place() -> Any:
    times = (0.0, 0.25, 0.35, 0.6)
    xyz = (HOME, (0.8, 0.15, 2.15), (0.8, 0.15, 2.15), (0.6, 0.3, 2.05))
    quats = [tuple(float(v) for v in quaternion_from_rotation(rotation_from_rpy(np.array([0.0, 0.0, yaw]))))
             for yaw in (0.0, 0.0, 0.0, 0.05)]
    return _msg([_point(t, p, q) for t, p, q in zip(times, xyz, quats)])  # type: ignore[arg-type]


def _replacement(plan1: Any, at: float) -> Any:
    """A plan stamped ``at`` (s) continuing plan 1's desired pose there (the live test's plan 2)."""
    p, r = trajectory_from_msg(plan1).pose(at)
    q = tuple(float(v) for v in quaternion_from_rotation(r))
    return _msg([_point(0.0, tuple(float(v) for v in p), q),  # type: ignore[arg-type]
                 _point(0.4, (0.9, 0.05, 2.05))], stamp=at)


def _winch_sim(case: Any, plans: dict[int, Any]) -> tuple[list[WinchSegment], list[dict[str, str]]]:
    """winch_sim's segments of a 0.8 s run (its controller, runner.build, following plans with
    PlanFollower) and its accepted replies; ``plans``: the plan message taken before segment k."""
    setup = runner.build(case)
    ctl = setup.controller
    node = _Stub()
    segments: list[WinchSegment] = []
    follower = PlanFollower(node, ctl, setup.model, case.robot, setup.trajectory.pose(0.0), lambda: len(segments),
                            ctl.segment_start(TOTAL), "platform", 0.001, 0.01)
    for k in range(TOTAL):
        if k in plans:
            follower._on_plan(plans[k])
        segments.append(ctl.next_segment())
    replies = [{kv.key: kv.value for kv in s.values} for s in node.published if hasattr(s, "values")]
    return segments, [r for r in replies if r.get("event") == "accepted"]


def _roundtrip(seg: WinchSegment, inner_per_outer: int) -> WinchState:
    """winch_sim's WinchState of ``seg`` (its serialization, nodes/cdr.WinchCdr) as
    trajectory_checker receives it."""
    from cdpr_monitor.nodes.cdr import WinchCdr

    names = [f"winch_{i + 1}" for i in range(seg.length.size)]
    return deserialize_message(WinchCdr(inner_per_outer, names).messages(seg)[0], WinchState)


def _cable_state(rep: Any, model: Any) -> CableState:
    """The certifier's CableState of a report (nodes/cdr.cable_state_msg), through CDR."""
    from cdpr_monitor.nodes.cdr import cable_state_msg

    return deserialize_message(serialize_message(cable_state_msg(rep, model)), CableState)


@pytest.mark.parametrize("at", [0.3, 0.305, None])
def test_the_forecast_from_a_live_state_continues_winch_sims_segments_and_holds_the_live_enclosures(
        at: float | None) -> None:
    """Plan 1 (the pick-and-place) from the start, plan 2 stamped ``at`` s (0.3: an outer-loop
    update; 0.305: within an outer period, where the command of the update before is carried on;
    None: stamp 0, from winch_sim's next outer-loop update after it arrives at 0.195 s: 0.2 s):
    the forecast of plan 2 from the certified state at the end of the segment ending at ``at``
    generates winch_sim's segments from there bit for bit (sequence, start, duration, lengths,
    velocities, commands, time constant), and every certified live change after ``at`` (the
    certifier's tracker on winch_sim's segments from 0 s) has the forecast's configurations and
    lies inside the forecast's enclosure widened by the tracker's bound on a change's width
    (trajectory_checker's default), being no wider than that."""
    case = load_case(REPO / "params" / "paper_case.yaml")
    plan1 = _pick_and_place()
    plan2 = _replacement(plan1, 0.2 if at is None else at)
    if at is None:
        plan2.header.stamp.sec, plan2.header.stamp.nanosec = 0, 0
    segments, accepted = _winch_sim(case, {0: plan1, 195 if at is None else 100: plan2})
    assert [r["plan"] for r in accepted] == ["1", "2"], accepted
    start_s = float(accepted[1]["start_s"])
    assert start_s == (0.2 if at is None else at), accepted
    k0 = round(start_s / case.controller.inner_period)  # the first segment of plan 2's forecast

    # the certifier: its tracker on winch_sim's segments from the run's start
    setup = runner.build(case)
    reports = [setup.tracker.process(seg) for seg in segments]
    before = reports[k0 - 1]
    assert before.verdict is not None and abs(before.t_end - start_s) < 1e-12

    # trajectory_checker: the state at the end of segment k0 - 1, as heard
    plan = plan_from_msg(plan2, "platform")
    exact = update_time(start_s, case.controller.inner_period) if plan.start is None else plan.start
    assert (plan.start is None) == (at is None)
    n = int(case.controller.inner_per_outer)
    state = _live_state(_roundtrip(segments[k0 - 1], n), _cable_state(before, setup.model), exact)
    assert state.sequence == k0
    ctl = forecast.winch_controller(setup.model, case.controller, plan.trajectory, state)
    for seg in segments[k0:]:
        mine = ctl.next_segment()
        assert (mine.sequence, mine.start, mine.duration, mine.time_constant) == (
            seg.sequence, seg.start, seg.duration, seg.time_constant)
        assert mine.packed.tobytes() == seg.packed.tobytes(), seg.sequence
    # and through the WinchState message, as the certifier receives it
    assert messages.segment_from_msg(_roundtrip(segments[k0], n)).packed.tobytes() == segments[k0].packed.tobytes()

    settings = TrackerSettings.from_params(case.tracker)
    f = forecast.check_trajectory(setup.model, case.controller, settings, plan.trajectory, state,
                                  (TOTAL - k0) * case.controller.inner_period)
    width = change_width_bound(settings, case.controller.inner_period, f.checked)  # live_enclosure_width 0
    assert f.verdict.outcome == forecast.Outcome.CERTIFIED, f.verdict
    assert f.start_time == segments[k0].start and f.checked == segments[-1].end
    live = [e for r in reports[k0:] for e in r.events]
    assert len(live) == len(f.changes) >= 1
    for got, c in zip(live, f.changes):
        want = c.event
        assert (got.before, got.after, got.cause, got.cable) == (want.before, want.after, want.cause, want.cable)
        assert got.certified and want.certified, (got, want)
        assert got.t_upper - got.t_lower <= width, got
        lo, hi = widen(want.t_lower, want.t_upper, width)
        assert lo <= got.t_lower and got.t_upper <= hi, (got, want)


def test_the_change_width_bound_holds_the_trackers_brackets_and_widen_rounds_outward() -> None:
    """tracker.change_width_bound (epsilon 1e-9 s: the failed step plus the bracket's end moved by
    1, 2, 4, ... 65536 epsilon, 1.31072e-4 s) is at least the width of every certified change of the
    pick-and-place case (brackets up to 6.6e-5 s wide, after 2**16 epsilon moves); widen() encloses
    the exact widened interval."""
    from fractions import Fraction

    case = load_case(REPO / "params" / "case_pick_place.yaml")
    settings = TrackerSettings.from_params(case.tracker)
    period = float(case.controller.inner_period)
    width = change_width_bound(settings, period, 10.0)
    assert settings.epsilon == 1e-9 and 1.31072e-4 < width < 1.3108e-4
    result = runner.run_case(case, float(case.trajectory.duration))
    certified = [e for e in result.events if e.certified]
    assert certified and max(e.t_upper - e.t_lower for e in certified) > 6e-5
    assert all(e.t_upper - e.t_lower <= width for e in certified)
    for lo, hi, w in ((0.33528389388254864, 0.33528491748005446, width), (0.1, 0.3, 1e-5), (1.0, 1.0, 0.0)):
        a, b = widen(lo, hi, w)
        assert Fraction(a) <= Fraction(lo) - Fraction(w) and Fraction(hi) + Fraction(w) <= Fraction(b)
    assert widen(0.25, 0.5, 0.0) == (0.25, 0.5)
    with pytest.raises(ValueError, match="must be >= 0"):
        widen(0.0, 1.0, -1e-9)
