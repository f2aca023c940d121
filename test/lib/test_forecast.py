"""The forecast library and ``cdpr-monitor check`` (issue 21 item 4, offline part).

Soundness against references that share no code with cdpr_monitor (test/oracles):

* every certified change of a forecast (on the paper's circle and on a waypoint trajectory that
  is not a circle) has its enclosure holding the 50-digit event time of its 'before'
  configuration (the winch segments regenerated from the plan, as the forecast simulates them);
* the per-cable smallest certified tension / slack-margin lower bounds are at most the 50-digit
  tension / margin at times of the certificate they come from;
* between changes the independent float quasi-static solver (energy minimisation with
  unilateral cable constraints) finds the configuration the forecast says holds.

Then: cancellation and progress, the live start (proved or refused per issue 19's rules), bad
input, and the CLI (``--json`` equal to the library's result, the table, exit codes).
"""

from __future__ import annotations

import json
import subprocess
import threading
from pathlib import Path

import mpmath
import numpy as np
import pytest
from mpmath import mp

from cdpr_monitor import forecast, runner
from cdpr_monitor.controller import WinchController
from cdpr_monitor.forecast import AtRest, LiveState, Outcome, check_trajectory, forecast_dict
from cdpr_monitor.kinematics import inverse_kinematics, rotation_from_rpy
from cdpr_monitor.model import Model
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import TrackerSettings
from cdpr_monitor.trajectory import CircleTrajectory
from cdpr_monitor.verdict import Cause
from cdpr_monitor.waypoints import WaypointTrajectory
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_event_time, mp_lengths, mp_solve_configuration
from oracles.quasi_static import equilibrium_by_energy

PARAMS = Path(__file__).resolve().parents[2] / "params"
DPS = 50


def waypoint_plan() -> WaypointTrajectory:
    """A pick-and-place-like plan of CoGiRo that is not a circle: from the paper's start pose
    (1, 0, 2) up and across, a short hold, then down with a yaw (quintic segments from rest)."""
    times = np.array([0.0, 0.25, 0.35, 0.6])
    positions = np.array([[1.0, 0.0, 2.0], [0.8, 0.15, 2.15], [0.8, 0.15, 2.15], [0.6, 0.3, 2.05]])
    rotations = np.stack([rotation_from_rpy(np.array([0.0, 0.0, a])) for a in (0.0, 0.0, 0.0, 0.05)])
    return WaypointTrajectory.through(times, positions, rotations)


@pytest.fixture(scope="module")
def case():
    return load_case()


@pytest.fixture(scope="module")
def model(case) -> Model:
    return Model.from_params(case.robot)


@pytest.fixture(scope="module")
def robot() -> dict:
    return load_robot_yaml(PARAMS / "cogiro.yaml")


def _settings(case) -> TrackerSettings:
    return TrackerSettings.from_params(case.tracker)


def _paper_start(case) -> AtRest:
    return AtRest(case.initial_state.configuration, case.initial_state.extra_length)


@pytest.fixture(scope="module")
def circle(case, model) -> forecast.Forecast:
    traj = CircleTrajectory.from_params(case.trajectory)
    return check_trajectory(model, case.controller, _settings(case), traj, _paper_start(case), 0.2)


@pytest.fixture(scope="module")
def waypoints(case, model) -> forecast.Forecast:
    return check_trajectory(model, case.controller, _settings(case), waypoint_plan(), _paper_start(case))


def segments_of(case, model, trajectory, lengths, velocities, duration) -> list[WinchSegment]:
    """The winch segments of the plan, regenerated (what the forecast certified)."""
    ctl = WinchController(model, case.controller, trajectory, lengths, velocities)
    return list(ctl.segments(duration))


def seg_dict(seg: WinchSegment) -> dict:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


class Walker:
    """50-digit solutions along increasing times, warm-started from the previous one (never from
    the certifier's pose)."""

    def __init__(self, robot: dict, p: np.ndarray, rot: np.ndarray) -> None:
        self.robot, self.p, self.R = robot, p, rot

    def solve(self, taut, seg: WinchSegment, s):
        res = mp_solve_configuration(self.robot, taut, mp_lengths(seg_dict(seg), s, DPS), self.p, self.R, dps=DPS)
        self.p, self.R = res.p, res.R
        return res


