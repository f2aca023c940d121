"""Imposed slack (issue 21, item 5): the controller's slack offsets and the slack planner.

* ``controller.slack_offsets`` commands the chosen cables at their inverse-kinematics length
  plus the offset (exactly, in the outer loop), and leaves every command bit-identical
  without offsets;
* ``plan-slack``'s certified choice (a quintic waypoint trajectory, not the circle) is checked
  against the independent 50-digit solver and the independent float solver of ``test/oracles``
  at the lengths of sampled segments: the configuration holds there and its tensions and slack
  margins are inside the certified enclosures and above the planner's certified minima;
* the "no such choice" answer on a case where none exists (RoboCrane, 6 cables, at rest on a
  2 m circle: its only 6-cable configuration needs cable 1 at -1.92 N, the oracle says so).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
from pathlib import Path

import mpmath
import numpy as np
import pytest

from cdpr_monitor import cli, runner
from cdpr_monitor.controller import WinchController
from cdpr_monitor.kinematics import inverse_kinematics
from cdpr_monitor.model import Model
from cdpr_monitor.params import ParamsError, load_case, load_controller, load_robot
from cdpr_monitor.slack_plan import SlackPlanError, certify_candidate, plan_slack, problem_from_case
from cdpr_monitor.waypoints import WaypointTrajectory
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_lengths, mp_solve_configuration
from oracles.quasi_static import feasible_six_subsets

PARAMS = Path(__file__).resolve().parents[2] / "params"
DPS = 50
C345678 = (2, 3, 4, 5, 6, 7)


def _controller_file(tmp_path: Path, offsets: str) -> Path:
    text = (PARAMS / "controller.yaml").read_text() + offsets
    path = tmp_path / "controller.yaml"
    path.write_text(text)
    return path


def _seg_dict(seg: WinchSegment) -> dict[str, object]:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


# --------------------------------------------------------------------------- controller


def test_controller_file_reads_slack_offsets(tmp_path: Path) -> None:
    path = _controller_file(tmp_path, "  slack_offsets: {2: 0.03, 1: 0.05}\n")
    ctl = load_controller(path, 8)
    assert ctl.slack_offsets == ((0, 0.05), (1, 0.03))
    assert load_controller(PARAMS / "controller.yaml").slack_offsets == ()
    for bad, words in (("{9: 0.05}", "cable 9 does not exist"), ("{1: -0.01}", "offset >= 0"),
                       ("[0.05]", "mapping"), ("{0: 0.05}", "integer >= 1"), ("{1: nope}", "number")):
        with pytest.raises(ParamsError, match=words) as err:
            load_controller(_controller_file(tmp_path, f"  slack_offsets: {bad}\n"), 8)
        assert "controller.slack_offsets" in str(err.value) and str(tmp_path) in str(err.value)


def test_case_with_slack_offsets_reaches_the_winch_controller(tmp_path: Path) -> None:
    """winch_sim and ``track`` build their controller with runner.build from the case: the
    controller file's offsets reach the WinchController; a cable the robot lacks is refused at load."""
    for name in ("cogiro.yaml", "trajectory_circle.yaml", "tracker.yaml"):
        (tmp_path / name).write_text((PARAMS / name).read_text())
    _controller_file(tmp_path, "  slack_offsets: {1: 0.05, 2: 0.05}\n")
    (tmp_path / "case.yaml").write_text(
        "case:\n  name: offsets\n  robot: cogiro.yaml\n  controller: controller.yaml\n"
        "  trajectory: trajectory_circle.yaml\n  tracker: tracker.yaml\n")
    setup = runner.build(load_case(tmp_path / "case.yaml"))
    assert setup.controller.slack_offsets is not None
    assert setup.controller.slack_offsets.tolist() == [0.05, 0.05, 0, 0, 0, 0, 0, 0]
    _controller_file(tmp_path, "  slack_offsets: {9: 0.05}\n")
    with pytest.raises(ParamsError, match="cable 9 does not exist"):
        load_case(tmp_path / "case.yaml")


