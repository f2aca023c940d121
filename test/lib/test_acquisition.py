"""Honest acquisition (issue 13, item 4): ``Tracker.acquire`` states what its uniqueness
covers, and the wide search finds other branches of the geometry and reports ambiguity.

Ground truth from the independent oracles (``test/oracles``): the 50-digit solver confirms
every branch the wide search reports (a second, far rotated equilibrium on CoGiRo at the
paper's start is real), and the float enumeration solvers started inside the stated
uniqueness box find no other feasible configuration there.
"""

from __future__ import annotations

import dataclasses
import pathlib
from typing import Any

import mpmath
import numpy as np
import pytest
import yaml

from cdpr_monitor import acquisition, runner
from cdpr_monitor.interval import Interval
from cdpr_monitor.kinematics import pose_from_unknowns, unknowns_from_pose
from cdpr_monitor.params import ParamsError, configuration_label, load_case, load_tracker
from cdpr_monitor.tracker import Cause, Successor, TrackerSettings
from cdpr_monitor.winch import WinchSegment, length_enclosure
from oracles.mp_reference import load_robot_yaml, mp_lengths, mp_solve_configuration
from oracles.quasi_static import feasible_six_subsets, five_cable_equilibria

ROOT = pathlib.Path(__file__).resolve().parents[2]
PARAMS = ROOT / "params"
DPS = 50


def _start(case_file: str, search: str | None = None) -> tuple[runner.Setup, WinchSegment]:
    case = load_case(PARAMS / case_file)
    if search is not None:
        case = dataclasses.replace(case, tracker=dataclasses.replace(case.tracker, acquisition_search=search))
    setup = runner.build(case)
    seg = next(iter(setup.controller.segments(0.001)))
    setup.tracker.taut = None
    return setup, seg


def _seg_dict(seg: WinchSegment) -> dict[str, Any]:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


def _inside(box: Interval, x: Any) -> bool:
    return all(mpmath.mpf(float(box.lo[i])) <= x[i] <= mpmath.mpf(float(box.hi[i])) for i in range(12))


def test_local_acquisition_states_its_region() -> None:
    setup, seg = _start("paper_case.yaml")
    trk = setup.tracker
    assert trk.acquire(seg, 0.0) == (2, 3, 4, 5, 6, 7)
    acq, region = trk.acquisition, trk.acquisition_region
    assert acq is not None and region is not None
    assert acq.certified and acq.successor == Successor.UNIQUE and acq.cause == Cause.REACQUIRED
    assert region.search == "local" and region.starts == 1 and region.configurations == 28
    assert region.radius == pytest.approx(1e-4) and region.pose_box is not None
    rho_max = float(np.max(np.linalg.norm(setup.model.reference_points, axis=1)))
    assert region.orientation_range == pytest.approx(region.radius / rho_max)
    for text in ("unique within +-1e-04 m", "none of the other 83 6- and 5-cable configurations",
                 "its own pose is unique there", "local search from the pose guess",
                 "other branches farther away not searched"):
        assert text in acq.reason and text in region.statement, text
    # the 50-digit pose of 345678 at t = 0 lies in the stated pose box
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    sol = mp_solve_configuration(robot, acq.after, mp_lengths(_seg_dict(seg), 0.0, DPS),
                                 np.array([1.0, 0.0, 2.0]), np.eye(3), dps=DPS)
    assert _inside(region.pose_box, sol.B_ref)