def _segment_at(segs: list[WinchSegment], t: float) -> int:
    k = int(t / segs[0].duration)
    k = min(max(k, 0), len(segs) - 1)
    while k > 0 and segs[k].start > t:
        k -= 1
    while k + 1 < len(segs) and segs[k].end < t:
        k += 1
    return k


def check_against_oracles(f: forecast.Forecast, segs: list[WinchSegment], robot: dict, p0, r0) -> dict[str, int]:
    """The forecast's certified numbers against the 50-digit oracle and the float solver."""
    counts = {"events": 0, "tension bounds": 0, "margin bounds": 0, "float configurations": 0}
    # (1) event enclosures hold the mp event time
    walker = Walker(robot, p0, r0)
    for c in f.changes:
        e = c.event
        if not e.certified or e.cause == Cause.REACQUIRED:
            continue
        k = _segment_at(segs, e.t_lower)
        seg = segs[k]
        walker.solve(e.before, seg, 0.0)
        kind = "taut" if e.cause == Cause.CABLE_BECAME_TAUT else "zero_tension"
        with mp.workdps(DPS):
            lo = max(mpmath.mpf(0), mpmath.mpf(e.t_lower) - mpmath.mpf(seg.start) - mpmath.mpf(1e-6))
            hi = min(mpmath.mpf(seg.duration), mpmath.mpf(e.t_upper) - mpmath.mpf(seg.start) + mpmath.mpf(1e-6))
            walker.solve(e.before, seg, lo)
            t = mp_event_time(robot, e.before, seg_dict(seg), e.cable, kind, lo, hi, walker.p, walker.R, dps=DPS)
            t_abs = mpmath.mpf(seg.start) + t
            assert mpmath.mpf(e.t_lower) <= t_abs <= mpmath.mpf(e.t_upper), (
                f"{e}: mp event time {mpmath.nstr(t_abs, 20)} outside [{e.t_lower!r}, {e.t_upper!r}]")
        counts["events"] += 1
    # (2) each cable's smallest tension / margin lower bound below the mp value at its certificate's times
    for ex in f.cables:
        for which, bound, rng in (("tension", ex.tension_lower, ex.tension_time),
                                  ("margin", ex.margin_lower, ex.margin_time)):
            if bound is None or rng is None:
                continue
            for t in (rng[0], 0.5 * (rng[0] + rng[1]), rng[1]):
                k = _segment_at(segs, t)
                seg = segs[k]
                taut = _configuration_at(f, t)
                w = Walker(robot, p0, r0)
                w.solve(taut, seg, 0.0)
                sol = w.solve(taut, seg, max(0.0, min(seg.duration, t - seg.start)))
                value = sol.tensions[ex.cable] if which == "tension" else sol.margins[ex.cable]
                assert mpmath.mpf(bound) <= value, (
                    f"cable {ex.cable + 1}: certified {which} lower bound {bound!r} above the mp value "
                    f"{mpmath.nstr(value, 20)} at t = {t!r} s")
                counts[f"{which} bounds"] += 1
    # (3) between changes (mid times) the float quasi-static solver finds the forecast's configuration
    bounds = [0.0] + [c.event.t_upper for c in f.changes] + [f.checked]
    lows = [c.event.t_lower for c in f.changes] + [f.checked]
    for a, b in zip(bounds, lows):
        if b - a < 2e-3:
            continue
        t = 0.5 * (a + b)
        taut = _configuration_at(f, t)
        if taut is None:
            continue
        seg = segs[_segment_at(segs, t)]
        rho = [float(x) for x in mp_lengths(seg_dict(seg), max(0.0, t - seg.start), DPS)]
        w = Walker(robot, p0, r0)
        w.solve(taut, seg, 0.0)
        sol = w.solve(taut, seg, max(0.0, t - seg.start))
        min_margin = min([float(sol.margins[c]) for c in range(len(rho)) if c not in taut] or [1.0])
        min_tension = min(float(x) for x in sol.tensions.values())
        if min_margin < 1e-7 or min_tension < 1.0:
            continue  # closer to a change than the float solver resolves
        p_f = np.array([float(x) for x in sol.p]) + np.array([1e-3, -1e-3, 1e-3])  # not on the answer
        r_f = np.array([[float(sol.R[i, j]) for j in range(3)] for i in range(3)])
        _, _, taut_e, _ = equilibrium_by_energy(robot, rho, p_f, r_f, active_tol=min(1e-7, 0.1 * min_margin))
        assert tuple(sorted(taut_e)) == taut, (t, taut_e, taut)
        counts["float configurations"] += 1
    return counts