def test_offset_cables_are_commanded_at_ik_plus_offset() -> None:
    """At every outer-loop update Vc = K ((IK(pose(t + dt_h)) + offset) - rho_m), bit for bit;
    the cables without offset at K (IK - rho_m)."""
    case = load_case()
    model = Model.from_params(case.robot)
    setup = runner.build(case)
    traj = setup.trajectory
    offsets = np.array([0.05, 0.03, 0, 0, 0, 0, 0, 0])
    ctl_params = dataclasses.replace(case.controller, slack_offsets=((0, 0.05), (1, 0.03)))
    p, rot = traj.pose(0.0)
    rho0 = inverse_kinematics(model, p, rot) + offsets
    ctl = WinchController(model, ctl_params, traj, rho0, np.zeros(8))
    n = case.controller.inner_per_outer
    checked = 0
    for seg in ctl.segments(0.1):
        if seg.sequence % n:
            continue
        ik = inverse_kinematics(model, *traj.pose(seg.start + case.controller.outer_period))
        expected = case.controller.gain * ((ik + offsets) - seg.length)
        assert np.array_equal(seg.commanded, expected), seg.sequence
        plain = case.controller.gain * (ik - seg.length)
        assert np.array_equal(seg.commanded[2:], plain[2:])
        assert not np.array_equal(seg.commanded[:2], plain[:2])
        checked += 1
    assert checked == 10
    # the loop is linear: started offset cables stay exactly their offset longer than in the
    # run without offsets (in reals; here to rounding), the other cables' lengths are the same
    plain_ctl = WinchController(model, case.controller, traj, rho0 - offsets, np.zeros(8))
    for a, b in zip(WinchController(model, ctl_params, traj, rho0, np.zeros(8)).segments(0.5),
                    plain_ctl.segments(0.5), strict=True):
        assert np.max(np.abs((a.length - b.length) - offsets)) < 1e-12


def test_without_offsets_the_segments_are_bit_identical() -> None:
    """No offsets (the shipped controller file, or an empty tuple): the plain inverse-kinematics
    commands, every packed segment bit-identical to K (IK - rho_m) driven segments."""
    case = load_case()
    model = Model.from_params(case.robot)
    a = runner.build(case).controller
    b = runner.build(dataclasses.replace(case, controller=dataclasses.replace(case.controller, slack_offsets=()))
                     ).controller
    assert a.slack_offsets is None and b.slack_offsets is None
    traj = runner.build(case).trajectory
    for sa, sb in zip(a.segments(0.05), b.segments(0.05), strict=True):
        assert sa.packed.tobytes() == sb.packed.tobytes()
        if sa.sequence % case.controller.inner_per_outer == 0:
            ik = inverse_kinematics(model, *traj.pose(sa.start + case.controller.outer_period))
            assert np.array_equal(sa.commanded, case.controller.gain * (ik - sa.length))


def test_controller_refuses_an_offset_on_a_missing_cable() -> None:
    case = load_case()
    bad = dataclasses.replace(case, controller=dataclasses.replace(case.controller, slack_offsets=((8, 0.05),)))
    with pytest.raises(ValueError, match=r"cable 9: the robot has cables 1\.\.8"):
        runner.build(bad)


# --------------------------------------------------------------------------- planner


def _pick_and_place() -> WaypointTrajectory:
    """A 3 s quintic path of CoGiRo's platform (constant orientation), not a circle."""
    return WaypointTrajectory.through(
        np.array([0.0, 1.5, 3.0]),
        np.array([[1.0, 0.0, 2.0], [1.4, 0.6, 2.3], [1.0, 1.0, 1.9]]),
        np.array([np.eye(3)] * 3),
    )


