"""cdpr_monitor.plan: plans that replace one another at stated times (winch_sim's
``trajectory_source topic``), without ROS: the switch, the continuity check, the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdpr_monitor import params
from cdpr_monitor.model import Model
from cdpr_monitor.plan import Hold, Plan, PlanError, PlanSequence, check_cable_lengths, pose_distance
from cdpr_monitor.waypoints import WaypointTrajectory, rotation_from_quaternion

HOME = np.array([1.0, 0.0, 2.0])
EYE = np.eye(3)


def _line(a: np.ndarray, b: np.ndarray, duration: float, rot_b: np.ndarray = EYE) -> WaypointTrajectory:
    return WaypointTrajectory.through(np.array([0.0, duration]), np.stack([a, b]), np.stack([EYE, rot_b]))


def _quat_z(angle: float) -> np.ndarray:
    return rotation_from_quaternion(np.array([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)]))


def _sequence(run_end: float | None = None) -> PlanSequence:
    return PlanSequence(HOME, EYE, 1e-3, 1e-2, run_end)


def test_holds_the_start_pose_until_the_first_plan_then_follows_it_then_holds_its_end() -> None:
    seq = _sequence()
    for t in (0.0, 1.0, 1e6):
        p, r = seq.pose(t)
        assert np.array_equal(p, HOME) and np.array_equal(r, EYE)
    end = HOME + np.array([0.0, 0.2, 0.0])
    plan = Plan(2.0, _line(HOME, end, 3.0), "plan 1")
    acc = seq.replace(plan, now=0.0)
    assert (acc.start, acc.end, acc.replaced, acc.superseded, acc.cut) == (2.0, 5.0, "hold", (), False)
    assert acc.position_jump == 0.0 and acc.orientation_jump == 0.0
    assert np.array_equal(seq.pose(1.999)[0], HOME)
    # halfway along the line: the quintic start-stop law is symmetric, s(1/2) = 1/2
    assert np.allclose(seq.pose(3.5)[0], HOME + np.array([0.0, 0.1, 0.0]), atol=1e-15)
    assert np.allclose(seq.pose(5.0)[0], end, atol=1e-15) and np.array_equal(seq.pose(100.0)[0], seq.pose(5.0)[0])


def test_a_replacement_at_a_stated_time_takes_over_there() -> None:
    seq = _sequence()
    first = _line(HOME, HOME + np.array([0.4, 0.0, 0.0]), 4.0)
    seq.replace(Plan(0.0, first, "plan 1"), now=0.0)
    t_switch = 1.5
    here = seq.pose(t_switch)[0]
    second = _line(here, here + np.array([0.0, 0.0, 0.3]), 2.0)
    acc = seq.replace(Plan(t_switch, second, "plan 2"), now=0.5)
    assert acc.replaced == "plan 1" and acc.position_jump < 1e-15
    for t in (0.3, 1.0, 1.49):
        assert np.array_equal(seq.pose(t)[0], first.pose(t)[0])
    for t in (1.5, 2.0, 3.4, 9.0):
        assert np.array_equal(seq.pose(t)[0], second.pose(t - t_switch)[0])
    assert [p.name for p in seq.plans] == ["hold", "plan 1", "plan 2"]


def test_a_jump_is_refused_and_the_running_plan_continues() -> None:
    seq = _sequence()
    first = _line(HOME, HOME + np.array([0.4, 0.0, 0.0]), 4.0)
    seq.replace(Plan(0.0, first, "plan 1"), now=0.0)
    here = seq.pose(2.0)[0]
    jumped = here + np.array([0.0, 0.002, 0.0])  # 2 mm off, tolerance 1 mm
    with pytest.raises(PlanError, match=r"plan 2: its first pose jumps 0\.002 m and 0 rad from the desired pose of "
                       r"plan 1 at its start 2 s \(tolerances 0\.001 m, 0\.01 rad\)"):
        seq.replace(Plan(2.0, _line(jumped, jumped, 1.0), "plan 2"), now=1.0)
    assert [p.name for p in seq.plans] == ["hold", "plan 1"]
    for t in (1.0, 2.0, 3.0, 5.0):
        assert np.array_equal(seq.pose(t)[0], first.pose(t)[0])
    # within the tolerance: accepted, the jump reported
    near = here + np.array([0.0, 0.0009, 0.0])
    acc = seq.replace(Plan(2.0, _line(near, near, 1.0), "plan 3"), now=1.0)
    assert acc.position_jump == pytest.approx(0.0009, abs=1e-15)


def test_an_orientation_jump_is_refused_measured_as_the_relative_rotation_angle() -> None:
    seq = _sequence()
    turned = WaypointTrajectory.through(np.array([0.0, 1.0]), np.stack([HOME, HOME]),
                                        np.stack([_quat_z(0.02), _quat_z(0.02)]))
    with pytest.raises(PlanError, match=r"jumps 0 m and 0\.02 rad"):
        seq.replace(Plan(1.0, turned, "plan 1"), now=0.0)
    slightly = WaypointTrajectory.through(np.array([0.0, 1.0]), np.stack([HOME, HOME]),
                                          np.stack([_quat_z(0.005), EYE]))
    acc = seq.replace(Plan(1.0, slightly, "plan 2"), now=0.0)
    assert acc.orientation_jump == pytest.approx(0.005, rel=1e-9)


def test_pose_distance_against_the_quaternion_angle() -> None:
    """The angle of the relative rotation, checked against 2 acos |q1 . q2| of the quaternions."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        q1, q2 = (q / np.linalg.norm(q) for q in rng.normal(size=(2, 4)))
        r1, r2 = rotation_from_quaternion(q1), rotation_from_quaternion(q2)
        expected = 2.0 * math.acos(min(1.0, abs(float(q1 @ q2))))
        p1, p2 = rng.normal(size=(2, 3))
        dp, da = pose_distance((p1, r1), (p2, r2))
        assert dp == pytest.approx(math.dist(p1, p2), rel=1e-12)
        assert da == pytest.approx(expected, abs=1e-7)