def _configuration_at(f: forecast.Forecast, t: float) -> tuple[int, ...] | None:
    """The configuration the forecast says holds at t (after a change from its bracket's lower end on:
    the times asked for are outside the brackets or at a certificate's start, their upper end)."""
    current = f.initial if f.initial is not None else (f.declared_start.taut if f.declared_start else None)
    for c in f.changes:
        if c.event.t_lower < t:
            current = c.event.after or None
    return current


# -- the paper's circle ------------------------------------------------------------------------


def test_circle_forecast_is_the_tracked_run(case, circle: forecast.Forecast) -> None:
    """The forecast of the paper's case from its initial state is what ``track`` certifies
    (the same changes), with the paper's first change (cable 2 taut near 0.0934 s)."""
    run = runner.run_case(case, 0.2)
    assert [c.event for c in circle.changes] == run.events
    assert circle.verdict.outcome == Outcome.CERTIFIED, circle.verdict
    assert circle.initial == case.initial_state.configuration
    first = circle.changes[0]
    assert first.event.cable == 1 and first.became_taut == (1,) and 0.0933 < first.event.t_lower < 0.0935
    assert circle.segments == 200 and circle.checked == pytest.approx(0.2)
    assert dict(circle.status_counts) == {"FEASIBLE": 200}


@pytest.mark.slow
def test_circle_forecast_against_oracles(case, model, robot, circle: forecast.Forecast) -> None:
    traj = CircleTrajectory.from_params(case.trajectory)
    p0, r0 = traj.pose(0.0)
    rho0 = inverse_kinematics(model, p0, r0) + case.initial_state.extra_length
    segs = segments_of(case, model, traj, rho0, np.zeros(8), 0.2)
    counts = check_against_oracles(circle, segs, robot, p0, r0)
    assert counts["events"] == sum(1 for c in circle.changes if c.event.certified) >= 4, counts
    assert counts["tension bounds"] >= 6 * 3 and counts["margin bounds"] >= 2 * 3, counts
    assert counts["float configurations"] >= 2, counts


# -- a waypoint plan (not a circle) ----------------------------------------------------------


def test_waypoint_forecast_against_oracles(case, model, robot, waypoints: forecast.Forecast) -> None:
    f = waypoints
    assert f.verdict.outcome == Outcome.CERTIFIED, f.verdict
    assert f.changes, "the plan changes configuration"
    assert all(c.event.certified for c in f.changes)
    traj = waypoint_plan()
    p0, r0 = traj.pose(0.0)
    rho0 = inverse_kinematics(model, p0, r0) + case.initial_state.extra_length
    segs = segments_of(case, model, traj, rho0, np.zeros(8), traj.duration)
    counts = check_against_oracles(f, segs, robot, p0, r0)
    assert counts["events"] == len(f.changes), counts
    assert counts["tension bounds"] >= 6 and counts["margin bounds"] >= 1, counts
    assert counts["float configurations"] >= 1, counts
    # the changes' cables: the set differences of the configurations
    for c in f.changes:
        assert set(c.became_taut) == set(c.event.after) - set(c.event.before)
        assert set(c.became_slack) == set(c.event.before) - set(c.event.after)


# -- progress, cancel, live start, bad input ------------------------------------------------------


def test_progress_and_cancel(case, model) -> None:
    traj = CircleTrajectory.from_params(case.trajectory)
    seen: list[float] = []
    stop = threading.Event()

    def progress(t: float) -> None:
        seen.append(t)
        if t >= 0.05:
            stop.set()

    f = check_trajectory(model, case.controller, _settings(case), traj, _paper_start(case), 1.0,
                         progress=progress, progress_period=0.01, cancel=stop)
    assert f.verdict.outcome == Outcome.CANCELLED
    assert 0.05 <= f.checked < 0.07 and f.duration == 1.0
    assert seen == sorted(seen) and seen[-1] == f.checked and len(seen) >= 5
    # a callable works too
    g = check_trajectory(model, case.controller, _settings(case), traj, _paper_start(case), 1.0,
                         cancel=lambda: True)
    assert g.verdict.outcome == Outcome.CANCELLED and g.segments == 0