def test_uniqueness_region_against_the_float_oracles() -> None:
    """Started from poses spread over the stated box (its corners in position and the
    extreme rotations about the platform origin), the independent float solvers find no
    feasible 6- or 5-cable configuration other than the acquired one inside the box."""
    setup, seg = _start("paper_case.yaml")
    trk = setup.tracker
    taut = trk.acquire(seg, 0.0)
    region = trk.acquisition_region
    assert taut is not None and region is not None and region.pose_box is not None
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    rho = [float(v) for v in mp_lengths(_seg_dict(seg), 0.0, DPS)]
    p, rot = pose_from_unknowns(setup.model, trk.guess[:12])
    x0 = np.asarray(trk.guess[:12])
    r, th = region.radius, region.orientation_range
    starts = [(p + r * np.array(d), rot) for d in [(1, 1, 1), (-1, -1, 1), (1, -1, -1), (-1, 1, -1)]]
    for axis in np.eye(3):
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        for sgn in (1.0, -1.0):
            rz = np.eye(3) + np.sin(sgn * th) * k + (1 - np.cos(sgn * th)) * (k @ k)
            starts.append((p, rz @ rot))
    found = 0
    for p0, r0 in starts:
        for sub, ps, rs, *_ in feasible_six_subsets(robot, rho, p0, r0, max_dist=0.05) + five_cable_equilibria(
            robot, rho, p0, r0, max_dist=0.05
        ):
            x = (ps + np.asarray(robot["b"])[list(setup.model.reference)] @ rs.T).reshape(12)
            if np.all(np.abs(x - x0) <= r):
                found += 1
                assert tuple(sub) == taut, f"{configuration_label(sub)} feasible inside the stated box"
    assert found >= len(starts)  # the acquired configuration itself, from every start


def test_exclusion_never_excludes_the_true_configuration() -> None:
    """The interval tests behind the radius can fail: the acquired configuration (feasible at
    the centre) is never excluded, and the Krawczyk test fails on a box holding 2 solutions."""
    setup, seg = _start("paper_case.yaml")
    trk = setup.tracker
    taut = trk.acquire(seg, 0.0)
    assert taut is not None
    model, x = setup.model, np.asarray(trk.guess[:12])
    rho = length_enclosure(seg, 0.0, 0.0)
    directions = acquisition._Directions(model, x, taut)
    for k in range(acquisition.RADIUS_STEPS):
        r = 1e-3 * 10.0**-k
        dist = acquisition.distances_within(model, x, r)
        assert not acquisition.excluded_within(model, taut, x, rho, r, dist, directions), r
        # the closed-form Farkas candidates of the 5-cable subsets hold at the centre
        for j in range(6):
            sub = tuple(c for i, c in enumerate(taut) if i != j)
            assert sub in directions.seeded
    assert acquisition.unique_in_box(model, taut, trk.guess, rho, 1e-6)
    assert not acquisition.unique_in_box(model, taut, trk.guess, rho, 5.0)  # holds its mirror image too


def test_wide_search_reports_branches_as_ambiguity() -> None:
    """CoGiRo at the paper's start: besides 345678 at the pose, the wide search finds feasible
    equilibria rotated by more than 90 degrees; each is confirmed by the 50-digit oracle, and
    nothing is acquired."""
    setup, seg = _start("paper_case.yaml", "wide")
    trk = setup.tracker
    assert trk.acquire(seg, 0.0) is None and trk.taut is None
    acq, region = trk.acquisition, trk.acquisition_region
    assert acq is not None and region is not None
    assert acq.successor == Successor.AMBIGUOUS and not acq.certified and acq.after == ()
    assert region.search == "wide" and region.starts == 12 and region.pose_box is None
    assert acq.reason.startswith(f"ambiguous: {len(region.branches)} feasible solutions found by the wide search")
    assert len(region.branches) >= 2 and set(acq.candidates) == {b.taut for b in region.branches}
    here = [b for b in region.branches if b.rotation_deg < 1.0]
    assert [b.taut for b in here] == [(2, 3, 4, 5, 6, 7)]
    assert max(b.rotation_deg for b in region.branches) > 90.0
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    rho = mp_lengths(_seg_dict(seg), 0.0, DPS)
    for b in region.branches:
        p, rot = pose_from_unknowns(setup.model, b.z[:12])
        sol = mp_solve_configuration(robot, b.taut, rho, p, rot, dps=DPS)
        assert _inside(b.box, sol.B_ref), b.describe()
        assert all(t > 0 for t in sol.tensions.values()), b.describe()
        assert all(sol.margins[c] > 0 for c in range(8) if c not in b.taut), b.describe()
        assert np.linalg.det(sol.R_float()) > 0.0


