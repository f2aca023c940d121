"""The declared start is proved or refused (issue 19, item 1).

A configuration declared at the start (the trajectory file's ``initial_state.configuration``,
the certifier's ``initial_configuration``, :func:`initial_tracker`) is certified at t = 0 by
the tracker's own certification before anything is published in its name; a declared
configuration that does not hold there is refused (naming the failing cable and its certified
margin or tension) and the tracker acquires instead.  No event is ever certified whose
"before" was not itself certified.

The three wrong starts of the issue: the paper's circle declared 145678 (cable 3's margin is
-0.047 m at t = 0), the RoboCrane on a circle of radius 2 m declared 123456 (cable 1's tension
-1.92 N), CoGiRo at rest at the centre declared 345678 (cable 5 at -24.6 N).  The signs of the
margin and tension are checked against the independent 50-digit solver of ``test/oracles``.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import mpmath
import numpy as np
import pytest

from cdpr_monitor import cli, runner
from cdpr_monitor.kinematics import inverse_kinematics, unknowns_from_pose
from cdpr_monitor.model import Model
from cdpr_monitor.params import configuration_label, load_case, load_robot
from cdpr_monitor.tracker import Cause, TrackerSettings, initial_tracker
from cdpr_monitor.verdict import ConfigurationChange, DeclaredStart, Status
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_solve_configuration

PARAMS = Path(__file__).resolve().parents[2] / "params"
DPS = 50

# the paper's 20 s circle: every change (t_lower to 7 decimals, configuration after), as in
# docs/algorithm.md "Results on the paper's case"
PAPER_TABLE = [
    ("0.0934045", "235678"), ("0.0934847", "125678"), ("0.1728052", "235678"), ("0.1872110", "345678"),
    ("4.8591607", "134568"), ("5.1434861", "123456"), ("9.8329787", "123467"), ("10.1341284", "123478"),
    ("14.8583301", "124578"), ("15.1429425", "125678"), ("19.8314604", "235678"),
]


def _copy(tmp_path: Path, names: list[str]) -> None:
    for name in names:
        (tmp_path / name).write_text((PARAMS / name).read_text())


def assert_befores_certified(events: list[ConfigurationChange], declared: DeclaredStart | None) -> None:
    """Every certified change starts from the configuration certified before it: the proved
    declared start, or the configuration after the previous change (a REACQUIRED change has
    no "before")."""
    known = declared.taut if declared is not None and declared.proved else None
    for e in events:
        if e.certified and e.cause != Cause.REACQUIRED:
            assert known is not None and e.before == known, (e, known)
        known = e.after or None


def _paper_declared(tmp_path: Path, configuration: str) -> Path:
    _copy(tmp_path, ["paper_case.yaml", "cogiro.yaml", "controller.yaml", "tracker.yaml"])
    text = (PARAMS / "trajectory_circle.yaml").read_text()
    old = "configuration: [3, 4, 5, 6, 7, 8]"
    assert old in text
    (tmp_path / "trajectory_circle.yaml").write_text(text.replace(old, f"configuration: {configuration}"))
    return tmp_path / "paper_case.yaml"


# -- the three wrong starts ------------------------------------------------------------------------


def test_paper_circle_declared_145678_is_refused(tmp_path: Path) -> None:
    """Cable 3's margin is -0.047 m at t = 0: the start is refused, naming cable 3 and its
    certified margin; the tracker acquires 345678 at t = 0; no change 145678 -> ... at all."""
    case = load_case(_paper_declared(tmp_path, "[1, 4, 5, 6, 7, 8]"))
    res = runner.run_case(case, 0.05, keep=True)
    ds = res.declared_start
    assert ds is not None and not ds.proved and ds.refused and ds.status == Status.UNFEASIBLE
    assert ds.taut == (0, 3, 4, 5, 6, 7) and ds.t == 0.0
    assert ds.cables == (2,)
    lo, hi = ds.bounds[0]
    assert lo <= hi < 0.0 and hi == pytest.approx(-0.047, abs=1e-3)
    assert "cable 3" in ds.reason and "145678" in ds.reason and "margin" in ds.reason
    # the 50-digit oracle: 145678 at the lengths of t = 0 has cable 3's margin inside the bounds
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    seg = res.segments[0]
    sol = mp_solve_configuration(robot, ds.taut, [mpmath.mpf(float(r)) for r in seg.length],
                                 np.array([1.0, 0.0, 2.0]), np.eye(3), dps=DPS)
    assert mpmath.mpf(lo) <= sol.margins[2] <= mpmath.mpf(hi) < 0
    assert res.initial is None  # nothing is published in the declared configuration's name
    assert all(e.before != ds.taut for e in res.events)
    first = res.events[0]
    assert first.cause == Cause.REACQUIRED and first.t_lower == 0.0 and first.after == (2, 3, 4, 5, 6, 7)
    assert "declared configuration 145678 refused" in first.reason
    assert_befores_certified(res.events, ds)
    assert all(r.taut == (2, 3, 4, 5, 6, 7) for r in res.reports)


def test_track_json_says_the_start_was_refused(tmp_path: Path) -> None:
    """``cdpr-monitor track --json`` (the issue's reproducer): no certified 145678 -> 345678,
    the refusal in the output."""
    path = _paper_declared(tmp_path, "[1, 4, 5, 6, 7, 8]")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli.main(["track", "--duration", "0.05", "--params", str(path), "--json"]) == 0
    obj = json.loads(out.getvalue())
    assert not any(e["from"] == "145678" for e in obj["events"]), obj["events"]
    assert obj["initial_configuration"] is None
    start = obj["declared_start"]
    assert start["configuration"] == "145678" and start["proved"] is False and start["cables"] == [3]
    assert "cable 3" in start["reason"]
    assert obj["events"][0]["cause"] == "REACQUIRED" and obj["events"][0]["to"] == "345678"


def _robocrane_circle(tmp_path: Path, radius: float) -> Path:
    _copy(tmp_path, ["robot_robocrane.yaml", "controller.yaml", "tracker.yaml"])
    text = (PARAMS / "case_robocrane_trajectory.yaml").read_text()
    assert "radius: 0.5 " in text
    (tmp_path / "traj.yaml").write_text(text.replace("radius: 0.5 ", f"radius: {radius} "))
    (tmp_path / "case.yaml").write_text(
        "case:\n  name: robocrane_declared\n  robot: robot_robocrane.yaml\n  controller: controller.yaml\n"
        "  trajectory: traj.yaml\n  tracker: tracker.yaml\n")
    return tmp_path / "case.yaml"


def test_robocrane_radius_2_declared_123456_is_refused(tmp_path: Path) -> None:
    """Cable 1's tension is -1.92 N at t = 0: refused, naming cable 1 and its certified tension;
    no certified 123456 -> 23456 (the 5-cable pose is 9.7 cm away: no continuous change)."""
    res = runner.run_case(load_case(_robocrane_circle(tmp_path, 2.0)), 0.05, keep=True)
    ds = res.declared_start
    assert ds is not None and not ds.proved and ds.refused and ds.status == Status.UNFEASIBLE
    assert ds.taut == (0, 1, 2, 3, 4, 5) and ds.cables == (0,)
    lo, hi = ds.bounds[0]
    assert lo <= hi < 0.0 and hi == pytest.approx(-1.92, abs=0.01)
    assert "cable 1" in ds.reason and "tension" in ds.reason
    # the 50-digit oracle: 123456's tension of cable 1 at the lengths of t = 0
    model = Model.from_params(load_robot(tmp_path / "robot_robocrane.yaml"))
    robot = load_robot_yaml(tmp_path / "robot_robocrane.yaml")
    robot["ref"] = [r if r is not None else [float(v) for v in model.reference_points[i]]
                    for i, r in enumerate(model.reference)]
    seg = res.segments[0]
    sol = mp_solve_configuration(robot, ds.taut, [mpmath.mpf(float(r)) for r in seg.length],
                                 np.array([2.0, 0.0, 1.5]), np.eye(3), dps=DPS)
    assert mpmath.mpf(lo) <= sol.tensions[0] <= mpmath.mpf(hi) < 0
    assert res.initial is None
    assert not any(e.certified and e.before == ds.taut for e in res.events), res.events
    assert res.events and res.events[0].cause == Cause.REACQUIRED
    assert "declared configuration 123456 refused" in (res.events[0].reason + res.reports[0].reason)
    assert_befores_certified(res.events, ds)


def _rest_at_centre(model: Model, seq: int) -> WinchSegment:
    """1 ms at rest with the platform at the centre (0, 0, 2), R = I: every cable at its
    inverse-kinematics length."""
    rho = inverse_kinematics(model, np.array([0.0, 0.0, 2.0]), np.eye(3))
    z = np.zeros(model.n_cables)
    return WinchSegment(seq, 1e-3 * seq, 1e-3, 0.005, rho, z, z)


def test_cogiro_at_rest_at_the_centre_declared_345678_is_refused() -> None:
    """Cable 5's tension is -24.6 N: refused (naming cable 5), never a certified QUASI_STATIC_END
    of a configuration that never held."""
    model = Model.from_params(load_robot(PARAMS / "cogiro.yaml"))
    c = (2, 3, 4, 5, 6, 7)
    x0 = unknowns_from_pose(model, np.array([0.0, 0.0, 2.0]), np.eye(3))
    tr = initial_tracker(model, TrackerSettings(), c, x0)
    reports = [tr.process(_rest_at_centre(model, k)) for k in range(5)]
    ds = tr.declared_start
    assert ds is not None and ds.refused and ds.status == Status.UNFEASIBLE and ds.cables == (4,)
    lo, hi = ds.bounds[0]
    assert lo <= hi < 0.0 and hi == pytest.approx(-24.6, abs=0.1)
    assert "cable 5" in ds.reason and "tension" in ds.reason
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    sol = mp_solve_configuration(robot, c, [mpmath.mpf(float(r)) for r in _rest_at_centre(model, 0).length],
                                 np.array([0.0, 0.0, 2.0]), np.eye(3), dps=DPS)
    assert mpmath.mpf(lo) <= sol.tensions[4] <= mpmath.mpf(hi) < 0
    events = [e for r in reports for e in r.events]
    assert not any(e.cause == Cause.QUASI_STATIC_END for e in events), events
    assert not any(e.certified and e.before == c for e in events), events
    assert "declared configuration 345678 refused" in (reports[0].reason + "".join(e.reason for e in events))
    assert_befores_certified(events, ds)


# -- a correct start ------------------------------------------------------------------------------


def test_correct_declared_start_is_proved_and_paper_results_unchanged() -> None:
    """The paper's 345678 is certified FEASIBLE at t = 0 (one certification more, in segment 0);
    the 20 s circle gives the paper's 11 changes, every one certified, from the proved start."""
    res = runner.run_case(load_case(), 20.0)
    ds = res.declared_start
    assert ds is not None and ds.proved and not ds.refused and ds.status == Status.FEASIBLE and ds.cables == ()
    assert ds.taut == (2, 3, 4, 5, 6, 7) and res.initial == ds.taut
    assert dict(res.status_counts) == {"FEASIBLE": 20000}, res.status_counts
    assert [(f"{e.t_lower:.7f}", configuration_label(e.after)) for e in res.events] == PAPER_TABLE
    assert all(e.certified for e in res.events)
    assert_befores_certified(res.events, ds)


def test_declared_start_at_rest_is_near_taut() -> None:
    """At rest with cables 1 and 2 exactly at their inverse-kinematics lengths the declared
    345678 is NEAR_TAUT at t = 0: proved (pose and tensions certified), but not certified
    FEASIBLE time, so a later change from it is not certified."""
    model = Model.from_params(load_robot(PARAMS / "cogiro.yaml"))
    p = np.array([1.0, 0.0, 2.0])
    rho = inverse_kinematics(model, p, np.eye(3))
    z = np.zeros(model.n_cables)
    tr = initial_tracker(model, TrackerSettings(), (2, 3, 4, 5, 6, 7), unknowns_from_pose(model, p, np.eye(3)))
    rep = tr.process(WinchSegment(0, 0.0, 1e-3, 0.005, rho, z, z))
    ds = tr.declared_start
    assert ds is not None and ds.proved and ds.status == Status.NEAR_TAUT
    assert rep.status == Status.NEAR_TAUT and rep.taut == (2, 3, 4, 5, 6, 7) and not rep.events
    assert not tr._continuous and tr.hole_since is not None and tr.hole_since <= 0.0


def test_acquire_start_has_no_declared_start() -> None:
    """Without a declared configuration nothing is checked: the tracker acquires."""
    setup = runner.build(load_case())
    seg = setup.controller.next_segment()
    setup.tracker.taut = None
    rep = setup.tracker.process(seg)
    assert setup.tracker.declared_start is None
    assert rep.events and rep.events[0].cause == Cause.REACQUIRED and rep.events[0].after == (2, 3, 4, 5, 6, 7)


def test_undecided_declared_start_is_followed_without_certificate() -> None:
    """Coarse measurement bounds (0.1 mm, 0.2 m/s, +-10 %): the declared 345678 is neither
    certified nor refuted at t = 0; it is followed without a certificate (UNCERTAIN segments,
    not FAILED ones of a hopeless acquisition), never a certified change from it."""
    res = runner.run_case(load_case(), 0.05, keep=True, bounds=(1e-4, 0.2, 0.1))
    ds = res.declared_start
    assert ds is not None and not ds.proved and not ds.refused and ds.cables == ()
    assert "not certified at t = 0 s" in ds.reason and "followed without a certificate" in ds.reason
    assert res.initial is None
    assert not any(e.certified for e in res.events)
    assert Status.FAILED.name not in res.status_counts, res.status_counts