def test_planned_configuration_is_certified_and_agrees_with_the_oracles() -> None:
    case = load_case()
    traj = _pick_and_place()
    problem = problem_from_case(case)._replace(trajectory=traj, duration=traj.duration, name="pick")
    plan = plan_slack(problem, (0.02,), max_configurations=2)
    assert plan.configurations == 28 and plan.offsets == (0.02,)
    assert not plan.screen[0].min_tension < 0.0  # something passes the pre-screen
    found = plan.found
    assert found, [c.reason for c in plan.candidates]
    best = found[0]
    assert best.configuration == C345678 and best.offsets == ((0, 0.02), (1, 0.02))
    assert best.t_certified == 3.0 and best.segments == 3000 and best.reason == ""
    assert best.tension_lower is not None and best.margin_lower is not None
    assert all(best.tension_lower[i] > 0.0 for i in C345678)
    assert 0.0 < best.margin_lower[0] < 0.02 and 0.0 < best.margin_lower[1] < 0.02
    # the same choice again, keeping its segments, for the independent checks
    kept: list[tuple[WinchSegment, object]] = []
    again = certify_candidate(problem, C345678, best.offsets, keep=kept)
    assert again.certified and np.array_equal(again.tension_lower, best.tension_lower)
    assert len(kept) == 3000
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    for k in (0, 1, 499, 1234, 2000, 2999):
        seg, rep = kept[k]
        v = rep.verdict  # type: ignore[attr-defined]
        assert v.s_lo == 0.0 and v.s_hi == seg.duration and v.taut == C345678
        p, rot = traj.pose(seg.start)
        for s in (0.0, 0.5 * seg.duration, seg.duration):
            rho = mp_lengths(_seg_dict(seg), mpmath.mpf(s), DPS)
            sol = mp_solve_configuration(robot, C345678, rho, p, rot, dps=DPS)
            for i in C345678:
                tau = sol.tensions[i]
                assert mpmath.mpf(float(v.tensions.lo[i])) <= tau <= mpmath.mpf(float(v.tensions.hi[i]))
                assert tau >= mpmath.mpf(float(best.tension_lower[i])) > 0
            for i in (0, 1):
                g = sol.margins[i]
                assert mpmath.mpf(float(v.margins.lo[i])) <= g <= mpmath.mpf(float(v.margins.hi[i]))
                assert g >= mpmath.mpf(float(best.margin_lower[i])) > 0
        # the independent float solver: 345678 is a feasible 6-cable configuration at these lengths
        feasible = {sub: (tens, marg) for sub, _, _, tens, marg in
                    feasible_six_subsets(robot, [float(r) for r in seg.length], p, rot)}
        assert C345678 in feasible, (k, sorted(feasible))
        tens, marg = feasible[C345678]
        assert all(tens[i] >= best.tension_lower[i] for i in C345678)
        assert all(marg[i] >= best.margin_lower[i] for i in (0, 1))


def _robocrane_circle(tmp_path: Path, radius: float) -> Path:
    for name in ("robot_robocrane.yaml", "controller.yaml", "tracker.yaml"):
        (tmp_path / name).write_text((PARAMS / name).read_text())
    text = (PARAMS / "case_robocrane_trajectory.yaml").read_text()
    assert "radius: 0.5 " in text
    (tmp_path / "traj.yaml").write_text(text.replace("radius: 0.5 ", f"radius: {radius} "))
    (tmp_path / "case.yaml").write_text(
        "case:\n  name: robocrane_r2\n  robot: robot_robocrane.yaml\n  controller: controller.yaml\n"
        "  trajectory: traj.yaml\n  tracker: tracker.yaml\n")
    return tmp_path / "case.yaml"


def test_no_choice_exists_and_the_planner_says_so(tmp_path: Path) -> None:
    """RoboCrane (6 cables) at rest at the start of a 2 m circle: its only 6-cable configuration
    123456 needs cable 1 at -1.92 N (50-digit oracle), so no offsets (there is no cable to
    slacken) keep one configuration: the planner certifies that refusal and says none exists."""
    path = _robocrane_circle(tmp_path, 2.0)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = cli.main(["plan-slack", str(path), "--duration", "1.0", "--no-prune", "--json"])
    assert code == 1
    obj = json.loads(out.getvalue())
    assert obj["verdict"] == "none in the searched set" and obj["found"] == []
    assert obj["searched"]["configurations"] == 1 and obj["searched"]["offsets_m"] == []
    (cand,) = obj["candidates"]
    assert cand["configuration"] == [1, 2, 3, 4, 5, 6] and not cand["certified"] and cand["refuted"]
    assert "start at rest is not certified FEASIBLE" in cand["reason"] and "cable 1" in cand["reason"]
    # the float pre-screen saw it too (uncertified, not what the verdict rests on)
    assert obj["prescreen"]["certified"] is False and obj["prescreen"]["rows"][0]["min_tension_N"] < 0
    # the 50-digit oracle: cable 1's tension of 123456 at rest at the start pose is negative
    model = Model.from_params(load_robot(tmp_path / "robot_robocrane.yaml"))
    robot = load_robot_yaml(tmp_path / "robot_robocrane.yaml")
    robot["ref"] = [r if r is not None else [float(v) for v in model.reference_points[i]]
                    for i, r in enumerate(model.reference)]
    rho = inverse_kinematics(model, np.array([2.0, 0.0, 1.5]), np.eye(3))
    sol = mp_solve_configuration(robot, (0, 1, 2, 3, 4, 5), [mpmath.mpf(float(r)) for r in rho],
                                 np.array([2.0, 0.0, 1.5]), np.eye(3), dps=DPS)
    assert sol.tensions[0] < 0
    # pruned (the default), nothing is certified and the answer is the same, the set stated
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli.main(["plan-slack", str(path), "--duration", "1.0"]) == 1
    text = out.getvalue()
    assert "0 of 1 keep float tensions >= 0" in text and "UNCERTIFIED" in text
    assert "no choice in the searched set" in text


