"""The live suite's forecast (issue 21, item 4): winch_sim following plans (``trajectory_source
topic``), the certifier and trajectory_checker (the forecaster), each in its own process; a
planner here sends a plan, trajectory_checker forecasts it when winch_sim accepts it and
publishes the forecast on ``forecast``, the certifier raises FORECAST alarms for the cables the
forecast says go slack, and the live run then finds the same changes inside the forecast's
enclosures.

Nothing depends on how fast a process starts or is discovered: the plans are answered before
the certifier starts (so plan 1 starts at the run's start, 0 s, and is forecast from winch_sim's
initial state before any segment); winch_sim runs at a real-time factor of 0.001 (one segment a
second: the plan's first change is 270 s of wall time away) until the FORECAST alarms have
arrived, and then at full speed under flow control (``rate`` set to 0 live).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from test_plan_msgs import _msg, _point
from test_plan_nodes import ERROR, HOME, TIMEOUT, Planner, _level, _start_winch

from cdpr_monitor.kinematics import quaternion_from_rotation, rotation_from_rpy
from cdpr_monitor.nodes.forecast_alarms import TOPIC_FORECAST, forecast_qos
from cdpr_msgs.msg import ConfigurationChange, Forecast, SlackAlarm
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros


class ForecastListener(Node):
    """Keeps every message on ``forecast`` (TRANSIENT_LOCAL, as the certifier subscribes)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_forecast_listener", **kwargs)
        self.forecasts: list[Forecast] = []
        self.create_subscription(Forecast, TOPIC_FORECAST, self.forecasts.append, forecast_qos())
        self.params = self.create_client(SetParameters, "/winch_sim/set_parameters")

    def set_rate(self, rate: float) -> None:
        wait_for(lambda: self.params.service_is_ready(), TIMEOUT, "winch_sim's set_parameters service")
        req = SetParameters.Request()
        req.parameters = [Parameter(name="rate", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                                      double_value=rate))]
        future = self.params.call_async(req)
        wait_for(future.done, TIMEOUT, "winch_sim's reply to rate")
        assert future.result().results[0].successful, future.result()


def _pick_and_place() -> Any:
    """docs/forecast.md's pick-and-place plan (up and across, a hold, down with a yaw) from the
    paper case's start pose, as a planner's message: 4 certified changes in 0.6 s."""
    times = (0.0, 0.25, 0.35, 0.6)
    xyz = (HOME, (0.8, 0.15, 2.15), (0.8, 0.15, 2.15), (0.6, 0.3, 2.05))
    quats = [tuple(float(v) for v in quaternion_from_rotation(rotation_from_rpy(np.array([0.0, 0.0, yaw]))))
             for yaw in (0.0, 0.0, 0.0, 0.05)]
    return _msg([_point(t, p, q) for t, p, q in zip(times, xyz, quats)])  # type: ignore[arg-type]


def _pairs(changes: list[ConfigurationChange]) -> list[tuple[str, str]]:
    return [(c.configuration_before, c.configuration_after) for c in changes]


