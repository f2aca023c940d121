"""The FORECAST alarm rule without ROS (cdpr_monitor.forecast_warning): one warning per cable that
a forecast change leaves slack, its severity, lead time, the text for changes and forecasts that
are not certified, late and past changes, withdrawals, and the outward shift to simulated time.
The changes come from a real forecast (the docs' pick-and-place plan), not made up."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from cdpr_monitor.analysis import change_of_event
from cdpr_monitor.forecast import AtRest, check_trajectory
from cdpr_monitor.forecast_warning import (
    ERROR,
    WARN,
    RaisedWarnings,
    slack_warnings,
    to_simulated_time,
)
from cdpr_monitor.kinematics import rotation_from_rpy
from cdpr_monitor.model import Model
from cdpr_monitor.params import load_case
from cdpr_monitor.records import Change
from cdpr_monitor.tracker import TrackerSettings
from cdpr_monitor.waypoints import WaypointTrajectory


@pytest.fixture(scope="module")
def changes() -> list[Change]:
    case = load_case()
    plan = WaypointTrajectory.through(
        np.array([0.0, 0.25, 0.35, 0.6]),
        np.array([[1.0, 0.0, 2.0], [0.8, 0.15, 2.15], [0.8, 0.15, 2.15], [0.6, 0.3, 2.05]]),
        np.stack([rotation_from_rpy(np.array([0.0, 0.0, yaw])) for yaw in (0.0, 0.0, 0.0, 0.05)]))
    model = Model.from_params(case.robot)
    f = check_trajectory(model, case.controller, TrackerSettings.from_params(case.tracker), plan,
                         AtRest(case.initial_state.configuration, case.initial_state.extra_length))
    out = [change_of_event(c.event, model.n_cables) for c in f.changes]
    assert len(out) == 4 and all(c.certified for c in out)
    return out


def test_one_warning_per_cable_going_slack_with_its_lead_time(changes: list[Change]) -> None:
    w = slack_warnings(changes, 0.0, 1, "CERTIFIED")
    expected = [(cable, c) for c in changes for cable in c.became_slack]
    assert [x.cable for x in w] == [cable for cable, _ in expected]
    assert len(w) >= 1
    for x, (cable, c) in zip(w, expected):
        assert (x.t_lower, x.t_upper, x.certified) == (c.t_lower, c.t_upper, True)
        assert x.lead_time == c.t_lower
        assert x.severity == (ERROR if len(c.taut_after) < 6 else WARN)
        assert f"cable {cable} goes slack in " in x.message and f"{c.before} -> {c.after}" in x.message
        assert "NOT certified" not in x.message and "forecast is" not in x.message
    # the first change 345678 -> 235678 leaves cable 4 slack
    assert changes[0].before == "345678" and changes[0].after == "235678" and w[0].cable == 4


def test_past_changes_get_none_begun_ones_a_negative_lead_time(changes: list[Change]) -> None:
    first = changes[0]
    assert not any(x.t_upper == first.t_upper for x in slack_warnings(changes, first.t_upper, 1, "CERTIFIED"))
    mid = 0.5 * (first.t_lower + first.t_upper)
    w = slack_warnings(changes, mid, 1, "CERTIFIED")
    assert w[0].t_lower == first.t_lower and w[0].lead_time < 0.0 and "late: the enclosure began" in w[0].message
    assert slack_warnings(changes, math.inf, 1, "CERTIFIED") == []


def test_not_certified_changes_and_forecasts_say_so(changes: list[Change]) -> None:
    doubtful = [replace(changes[0], certified=False, reason="successor ambiguous: 235678, 234678")]
    w = slack_warnings(doubtful, 0.0, 3, "NOT_CERTIFIED", "segment 12 UNCERTAIN")
    assert not w[0].certified
    assert "NOT certified: successor ambiguous: 235678, 234678" in w[0].message
    assert w[0].message.endswith("; the forecast is NOT_CERTIFIED: segment 12 UNCERTAIN")
    assert "plan 3" in w[0].message


def test_a_change_to_fewer_than_six_or_no_successor_is_an_error(changes: list[Change]) -> None:
    c = changes[0]
    five = replace(c, after="23567", taut_after=(2, 3, 5, 6, 7))
    qse = replace(c, after="", taut_after=(), cause=3)
    w5, wq = slack_warnings([five], 0.0, 1, "CERTIFIED")[0], slack_warnings([qse], 0.0, 1, "CERTIFIED")[0]
    assert w5.severity == ERROR and "5 cables stay taut" in w5.message
    assert wq.severity == ERROR and "no quasi-static configuration follows" in wq.message


def test_withdrawal_names_the_warnings_from_its_time_on(changes: list[Change]) -> None:
    raised = RaisedWarnings()
    w = slack_warnings(changes, 0.0, 1, "CERTIFIED")
    raised.add(1, w)
    cut = w[-1].t_lower
    gone = raised.withdraw(1, cut)
    assert gone == [x for x in w if x.t_lower >= cut] and gone
    assert raised.withdraw(1, 0.0) == [x for x in w if x.t_lower < cut]
    assert raised.withdraw(2, 0.0) == []


def test_shift_to_simulated_time_is_outward() -> None:
    assert to_simulated_time(0.0, 0.1, 0.2) == (0.1, 0.2)
    lo, hi = to_simulated_time(0.3, 0.1, 0.2)
    assert lo < 0.4 and hi > 0.5  # 0.3 + 0.1 and 0.3 + 0.2 round; one ulp outward holds the real sums
    from fractions import Fraction
    assert Fraction(lo) <= Fraction(0.3) + Fraction(0.1) and Fraction(hi) >= Fraction(0.3) + Fraction(0.2)
