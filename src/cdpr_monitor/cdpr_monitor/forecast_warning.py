"""Warnings ahead of time: the FORECAST slack alarms of a plan's forecast, and their withdrawal.

The live suite forecasts every plan winch_sim accepts (:mod:`cdpr_monitor.nodes.plan_forecast`,
in trajectory_checker) and the certifier turns each forecast into one warning per cable that the
forecast says goes slack (:mod:`cdpr_monitor.nodes.forecast_alarms`).  This module is the rule,
without ROS:

* :func:`to_simulated_time`: a forecast change's enclosure (plan time, s) shifted to simulated
  time by the plan's start, rounded outward (so it still encloses the event time);
* :func:`widen`: an enclosure widened by a width each way, rounded outward (a forecast from a
  live state holds the live certifier's enclosures of its changes no wider than that width);
* :func:`slack_warnings`: the warnings of a forecast's changes at the certifier's simulated time
  ``now`` (each change a :class:`cdpr_monitor.records.Change`, the record of a
  ``cdpr_msgs/ConfigurationChange``): one per cable of each change's ``became_slack`` (the
  message's ``cables_slack``); WARN, ERROR when fewer than 6 cables stay taut or no
  quasi-static configuration follows (as the live CABLE_BECAME_SLACK); the lead time
  ``t_lower - now`` (s); a change whose enclosure is wholly past (``t_upper <= now``) gets
  none (the live alarms have said it), one whose enclosure has begun gets a negative lead time;
  the text says when the change or the forecast's verdict is not certified;
* :class:`RaisedWarnings`: the warnings raised per plan, so that a withdrawn forecast (a plan
  replaced from a time on) names the warnings it withdraws.

Cables are one-based here (the messages' convention); times in s.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import NamedTuple

from .records import Change
from .verdict import Cause

__all__ = [
    "ERROR",
    "FULL_SET",
    "INFO",
    "WARN",
    "RaisedWarnings",
    "SlackWarning",
    "slack_warnings",
    "to_simulated_time",
    "widen",
]

INFO, WARN, ERROR = 0, 1, 2  # SlackAlarm severities
FULL_SET = 6  # fewer taut cables: the pose is not fully controlled (section II-E)


class SlackWarning(NamedTuple):
    """One FORECAST alarm: ``cable`` (one-based) will leave the taut set in ``[t_lower,
    t_upper]`` (s, simulated time); ``lead_time`` = ``t_lower - now`` (s); ``certified``: the
    change's flag; ``severity`` WARN / ERROR; ``message`` the alarm's text."""

    cable: int
    t_lower: float
    t_upper: float
    lead_time: float
    certified: bool
    severity: int
    message: str


def to_simulated_time(start: float, t_lower: float, t_upper: float) -> tuple[float, float]:
    """``[start + t_lower, start + t_upper]`` (s) rounded outward (one ulp each way when the sum
    is not exact; ``start`` 0 changes nothing)."""
    if start == 0.0:
        return float(t_lower), float(t_upper)
    lo, hi = start + t_lower, start + t_upper
    return math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)


def widen(t_lower: float, t_upper: float, width: float) -> tuple[float, float]:
    """``[t_lower - width, t_upper + width]`` (s) rounded outward (one ulp each way; ``width``
    0 changes nothing).  If ``[t_lower, t_upper]`` holds an event time t* and another enclosure
    of t* is no wider than ``width``, that one lies inside the result: its lower end is >= t* -
    width >= t_lower - width, its upper end <= t* + width <= t_upper + width (the forecast from a
    live state and the live certifier's enclosure of the same change: docs/forecast.md)."""
    if not width >= 0.0:
        raise ValueError(f"widening {width!r} s: must be >= 0")
    if width == 0.0:
        return float(t_lower), float(t_upper)
    return math.nextafter(t_lower - width, -math.inf), math.nextafter(t_upper + width, math.inf)


def _time(t: float) -> str:
    return f"{t:.9f}".rstrip("0").rstrip(".")


def slack_warnings(changes: Iterable[Change], now: float, plan: int, outcome: str,
                   reason: str = "") -> list[SlackWarning]:
    """The FORECAST warnings of the changes of plan ``plan``'s forecast (overall verdict name
    ``outcome``, e.g. ``CERTIFIED``, and ``reason`` when not) at simulated time ``now`` (s), in
    the changes' order, then by cable (see the module docstring); a change's enclosure is in
    simulated time (s), cables one-based."""
    out: list[SlackWarning] = []
    verdict = "" if outcome == "CERTIFIED" else f"; the forecast is {outcome}" + (f": {reason}" if reason else "")
    for c in changes:
        if not c.became_slack or c.t_upper <= now:
            continue
        stay = len(c.taut_after) if c.after else len(c.taut_before) - len(c.became_slack)
        qse = c.cause == Cause.QUASI_STATIC_END
        severity = ERROR if stay < FULL_SET or qse else WARN
        left = (f"{stay} cables stay taut" if c.after else
                "no quasi-static configuration follows" if qse else "successor not established")
        lead = c.t_lower - now
        when = (f"in {lead:.6g} s" if lead > 0.0 else f"late: the enclosure began {-lead:.6g} s ago")
        span = (f"[{_time(c.t_lower)}, {_time(c.t_upper)}] s "
                f"({'certified' if c.certified else 'NOT certified' + (': ' + c.reason if c.reason else '')})")
        for cable in c.became_slack:
            out.append(SlackWarning(
                int(cable), c.t_lower, c.t_upper, lead, bool(c.certified), severity,
                f"forecast (plan {plan}): cable {cable} goes slack {when}, {span}: {c.before} -> {c.after or '?'}; "
                f"{left}{verdict}"))
    return out


class RaisedWarnings:
    """The warnings raised so far, per plan (for withdrawals)."""

    def __init__(self) -> None:
        self._by_plan: dict[int, list[SlackWarning]] = {}

    def add(self, plan: int, warnings: Sequence[SlackWarning]) -> None:
        """Record the warnings raised for ``plan``."""
        self._by_plan.setdefault(plan, []).extend(warnings)

    def withdraw(self, plan: int, t_from: float) -> list[SlackWarning]:
        """Forget and return the warnings of ``plan`` whose enclosure begins at or after
        ``t_from`` (s): those a replacement of the plan there withdraws."""
        kept = self._by_plan.get(plan, [])
        gone = [w for w in kept if w.t_lower >= t_from]
        self._by_plan[plan] = [w for w in kept if w.t_lower < t_from]
        return gone