def test_live_start_proved_and_refused(case, model, robot) -> None:
    """From the live state at t = 0.1 s of the paper run (end of segment 99, configuration
    235678 certified there) on a circle that starts there: the declared live configuration is
    proved at the plan's t = 0 and the next changes are certified and hold the mp event times;
    declaring a wrong configuration is refused (issue 19's rule) and acquired instead."""
    run = runner.run_case(case, 0.1, keep=True)
    last = run.segments[-1]
    taut = run.reports[-1].taut
    assert taut is not None
    setup = runner.build(case)
    # the circle from the pose it has at 0.1 s: a plan starting at the live state
    traj0 = setup.trajectory
    angle = traj0.start_angle + 2.0 * np.pi * 0.1 / traj0.duration
    traj = CircleTrajectory(traj0.centre, traj0.radius, traj0.duration, angle, traj0.rotation)
    live = LiveState(last.length_at(last.duration), last.velocity_at(last.duration), taut)
    f = check_trajectory(model, case.controller, _settings(case), traj, live, 0.1)
    assert f.declared_start is not None and f.declared_start.proved, f.declared_start
    assert f.initial == taut
    assert f.verdict.outcome == Outcome.CERTIFIED, f.verdict
    assert f.changes
    segs = segments_of(case, model, traj, live.lengths, live.velocities, 0.1)
    p0, r0 = traj.pose(0.0)
    counts = check_against_oracles(f, segs, robot, p0, r0)
    assert counts["events"] == len(f.changes)
    wrong = tuple(c for c in range(8) if c != taut[0]) [:6]
    g = check_trajectory(model, case.controller, _settings(case), traj,
                         LiveState(live.lengths, live.velocities, wrong), 0.01)
    assert g.declared_start is not None and g.declared_start.refused, g.declared_start
    assert g.changes and g.changes[0].event.cause == Cause.REACQUIRED


def test_bad_input(case, model) -> None:
    traj = CircleTrajectory.from_params(case.trajectory)
    s = _settings(case)
    with pytest.raises(forecast.ForecastError, match="live state lengths"):
        check_trajectory(model, case.controller, s, traj, LiveState(np.ones(3), np.zeros(8), (0, 1, 2, 3, 4, 5)))
    with pytest.raises(forecast.ForecastError, match="configuration"):
        check_trajectory(model, case.controller, s, traj, AtRest((0, 0, 9)))
    with pytest.raises(forecast.ForecastError, match="duration"):
        check_trajectory(model, case.controller, s, traj, AtRest(), -1.0)


# -- the CLI --------------------------------------------------------------------------------------


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["cdpr-monitor", "check", *args], capture_output=True, text=True, timeout=600)


def test_cli_json_is_the_library_result(circle: forecast.Forecast) -> None:
    out = _cli(str(PARAMS / "trajectory_circle.yaml"), "--duration", "0.2", "--json")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    got.pop("wall_seconds")
    assert got == json.loads(json.dumps(forecast_dict(circle)))
    assert got["outcome"] == "CERTIFIED" and got["changes"][0]["became_taut"] == [2]


def test_cli_table_and_errors() -> None:
    out = _cli("--duration", "0.1")
    assert out.returncode == 0, out.stderr
    assert "Verdict: CERTIFIED" in out.stdout and "cable 2 became taut" in out.stdout
    assert "Smallest certified lower bounds per cable" in out.stdout
    bad = _cli("/nonexistent/plan.yaml")
    assert bad.returncode == 2 and bad.stderr.startswith("cdpr-monitor check: ") and bad.stderr[-1:] == "\n"
    assert len(bad.stderr.strip().splitlines()) == 1
    wrong = _cli("--duration", "0.01", "--configuration", "145678", "--json")
    assert wrong.returncode in (0, 1)
    assert json.loads(wrong.stdout)["declared_start"]["refused"] is True
    helped = _cli("--help")
    assert helped.returncode == 0 and "TRAJECTORY" in helped.stdout and "--json" in helped.stdout


# -- fewer than 6 taut cables (the higher-gain circle, II-E) ----------------------------------------