def test_a_start_in_the_past_or_after_the_run_is_refused() -> None:
    seq = _sequence(run_end=10.0)
    hold = Hold(HOME, EYE)
    with pytest.raises(PlanError, match=r"starts at 0\.99 s, in the past of the simulation \(now 1 s"):
        seq.replace(Plan(0.99, hold, "plan 1"), now=1.0)
    with pytest.raises(PlanError, match=r"at or after the run's end \(10 s\)"):
        seq.replace(Plan(10.0, hold, "plan 2"), now=1.0)
    with pytest.raises(PlanError, match="not finite"):
        seq.replace(Plan(math.nan, hold, "plan 3"), now=1.0)
    assert [p.name for p in seq.plans] == ["hold"]
    acc = seq.replace(Plan(9.0, _line(HOME, HOME + 0.1, 2.0), "plan 4"), now=1.0)
    assert acc.cut and acc.end == 11.0
    assert seq.replace(Plan(1.0, hold, "plan 5"), now=1.0).superseded == ("plan 4",)


def test_a_plan_before_pending_ones_supersedes_them_and_is_checked_against_what_runs_then() -> None:
    seq = _sequence()
    away = HOME + np.array([0.3, 0.0, 0.0])
    seq.replace(Plan(5.0, _line(HOME, away, 2.0), "plan 1"), now=0.0)
    seq.replace(Plan(8.0, _line(away, HOME, 2.0), "plan 2"), now=0.0)
    # a plan at 6 s continues plan 1's pose at 6 s and drops plan 2 (not started)
    mid = seq.pose(6.0)[0]
    acc = seq.replace(Plan(6.0, _line(mid, mid, 1.0), "plan 3"), now=0.0)
    assert acc.replaced == "plan 1" and acc.superseded == ("plan 2",)
    # a plan at 3 s must continue the hold (plan 1 and plan 3 come after): starting at `mid` it jumps
    with pytest.raises(PlanError, match="from the desired pose of hold at its start 3 s"):
        seq.replace(Plan(3.0, _line(mid, mid, 1.0), "plan 4"), now=0.0)
    assert [p.name for p in seq.plans] == ["hold", "plan 1", "plan 3"]