@pytest.mark.slow
def test_forecast_alarms_come_first_and_the_live_changes_lie_in_the_forecast(suite: Suite, tmp_path: Path,
                                                                             venv_dir: Path) -> None:
    """Plan 1 (the pick-and-place, stamp 0) is accepted from 0 s; plan 2, stamped 0.3 s, jumps 2
    cm and is refused (it must not be forecast nor raise FORECAST alarms).  The forecast of plan 1
    (from winch_sim's initial state) is CERTIFIED with its changes; the certifier raises one
    FORECAST alarm per cable going slack, each with the forecast enclosure and a positive lead
    time, before the live run's first CABLE_BECAME_SLACK; the live run's changes are the
    forecast's, in the same order, each certified live enclosure inside the forecast's."""
    from helpers.procs import Proc

    planner = suite.add(Planner)
    listener = suite.add(Listener)
    fl = suite.add(ForecastListener)
    suite.start()
    sim = _start_winch(venv_dir, tmp_path, "duration:=0.6", "rate:=0.001")
    checker: Any = None
    cert: Any = None
    try:
        # the forecaster hears the plans as winch_sim does (a planner latches only its last plan)
        checker = Proc(venv_dir, tmp_path / "trajectory_checker.log", "trajectory_checker")
        wait_for(lambda: bool(planner.events("holding")), TIMEOUT, "winch_sim holding")
        wait_for(lambda: planner.pub.get_subscription_count() >= 2, TIMEOUT, "winch_sim and trajectory_checker "
                 "subscribed to planned_trajectory")
        reply = planner.send(_pick_and_place())
        assert reply.message.startswith("plan 1 accepted: 4 points, from 0 s to 0.6 s"), reply.message
        # plan 2 only once plan 1 is forecast: the planner latches one plan (depth 1), so a plan 2
        # sent at once can replace plan 1 in its history before trajectory_checker has read it
        wait_for(lambda: any(f.kind == Forecast.FORECAST for f in fl.forecasts) or "Traceback" in checker.text(),
                 TIMEOUT, "plan 1's forecast")
        jumped = _msg([_point(0.0, (1.0, 0.02, 2.0)), _point(0.3, (1.0, 0.1, 2.0))], stamp=0.3)
        reply = planner.send(jumped)
        assert _level(reply) == ERROR, reply.message
        assert "plan 2 refused" in reply.message, reply.message

        assert fl.forecasts, checker.text()
        forecast = next(f for f in fl.forecasts if f.kind == Forecast.FORECAST)
        assert (forecast.plan, forecast.plan_start, forecast.enclosure_widening) == (1, 0.0, 0.0)
        assert forecast.outcome_name == "CERTIFIED", (forecast.outcome_name, forecast.reason)
        assert forecast.initial_configuration == "345678"
        assert abs(forecast.checked_until - 0.6) < 1e-9
        assert "winch_sim's initial state" in forecast.start and "assumed to start from the current pose" \
            in forecast.start, forecast.start
        predicted = list(forecast.changes)
        assert len(predicted) == 4 and all(c.certified for c in predicted)
        slack = [(c, cable) for c in predicted for cable in c.cables_slack]
        assert slack

        cert = Proc(venv_dir, tmp_path / "certifier.log", "certifier")

        def forecast_alarms() -> list[SlackAlarm]:
            return [a for a in listener.alarms if a.kind == SlackAlarm.FORECAST]

        wait_for(lambda: len(forecast_alarms()) >= len(slack), TIMEOUT, "the FORECAST alarms")
        fl.set_rate(0.0)  # now at full speed, under flow control
        assert sim.wait(TIMEOUT) == 0, sim.text()
        wait_for(lambda: len(listener.states) >= 600, TIMEOUT, "600 CableStates")
        wait_for(lambda: len(_pairs(listener.changes)) >= len(predicted), TIMEOUT, "the live changes")
    finally:
        for p_ in (sim, cert, checker):
            if p_ is not None:
                p_.kill()
    logs = sim.text() + (cert.text() if cert else "") + (checker.text() if checker else "")
    assert "Traceback" not in logs
    # plan 2 (refused) was never forecast
    assert [f.plan for f in fl.forecasts] == [1], [(f.plan, f.kind) for f in fl.forecasts]

    alarms = forecast_alarms()
    assert len(alarms) == len(slack)
    for a, (c, cable) in zip(alarms, slack):
        assert list(a.cables) == [cable]
        assert (a.t_lower, a.t_upper, a.certified) == (c.t_lower, c.t_upper, True)
        assert 0.0 < a.lead_time <= a.t_lower, (a.lead_time, a.message)
        assert a.severity == (SlackAlarm.ERROR if len(c.taut_after) < 6 else SlackAlarm.WARN)
        assert a.message.startswith(f"forecast (plan 1): cable {cable} goes slack in "), a.message
        assert "plan 2" not in a.message
    # the FORECAST alarms came before the live run's first slack alarm
    kinds = [a.kind for a in listener.alarms]
    assert SlackAlarm.CABLE_BECAME_SLACK in kinds
    last_forecast = max(i for i, k in enumerate(kinds) if k == SlackAlarm.FORECAST)
    assert last_forecast < kinds.index(SlackAlarm.CABLE_BECAME_SLACK)

    # the live changes are the forecast's, each certified one inside the forecast's enclosure
    live = [c for c in listener.changes if c.t_upper <= forecast.checked_until]
    assert _pairs(live) == _pairs(predicted), (_pairs(live), _pairs(predicted))
    for got, want in zip(live, predicted):
        assert (list(got.cables_taut), list(got.cables_slack)) == (list(want.cables_taut), list(want.cables_slack))
        if got.certified:
            assert want.t_lower <= got.t_lower and got.t_upper <= want.t_upper, (got, want)
    assert all(c.certified for c in live)