def test_short_stretch_against_oracle(robot) -> None:
    """The higher-gain circle enters 12568 for about 3 us near 1.5545 s: the forecast reports the
    stretch with the enclosures of its two certified changes, and the 50-digit solution of that
    5-cable configuration in the middle of the stretch has every tension and slack margin
    positive; both changes' enclosures hold their 50-digit event times."""
    case = load_case(PARAMS / "case_paper_high_gain.yaml")
    model = Model.from_params(case.robot)
    traj = CircleTrajectory.from_params(case.trajectory)
    f = check_trajectory(model, case.controller, _settings(case), traj, _paper_start(case), 1.56)
    assert f.verdict.outcome == Outcome.CERTIFIED, f.verdict
    (s,) = f.short_stretches
    assert s.configuration == (0, 1, 4, 5, 7) and s.certified
    into = next(c for c in f.changes if c.event.after == s.configuration)
    out = next(c for c in f.changes if c.event.before == s.configuration)
    assert (s.start_lower, s.start_upper, s.end_lower, s.end_upper) == (
        into.event.t_lower, into.event.t_upper, out.event.t_lower, out.event.t_upper)
    assert s.start_upper < s.end_lower
    p0, r0 = traj.pose(0.0)
    rho0 = inverse_kinematics(model, p0, r0) + case.initial_state.extra_length
    segs = segments_of(case, model, traj, rho0, np.zeros(8), 1.56)
    sub = forecast.Forecast(**{**f.__dict__, "changes": (into, out), "cables": (), "initial": into.event.before,
                               "declared_start": None})
    counts = check_against_oracles(sub, segs, robot, p0, r0)
    assert counts["events"] == 2, counts
    t = 0.5 * (s.start_upper + s.end_lower)
    seg = segs[_segment_at(segs, t)]
    w = Walker(robot, p0, r0)
    w.solve(into.event.before, seg, 0.0)
    sol = w.solve(s.configuration, seg, t - seg.start)
    assert all(sol.tensions[c] > 0 for c in s.configuration), sol.tensions
    assert all(sol.margins[c] > 0 for c in range(8) if c not in s.configuration), sol.margins


def test_cli_robot_override() -> None:
    """--robot replaces the case's robot (a 7-cable CoGiRo with its own trajectory file)."""
    out = _cli(str(PARAMS / "case_cogiro7_trajectory.yaml"), "--robot", str(PARAMS / "robot_7cable.yaml"),
               "--duration", "0.05", "--json")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert len(got["cables"]) == 7 and got["initial_configuration"] == "234567"
    mismatch = _cli(str(PARAMS / "trajectory_circle.yaml"), "--robot", str(PARAMS / "robot_7cable.yaml"),
                    "--duration", "0.05")
    assert mismatch.returncode == 2 and "cable 8" in mismatch.stderr, mismatch.stderr


def test_verdict_names_the_first_uncertified_segment(case, model) -> None:
    """A plan that comes to rest where a successor is not decided: the verdict is NOT_CERTIFIED
    and names the first segment whose tracker status is neither FEASIBLE nor NEAR_TAUT (found
    here by running the tracker on the same segments), with its status and reason."""
    from cdpr_monitor.kinematics import unknowns_from_pose
    from cdpr_monitor.tracker import initial_tracker
    from cdpr_monitor.verdict import Status

    times = np.array([0.0, 1.2, 1.7])
    positions = np.array([[1.0, 0.0, 2.0], [0.4, 0.5, 2.3], [0.4, 0.5, 2.3]])
    plan = WaypointTrajectory.through(times, positions, np.stack([np.eye(3)] * 3))
    f = check_trajectory(model, case.controller, _settings(case), plan, _paper_start(case), 1.3)
    p0, r0 = plan.pose(0.0)
    rho0 = inverse_kinematics(model, p0, r0) + case.initial_state.extra_length
    trk = initial_tracker(model, _settings(case), case.initial_state.configuration, unknowns_from_pose(model, p0, r0))
    first = None
    for seg in segments_of(case, model, plan, rho0, np.zeros(8), 1.3):
        rep = trk.process(seg)
        if rep.status not in (Status.FEASIBLE, Status.NEAR_TAUT):
            first = rep
            break
    assert first is not None, "this plan has a segment that is not certified"
    v = f.verdict
    assert v.outcome == Outcome.NOT_CERTIFIED
    assert (v.sequence, v.t_start, v.t_end, v.status, v.reason) == (
        first.sequence, first.t_start, first.t_end, first.status, first.reason)
    assert v.uncertified_segments >= 1