def test_prune_forgets_only_what_is_over() -> None:
    seq = _sequence()
    a = _line(HOME, HOME + np.array([0.1, 0.0, 0.0]), 1.0)
    seq.replace(Plan(1.0, a, "plan 1"), now=0.0)
    b = _line(a.pose(1.0)[0], HOME, 1.0)
    seq.replace(Plan(3.0, b, "plan 2"), now=0.0)
    seq.prune(2.0)
    assert [p.name for p in seq.plans] == ["plan 1", "plan 2"]
    assert np.array_equal(seq.pose(2.5)[0], a.pose(1.0)[0])
    seq.prune(3.5)
    assert [p.name for p in seq.plans] == ["plan 2"]
    with pytest.raises(PlanError, match="before every plan still known"):
        seq.replace(Plan(2.0, Hold(HOME, EYE), "plan 3"), now=2.0)


@pytest.fixture(scope="module")
def cogiro() -> tuple[Model, object]:
    robot = params.load_case().robot
    return Model.from_params(robot), robot


def test_cable_lengths_within_range_and_speed(cogiro: tuple[Model, object]) -> None:
    model, robot = cogiro
    lo, hi = robot.cable_length_range  # type: ignore[attr-defined]
    speed = robot.max_cable_speed  # type: ignore[attr-defined]
    check_cable_lengths(model, _line(HOME, HOME + np.array([0.0, 0.2, 0.0]), 2.0), (lo, hi), speed, 0.01)
    check_cable_lengths(model, Hold(HOME, EYE), (lo, hi), speed, 0.01)  # a hold: one sample
    far = _line(HOME, HOME + np.array([0.0, 0.0, 1000.0]), 2000.0)  # 181 m at most (10 D)
    with pytest.raises(PlanError, match=r"cable \d's length .* m is outside the robot's cable_length_range"):
        check_cable_lengths(model, far, (lo, hi), speed, 0.01)
    fast = _line(HOME, HOME + np.array([0.0, 0.0, 1.0]), 0.05)  # 1 m in 50 ms: 37.5 m/s at mid-way for z
    with pytest.raises(PlanError, match=r"moves at .* m/s, above the robot's max_cable_speed 10 m/s"):
        check_cable_lengths(model, fast, (lo, hi), 10.0, 0.01)


def test_cable_check_samples_every_step_and_at_most_max_samples(cogiro: tuple[Model, object]) -> None:
    """Every ``step`` up to the end (both ends included); a long plan coarser, at most
    ``max_samples`` + 1 poses (a 200 s plan at 100 Hz would block winch_sim's executor for
    seconds)."""
    model, robot = cogiro
    lo_hi = robot.cable_length_range  # type: ignore[attr-defined]

    class Counting:
        def __init__(self, duration: float) -> None:
            self.inner = _line(HOME, HOME + np.array([0.0, 0.1, 0.0]), duration)
            self.times: list[float] = []

        @property
        def duration(self) -> float:
            return self.inner.duration

        def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
            self.times.append(t)
            return self.inner.pose(t)

    short = Counting(0.05)
    check_cable_lengths(model, short, lo_hi, 10.0, 0.01)
    assert short.times == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], abs=1e-15)
    long = Counting(200.0)
    check_cable_lengths(model, long, lo_hi, 10.0, 0.01, max_samples=2000)
    assert len(long.times) == 2001 and long.times[0] == 0.0 and long.times[-1] == 200.0
