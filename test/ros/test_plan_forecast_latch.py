"""trajectory_checker's plan matching when a planner's latch loses a plan: winch_sim accepted plan
1, but this node heard only plan 2's message (a planner publishing with depth 1 replaced plan 1
before it was read).  Plan 1 must then get a NOT_FORECAST message that says so, not stay silent.
In one process, without DDS: the forecaster's node is a stand-in that keeps what is published."""

from __future__ import annotations

import logging
from types import SimpleNamespace
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from test_plan_msgs import _msg, _point

from cdpr_monitor.nodes.plan_forecast import PlanForecaster
from cdpr_msgs.msg import Forecast

pytestmark = pytest.mark.ros


class _Publisher:
    def __init__(self) -> None:
        self.sent: list[Any] = []

    def publish(self, msg: Any) -> None:
        self.sent.append(msg)


class _Node:
    """What PlanForecaster uses of an rclpy node."""

    def __init__(self) -> None:
        self.publisher = _Publisher()
        self.logger = logging.getLogger("test_plan_forecast_latch")

    def create_publisher(self, *_args: Any, **_kwargs: Any) -> _Publisher:
        return self.publisher

    def create_subscription(self, *_args: Any, **_kwargs: Any) -> None:
        return None

    def get_logger(self) -> logging.Logger:
        return self.logger


def _accepted(plan: int, stamp: float, points: int, start: float, end: float) -> DiagnosticStatus:
    status = DiagnosticStatus()
    values = {"event": "accepted", "plan": str(plan), "stamp_s": f"{stamp:.9f}", "points": str(points),
              "start_s": repr(start), "end_s": repr(end)}
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    return status


def test_an_accepted_plan_whose_message_was_lost_is_reported_not_forecast() -> None:
    node = _Node()
    forecaster = PlanForecaster(node, SimpleNamespace(n_cables=8), None, None, "platform", 0.01, 0.01)
    try:
        forecaster.on_status(_accepted(1, 0.0, 4, 0.0, 0.6))  # plan 1's message never arrives
        assert node.publisher.sent == []  # not yet: its message may still come
        plan2 = _msg([_point(0.3, (1.0, 0.0, 2.0)), _point(0.5, (1.0, 0.1, 2.0))], stamp=0.3)
        forecaster.on_plan(plan2)
        forecaster.on_status(_accepted(2, 0.3, 2, 0.3, 0.8))
        lost = [f for f in node.publisher.sent if f.plan == 1]
        assert [f.kind for f in lost] == [Forecast.NOT_FORECAST], [(f.plan, f.kind) for f in node.publisher.sent]
        assert (lost[0].plan_start, lost[0].plan_end) == (0.0, 0.6)
        assert "never heard" in lost[0].reason and "plan 2 came after it" in lost[0].reason, lost[0].reason
        # plan 2 itself waits for the certified state at 0.3 s: nothing published for it yet
        assert all(f.plan != 2 for f in node.publisher.sent)
    finally:
        forecaster.stop()