def test_wide_search_acquires_when_one_branch_is_found() -> None:
    setup, seg = _start("case_robocrane.yaml", "wide")
    trk = setup.tracker
    assert trk.acquire(seg, 0.0) == (0, 1, 2, 3, 4, 5)
    acq, region = trk.acquisition, trk.acquisition_region
    assert acq is not None and region is not None and acq.certified
    assert len(region.branches) == 1 and region.radius == pytest.approx(1e-3)
    assert "wide search from 12 starts" in acq.reason and "not a proof that none exists" in acq.reason


def test_mirror_images_are_recognised() -> None:
    setup, _ = _start("paper_case.yaml")
    model = setup.model
    x = unknowns_from_pose(model, np.array([1.0, 0.0, 2.0]), np.eye(3))
    mirror = x.reshape(4, 3) * np.array([1.0, 1.0, -1.0])
    tiny = 1e-9
    assert acquisition.proper(model, Interval(x - tiny, x + tiny)) is True
    assert acquisition.proper(model, Interval(mirror.ravel() - tiny, mirror.ravel() + tiny)) is False
    assert acquisition.proper(model, Interval(x - 10.0, x + 10.0)) is None


def test_search_settings(tmp_path: pathlib.Path) -> None:
    trk = load_tracker(PARAMS / "tracker.yaml")
    assert (trk.acquisition_search, trk.acquisition_yaw_step) == ("local", 30.0)
    settings = TrackerSettings.from_params(trk)
    assert (settings.acquisition_search, settings.acquisition_yaw_step) == ("local", 30.0)
    for key, value, text in (("acquisition_search", "global", "unsupported value 'global'"),
                             ("acquisition_yaw_step", 0.0, "expected a positive number"),
                             ("acquisition_yaw_step", 200.0, "expected an angle in (0, 180] deg")):
        path = tmp_path / "tracker.yaml"
        path.write_text(yaml.safe_dump({"tracker": {key: value}}))
        with pytest.raises(ParamsError) as info:
            load_tracker(path)
        assert f"key 'tracker.{key}'" in str(info.value) and text in str(info.value), str(info.value)
    setup, seg = _start("paper_case.yaml")
    with pytest.raises(ValueError, match="acquisition search 'everywhere'"):
        setup.tracker.acquire(seg, 0.0, "everywhere")