def test_plan_slack_help_and_bad_input(tmp_path: Path) -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as ex:
        cli.main(["plan-slack", "--help"])
    assert ex.value.code == 0 and "--offsets" in out.getvalue() and "UNCERTIFIED" in out.getvalue()
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert cli.main(["plan-slack", str(PARAMS / "paper_case.yaml"), "--offsets", "0.01,x"]) == 2
        assert cli.main(["plan-slack", str(PARAMS / "paper_case.yaml"), "--offsets", "-0.01"]) == 2
    assert "--offsets" in err.getvalue() and "positive" in err.getvalue()
    problem = problem_from_case(load_case())
    with pytest.raises(SlackPlanError, match="dominant cable"):
        certify_candidate(problem, C345678, [(2, 0.01)])


def test_paper_circle_with_the_5_cm_held() -> None:
    """params/case_paper_slack.yaml (docs/slack_planning.md): no change before 7.597 s (the
    paper's own run changes at 0.093 s), then 8 certified changes through 5-cable stretches."""
    res = runner.run_case(load_case(PARAMS / "case_paper_slack.yaml"), 20.0)
    assert res.initial == C345678 and res.status_counts["FEASIBLE"] == 20000
    assert len(res.events) == 8 and all(e.certified for e in res.events)
    first = res.events[0]
    assert first.before == C345678 and first.after == (2, 3, 5, 6, 7) and first.cable == 4
    assert 7.5969614 < first.t_lower <= first.t_upper < 7.5969616
    assert {e.after for e in res.events if len(e.after) == 5} == {(2, 3, 5, 6, 7), (0, 2, 3, 6, 7)}


def test_a_refuted_choice_is_refuted_by_the_oracle() -> None:
    """The paper circle's 345678 with cables 1 and 2 at IK + 5 cm: refuted by a certified change
    (cable 5's tension reaches 0); the 50-digit oracle puts that zero inside the bracket: positive
    1 us before it, negative 1 us after, on the controller's own segment."""
    case = load_case()
    problem = problem_from_case(case)._replace(duration=7.6)
    offsets = ((0, 0.05), (1, 0.05))
    cand = certify_candidate(problem, C345678, offsets)
    assert not cand.certified and cand.refuted and cand.t_certified == pytest.approx(7.596)
    assert "certified configuration change 345678 -> 34678" in cand.reason and "cable 5" in cand.reason
    assert cand.event is not None and cand.event.certified and cand.event.cable == 4
    lo, hi = cand.event.t_lower, cand.event.t_upper
    model = problem.model
    ctl_params = dataclasses.replace(case.controller, slack_offsets=offsets)
    p, rot = problem.trajectory.pose(0.0)
    rho0 = inverse_kinematics(model, p, rot) + np.array([0.05, 0.05, 0, 0, 0, 0, 0, 0])
    ctl = WinchController(model, ctl_params, problem.trajectory, rho0, np.zeros(8))
    seg = next(s for s in ctl.segments(7.6) if s.sequence == cand.segments)
    assert seg.start <= lo <= hi <= seg.end
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    guess = problem.trajectory.pose(seg.start)
    sign = []
    for t in (lo - 1e-6, hi + 1e-6):
        rho = mp_lengths(_seg_dict(seg), mpmath.mpf(t) - mpmath.mpf(seg.start), DPS)
        sign.append(mp_solve_configuration(robot, C345678, rho, *guess, dps=DPS).tensions[4])
    assert sign[0] > 0 > sign[1]