@pytest.mark.slow
def test_a_replaced_plan_withdraws_its_forecast_and_the_new_one_is_forecast_from_the_live_state(
        suite: Suite, tmp_path: Path, venv_dir: Path) -> None:
    """Plan 1 (the pick-and-place) is forecast and warned as above; plan 2, stamped 0.3 s,
    continues plan 1's desired pose there and goes elsewhere: winch_sim accepts it, so
    trajectory_checker withdraws plan 1's forecast from 0.3 s (the certifier's INFO FORECAST
    alarm names the cables of the warnings it withdraws: those of plan 1's changes after 0.3 s)
    and forecasts plan 2 from the certified state at the end of the segment ending at 0.3 s; the
    live changes after 0.3 s are plan 2's forecast's (same configurations), each certified live
    enclosure inside the forecast's: from a live state the forecast continues winch_sim's controller
    (its segments bit for bit, test_forecast_continuation.py) with a tracker that starts afresh there,
    so its certified enclosure and the live one hold the same event time, and widened by the
    tracker's bound on the width of a change's enclosure (live_enclosure_width 0) it holds the live
    one, no wider than that (docs/forecast.md)."""
    from cdpr_monitor.nodes.plan_msgs import trajectory_from_msg
    from helpers.procs import Proc

    planner = suite.add(Planner)
    listener = suite.add(Listener)
    fl = suite.add(ForecastListener)
    suite.start()
    sim = _start_winch(venv_dir, tmp_path, "duration:=0.8", "rate:=0.001")
    checker: Any = None
    cert: Any = None
    try:
        checker = Proc(venv_dir, tmp_path / "trajectory_checker.log", "trajectory_checker")
        wait_for(lambda: bool(planner.events("holding")), TIMEOUT, "winch_sim holding")
        wait_for(lambda: planner.pub.get_subscription_count() >= 2, TIMEOUT, "winch_sim and trajectory_checker "
                 "subscribed to planned_trajectory")
        plan1 = _pick_and_place()
        assert "plan 1 accepted" in planner.send(plan1).message
        wait_for(lambda: any(f.kind == Forecast.FORECAST for f in fl.forecasts), TIMEOUT, "plan 1's forecast")
        first = fl.forecasts[0]
        cert = Proc(venv_dir, tmp_path / "certifier.log", "certifier")
        n_slack = sum(len(c.cables_slack) for c in first.changes)
        wait_for(lambda: sum(a.kind == SlackAlarm.FORECAST for a in listener.alarms) >= n_slack, TIMEOUT,
                 "plan 1's FORECAST alarms")

        p, r = trajectory_from_msg(plan1).pose(0.3)
        q = tuple(float(v) for v in quaternion_from_rotation(r))
        plan2 = _msg([_point(0.0, tuple(float(v) for v in p), q),  # type: ignore[arg-type]
                      _point(0.4, (0.9, 0.05, 2.05))], stamp=0.3)
        reply = planner.send(plan2)
        assert "plan 2 accepted" in reply.message and "takes over from plan 1" in reply.message, reply.message
        wait_for(lambda: any(f.kind == Forecast.WITHDRAWN for f in fl.forecasts), TIMEOUT, "plan 1's withdrawal")
        withdrawn = next(f for f in fl.forecasts if f.kind == Forecast.WITHDRAWN)
        assert (withdrawn.plan, withdrawn.withdrawn_from) == (1, 0.3)
        gone = sorted({cable for c in first.changes if c.t_lower >= 0.3 for cable in c.cables_slack})

        def info() -> list[SlackAlarm]:
            return [a for a in listener.alarms if a.kind == SlackAlarm.FORECAST and a.severity == SlackAlarm.INFO]

        wait_for(lambda: bool(info()), TIMEOUT, "the certifier's withdrawal alarm")
        assert list(info()[0].cables) == gone and "forecast of plan 1 withdrawn from 0.3 s" in info()[0].message

        fl.set_rate(0.02)  # the certifier reaches 0.3 s in about 15 s of wall time
        wait_for(lambda: any(f.plan == 2 and f.kind != Forecast.WITHDRAWN for f in fl.forecasts), TIMEOUT,
                 "plan 2's forecast")
        fl.set_rate(0.0)
        assert sim.wait(TIMEOUT) == 0, sim.text()
        wait_for(lambda: len(listener.states) >= 800, TIMEOUT, "800 CableStates")
    finally:
        for p_ in (sim, cert, checker):
            if p_ is not None:
                p_.kill()
    assert "Traceback" not in sim.text() + cert.text() + checker.text()
    second = next(f for f in fl.forecasts if f.plan == 2)
    assert second.kind == Forecast.FORECAST, (second.kind, second.reason)
    assert second.plan_start == 0.3 and "the certified state at the end of segment 299" in second.start, second.start
    live = [c for c in listener.changes if c.t_lower >= 0.3 and c.t_upper <= second.checked_until]
    predicted = list(second.changes)
    assert _pairs(live) == _pairs(predicted), (_pairs(live), _pairs(predicted))
    # the forecast continues winch_sim's controller on the same data, so both enclose the same event time;
    # widened by live_enclosure_width (0: the tracker's bound, 1.31e-4 s) the forecast's enclosure holds
    # every certified live one no wider than that (docs/forecast.md, "From a live state")
    assert 1.3e-4 < second.enclosure_widening < 1.4e-4 and first.enclosure_widening == 0.0
    assert all(c.certified for c in live) and all(c.certified for c in predicted)
    for got, want in zip(live, predicted):
        assert got.t_upper - got.t_lower <= second.enclosure_widening, got
        assert want.t_lower <= got.t_lower and got.t_upper <= want.t_upper, (got, want)
    # plan 2's warnings: one per cable its forecast says goes slack
    plan2_alarms = [a for a in listener.alarms if a.kind == SlackAlarm.FORECAST and "(plan 2)" in a.message]
    # plan 2's warnings: one per cable its forecast says goes slack, but for changes already past when
    # the certifier heard the forecast (the forecast of a live start is made while the run goes on)
    expected = [[c] for ch in predicted for c in ch.cables_slack]
    got = [list(a.cables) for a in plan2_alarms]
    assert got == expected[len(expected) - len(got):], (got, expected)
    assert all(a.lead_time <= a.t_lower - 0.3 for a in plan2_alarms)
