"""The certifier's FORECAST alarms: the subscription to ``forecast`` (``cdpr_msgs/Forecast``,
published by trajectory_checker when winch_sim accepts a plan) and one ``SlackAlarm`` of kind
FORECAST per cable a forecast says goes slack (:func:`cdpr_monitor.forecast_warning.slack_warnings`),
published on the certifier's ``slack_alarm``.

The forecast is heard in the certifier's executor thread, never in its worker (which certifies
the live segments: the forecast itself runs in trajectory_checker's process); the alarms say
their lead time, measured from the certifier's simulated time (the end of the last segment its
worker processed, read when the forecast arrives).  A WITHDRAWN forecast raises one INFO alarm
naming the cables whose warnings it withdraws; a plan that could not be forecast (NOT_FORECAST)
one INFO alarm saying why (nothing is warned for it).  Forecast changes are not republished on
``configuration_change`` (that topic holds live certificates only): they are on ``forecast``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from cdpr_msgs.msg import Forecast, SlackAlarm

from ..forecast_warning import RaisedWarnings, slack_warnings
from ..records import Change
from . import messages
from .topics import FRAME, latched_qos

__all__ = ["FORECAST_HISTORY", "TOPIC_FORECAST", "ForecastAlarms", "forecast_change", "forecast_qos"]

TOPIC_FORECAST = "forecast"
FORECAST_HISTORY = 100  # forecasts and withdrawals a late subscriber gets


def forecast_qos(depth: int = FORECAST_HISTORY) -> Any:
    """``forecast``: RELIABLE, KEEP_LAST(depth), TRANSIENT_LOCAL."""
    return latched_qos(depth)


def forecast_change(msg: Any) -> Change:
    """The record (:class:`cdpr_monitor.records.Change`) of a forecast's ``cdpr_msgs/ConfigurationChange``."""
    return Change.from_msg(msg)


class ForecastAlarms:
    """Subscribes ``forecast`` on ``node`` and publishes FORECAST alarms with ``publish`` (a
    callable taking a SlackAlarm); ``now()``: the certifier's simulated time (s), None before
    it processed any segment (the forecast's plan start is then taken)."""

    def __init__(self, node: Any, publish: Callable[[SlackAlarm], None], now: Callable[[], float | None]) -> None:
        self.node = node
        self.publish = publish
        self.now = now
        self.raised = RaisedWarnings()
        self.forecasts = 0
        self.sub = node.create_subscription(Forecast, TOPIC_FORECAST, self.on_forecast, forecast_qos())

    def _alarm(self, severity: int, t: float, t_lower: float, t_upper: float, cables: list[int], message: str,
               certified: bool, lead_time: float) -> None:
        msg = SlackAlarm()
        msg.header.stamp = messages.stamp(max(0.0, t))
        msg.header.frame_id = FRAME
        msg.t, msg.t_lower, msg.t_upper = float(t), float(t_lower), float(t_upper)
        msg.cables = cables
        msg.kind = SlackAlarm.FORECAST
        msg.severity = severity
        msg.message = message
        msg.certified = certified
        msg.lead_time = float(lead_time)
        self.publish(msg)

    def on_forecast(self, msg: Forecast) -> None:
        """A forecast: its warnings; a withdrawal: the INFO alarm naming what it withdraws."""
        self.forecasts += 1
        plan = int(msg.plan)
        log = self.node.get_logger()
        if msg.kind == Forecast.WITHDRAWN:
            t = float(msg.withdrawn_from)
            gone = self.raised.withdraw(plan, t)
            cables = sorted({w.cable for w in gone})
            text = (f"forecast of plan {plan} withdrawn from {t:.9g} s: {msg.reason}; "
                    + (f"its warnings for cable(s) {', '.join(map(str, cables))} no longer hold" if gone
                       else "no warning of it withdrawn"))
            self._alarm(SlackAlarm.INFO, t, t, t, cables, text, False, 0.0)
            log.info(text)
            return
        if msg.kind == Forecast.NOT_FORECAST:
            t = float(msg.plan_start)
            text = f"plan {plan} not forecast: {msg.reason}"
            self._alarm(SlackAlarm.INFO, t, t, t, [], text, False, 0.0)
            log.warning(text)
            return
        now = self.now()
        if now is None:
            now = float(msg.plan_start)
        warnings = slack_warnings([forecast_change(c) for c in msg.changes], now, plan, str(msg.outcome_name),
                                  str(msg.reason))
        for w in warnings:
            self._alarm(w.severity, w.t_lower, w.t_lower, w.t_upper, [w.cable], w.message, w.certified, w.lead_time)
        self.raised.add(plan, warnings)
        log.info(f"forecast of plan {plan} ({msg.outcome_name}, {len(msg.changes)} changes to "
                 f"{float(msg.checked_until):.6g} s) heard at {now:.6g} s (simulated): {len(warnings)} FORECAST "
                 "alarm(s)" + (f", first lead time {warnings[0].lead_time:.6g} s" if warnings else ""))