def test_cli_acquire(capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from cdpr_monitor import cli

    assert cli.main(["acquire", "--search", "wide", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["acquired"] is None and out["successor"] == "AMBIGUOUS" and len(out["branches"]) >= 2
    assert cli.main(["acquire", "--params", str(PARAMS / "case_robocrane.yaml")]) == 0
    text = capsys.readouterr().out
    assert "local search: acquired 123456 (certified True)" in text and "unique within +-1e-03 m" in text


# --------------------------------------------------------------------------- lost track under bounds


@pytest.fixture(scope="module")
def circle_at_4553() -> tuple[runner.Setup, np.ndarray, WinchSegment]:
    """The exact tracker on the paper's circle up to segment 4553 (t = 4.553 s, 345678), its
    pose guess there, and that segment."""
    setup = runner.build(load_case())
    for seg in setup.controller.segments(4.554):
        if seg.sequence == 4553:
            return setup, setup.tracker.guess.copy(), seg
        setup.tracker.process(seg)
    raise AssertionError("segment 4553 not reached")


@pytest.mark.parametrize("stale", [False, True])
def test_far_branch_not_taken(circle_at_4553: tuple[runner.Setup, np.ndarray, WinchSegment], stale: bool) -> None:
    """Measured input (1e-6 m, 2e-3 m/s, t_a +-5 %): the robot's configuration 345678 is not
    decidable, but a 5-cable equilibrium about 2 m away is certified FEASIBLE.  The local
    search does not take it (the robot does not jump): nothing acquired, the branch named,
    from the pose guess at the robot's pose and from one 1 m off (a guess gone stale)."""
    _, guess, seg = circle_at_4553
    bounded = seg.with_bounds(1e-6, 2e-3, 0.05)
    trk = runner.build(load_case()).tracker
    g = np.array(guess)
    if stale:
        g[0:12:3] += 0.85
        g[1:12:3] -= 0.95
    trk.taut, trk.guess = None, g
    assert trk.acquire(bounded, 0.0) is None
    ev = trk.acquisition
    assert ev is not None and not ev.certified and ev.after == ()
    assert "another equilibrium branch of these lengths, not taken" in ev.reason, ev.reason
    far = ev.reason.rsplit(": ", 1)[1]
    label, _, dist = far.split(",")[0].partition(" at ")
    assert len(label) == 5 and float(dist.split()[0]) > 1.0, far
    # with the exact segment the robot's configuration is acquired at once
    trk.taut, trk.guess = None, np.array(guess)
    assert trk.acquire(seg, 0.0) == (2, 3, 4, 5, 6, 7)


def test_lost_track_follows_the_pose_with_backoff() -> None:
    """Measured input (1e-7 m, 2e-4 m/s, t_a +-5 %) on the paper's first 0.45 s: the track is
    lost for a stretch; the pose guess keeps within 1 cm of the exact run's pose there, the
    acquisition attempts come after 1, 2, 4, 8, 16, 16, ... segments, and the configuration
    re-acquired is the exact run's."""
    case = load_case()
    exact = runner.build(case)
    trk = runner.build(case).tracker
    lost: list[int] = []
    attempts: list[int] = []
    reacquired: list[tuple[int, ...]] = []
    off = 0.0
    for seg in exact.controller.segments(0.45):
        exact.tracker.process(seg)
        was_lost = trk.taut is None
        rep = trk.process(seg.with_bounds(1e-7, 2e-4, 0.05))
        if was_lost:
            lost.append(seg.sequence)
            if "acquisition attempts failed, the next in" not in rep.reason:
                attempts.append(seg.sequence)
        elif len(attempts) < 8:
            attempts = []  # the attempts of the longest lost stretch are kept
            if trk.taut is None:  # still lost: the followed guess against the exact pose
                off = max(off, float(np.max(np.abs(np.asarray(trk.guess[:12]) - exact.tracker.guess[:12]))))
        reacquired += [ev.after for ev in rep.events if ev.cause == Cause.REACQUIRED and ev.after]
    # the guess moves at the attempts only: at most 16 segments of the platform's motion
    # behind (about 0.3 mm per segment here), against 1.3 m for a guess left where the track was lost
    assert len(lost) >= 100 and off < 1e-2, (len(lost), off)
    gaps = np.diff(attempts).tolist()
    assert gaps[:5] == [1, 2, 4, 8, 16] and set(gaps[5:]) <= {16}, gaps
    assert reacquired and reacquired[-1] == exact.tracker.taut


def test_backoff_of_one_tries_every_segment() -> None:
    settings = load_tracker(PARAMS / "tracker.yaml")
    assert (settings.acquisition_backoff, settings.acquisition_reach) == (16, 0.05)
    case = load_case()
    case = dataclasses.replace(case, tracker=dataclasses.replace(case.tracker, acquisition_backoff=1))
    trk = runner.build(case).tracker
    assert trk.settings.acquisition_backoff == 1
    waits = 0
    for seg in runner.build(case).controller.segments(0.3):
        waits += "acquisition attempts failed, the next in" in trk.process(seg.with_bounds(1e-7, 2e-4, 0.05)).reason
    assert waits == 0
