"""Trajectory files as users write them (issue 21, item 1): the kinds waypoints (holds, straight
lines, quaternion or roll-pitch-yaw, given derivatives), csv (timed poses) and the caspr hook;
their one-line errors naming the file and the row or key; the check against the robot's cable
length range; check_start; the circle unchanged; the shipped examples run with `track`."""

from __future__ import annotations

import json
import math
import pathlib
import subprocess
import sys
import types

import numpy as np
import pytest
import yaml

from cdpr_monitor import params, runner
from cdpr_monitor.kinematics import quaternion_from_rotation, rotation_from_rpy
from cdpr_monitor.params import ParamsError, load_case, load_robot, load_trajectory
from cdpr_monitor.posetable import PoseTable, read_pose_csv
from cdpr_monitor.trajectory import CircleTrajectory, StartError, check_start, trajectory_from_params
from cdpr_monitor.waypoints import WaypointTrajectory, rotation_log

PARAMS = pathlib.Path(__file__).resolve().parents[2] / "params"
STATE = {"configuration": [3, 4, 5, 6, 7, 8], "extra_length": {1: 0.05, 2: 0.05}}


def _yaml(tmp: pathlib.Path, trajectory: dict, name: str = "traj.yaml") -> pathlib.Path:
    path = tmp / name
    path.write_text(yaml.safe_dump({"trajectory": trajectory, "initial_state": STATE}))
    return path


def _csv(tmp: pathlib.Path, text: str, name: str = "poses.csv") -> pathlib.Path:
    path = tmp / name
    path.write_text(text)
    return path


WAYPOINTS = [
    {"t": 0.0, "position": [1.0, 0.0, 2.0]},
    {"hold": 0.5},
    {"t": 2.0, "position": [0.5, 0.2, 1.8], "rpy": [0.0, 0.0, 0.3]},
    {"dt": 1.0, "position": [0.0, 0.0, 2.0], "quaternion": [0.0, 0.0, 0.0, 1.0],
     "velocity": [0.0, 0.0, 0.0]},
]


# -- the kinds ---------------------------------------------------------------------------------


def test_shipped_examples_load_with_their_kinds() -> None:
    case = load_case(PARAMS / "case_pick_place.yaml")
    traj = case.trajectory
    assert traj.kind == "waypoints" and traj.derivatives == "given" and traj.table is not None
    assert traj.duration == pytest.approx(traj.table.times[-1]) and traj.duration > 5.0
    assert any("(hold)" in r for r in traj.table.rows)
    built = trajectory_from_params(traj, case.robot)
    assert isinstance(built, WaypointTrajectory) and built.duration == traj.duration
    p, r = built.pose(0.0)
    np.testing.assert_array_equal(p, [1.0, 0.0, 2.0])
    np.testing.assert_array_equal(r, np.eye(3))
    csv_case = load_case(PARAMS / "case_figure_eight.yaml")
    assert csv_case.trajectory.kind == "csv" and csv_case.trajectory.derivatives == "estimated"
    assert len(csv_case.trajectory.table) == 161 and csv_case.trajectory.duration == 8.0
    assert pathlib.Path(csv_case.trajectory.file).name == "trajectory_figure_eight.csv"


def test_waypoints_holds_lines_and_orientations(tmp_path: pathlib.Path) -> None:
    traj, _ = load_trajectory(_yaml(tmp_path, {"kind": "waypoints", "waypoints": WAYPOINTS}), 8)
    assert traj.duration == 3.0
    np.testing.assert_array_equal(traj.table.times, [0.0, 0.5, 2.0, 3.0])
    built = trajectory_from_params(traj)
    # the hold: still at the first waypoint for 0.5 s
    for t in np.linspace(0.0, 0.5, 11):
        p, r = built.pose(float(t))
        np.testing.assert_allclose(p, [1.0, 0.0, 2.0], atol=1e-15)
        np.testing.assert_allclose(r, np.eye(3), atol=1e-15)
    # between two still waypoints: the straight line, the orientation turning about one axis
    a, b = np.array([1.0, 0.0, 2.0]), np.array([0.5, 0.2, 1.8])
    axis = None
    for t in np.linspace(0.5, 2.0, 13)[1:-1]:
        p, r = built.pose(float(t))
        assert np.linalg.norm(np.cross(p - a, b - a)) < 1e-12
        phi = rotation_log(r)
        assert np.linalg.norm(phi[:2]) < 1e-12 and 0.0 < phi[2] < 0.3  # about z, on the way to yaw 0.3
        axis = phi
    assert axis is not None
    np.testing.assert_allclose(built.pose(2.0)[1], rotation_from_rpy(np.array([0.0, 0.0, 0.3])), atol=1e-14)
    # the last waypoint's quaternion is the identity again
    np.testing.assert_allclose(built.pose(3.0)[1], np.eye(3), atol=1e-14)
    np.testing.assert_allclose(built.pose(9.0)[0], [0.0, 0.0, 2.0], atol=1e-15)


def test_csv_with_estimated_derivatives_follows_a_smooth_path(tmp_path: pathlib.Path) -> None:
    def path(t: float) -> tuple[np.ndarray, np.ndarray]:
        u = t / 4.0
        s = 10 * u**3 - 15 * u**4 + 6 * u**5
        return (np.array([1.0 - 0.5 * s, 0.3 * math.sin(math.pi * s), 2.0]),
                rotation_from_rpy(np.array([0.0, 0.05 * math.sin(math.pi * s), 0.4 * s])))

    rows = ["# a smooth path sampled at 10 Hz", "t,x,y,z,qx,qy,qz,qw"]
    for k in range(41):
        t = 0.1 * k
        p, r = path(t)
        rows.append(",".join(f"{v:.17g}" for v in (10.0 + t, *p, *quaternion_from_rotation(r))))
    csv = _csv(tmp_path, "\n".join(rows) + "\n")
    traj, _ = load_trajectory(_yaml(tmp_path, {"kind": "csv", "file": csv.name}), 8)
    assert traj.duration == pytest.approx(4.0)  # times shifted to start at 0
    assert traj.table.rows[0] == "line 3"
    built = trajectory_from_params(traj)
    for t in np.linspace(0.0, 4.0, 97):
        p, r = built.pose(float(t))
        q, s = path(float(t))
        assert np.linalg.norm(p - q) < 2e-3, t
        assert np.linalg.norm(rotation_log(s.T @ r)) < 2e-3, t
    # estimated velocities are the path's at interior rows (within the differences' error)
    v, _ = built.velocity(2.0)
    h = 1e-6
    np.testing.assert_allclose(v, (path(2.0 + h)[0] - path(2.0 - h)[0]) / (2 * h), atol=2e-2)
    # "given" makes every row a stop
    stops = trajectory_from_params(params.TrajectoryParams(**{**traj.__dict__, "derivatives": "given"}))
    assert np.linalg.norm(stops.velocity(2.0)[0]) < 1e-12


def test_csv_rpy_columns_velocities_and_a_hold_without_overshoot(tmp_path: pathlib.Path) -> None:
    csv = _csv(tmp_path, "t, x, y, z, roll, pitch, yaw, vx, vy, vz\n"
               "0, 1, 0, 2, 0, 0, 0, 0, 0, 0\n"
               "1, 0.8, 0, 2, 0, 0, 0.1, -0.2, 0, 0\n"
               "2, 0.6, 0, 2, 0, 0, 0.2, 0, 0, 0\n"
               "3, 0.6, 0, 2, 0, 0, 0.2, 0, 0, 0\n"
               "4, 0.6, 0.3, 2, 0, 0, 0.2, 0, 0, 0\n")
    table = read_pose_csv(csv)
    assert table.velocities is not None and table.accelerations is None
    np.testing.assert_array_equal(table.velocities[1], [-0.2, 0.0, 0.0])
    built = table.trajectory("estimated")
    np.testing.assert_allclose(built.velocity(1.0)[0], [-0.2, 0.0, 0.0], atol=1e-15)
    for t in np.linspace(2.0, 3.0, 11):  # the hold (two equal rows) stays still, orientation included
        p, r = built.pose(float(t))
        np.testing.assert_allclose(p, [0.6, 0.0, 2.0], atol=1e-12)
        np.testing.assert_allclose(r, rotation_from_rpy(np.array([0.0, 0.0, 0.2])), atol=1e-12)
    # no overshoot: yaw between 0 and 0.2 all along
    for t in np.linspace(0.0, 4.0, 81):
        yaw = rotation_log(built.pose(float(t))[1])[2]
        assert -1e-12 <= yaw <= 0.2 + 1e-12


def test_circle_is_built_as_before() -> None:
    case = load_case()
    built = trajectory_from_params(case.trajectory, case.robot)
    own = CircleTrajectory.from_params(case.trajectory)
    assert isinstance(built, CircleTrajectory) and built.duration == 20.0
    for t in np.linspace(-1.0, 21.0, 45):
        for a, b in zip(built.pose(float(t)), own.pose(float(t))):
            np.testing.assert_array_equal(a, b)
    assert isinstance(runner.build(case).trajectory, CircleTrajectory)


# -- errors --------------------------------------------------------------------------------------


YAML_ERRORS = [
    ("not increasing", [{"t": 0.0, "position": [1, 0, 2]}, {"t": 2.0, "position": [1, 0, 1.5]},
                        {"t": 1.5, "position": [1, 0, 2]}],
     "key 'trajectory.waypoints[2].t': times not increasing: 1.5 s after 2 s"),
    ("hold then earlier t", [{"t": 0.0, "position": [1, 0, 2]}, {"hold": 2.0}, {"t": 1.0, "position": [1, 0, 1.5]}],
     "key 'trajectory.waypoints[2].t': times not increasing: 1 s after 2 s (key 'trajectory.waypoints[1]' (hold))"),
    ("quaternion", [{"t": 0.0, "position": [1, 0, 2]}, {"t": 1.0, "position": [1, 0, 2], "quaternion": [0, 0, 0.5, 1]}],
     "key 'trajectory.waypoints[1].quaternion': quaternion [x, y, z, w] (0, 0, 0.5, 1) is not of unit norm"),
    ("one point", [{"t": 0.0, "position": [1, 0, 2]}],
     "key 'trajectory.waypoints': fewer than two points (1)"),
    ("non-finite", [{"t": 0.0, "position": [1, 0, 2]}, {"t": 1.0, "position": [1, float("nan"), 2]}],
     "key 'trajectory.waypoints[1].position[1]': expected a finite number"),
    ("unknown key", [{"t": 0.0, "position": [1, 0, 2]}, {"t": 1.0, "position": [1, 0, 2], "yaw": 1.0}],
     "key 'trajectory.waypoints[1].yaw': unknown key"),
    ("hold first", [{"hold": 1.0}, {"t": 1.0, "position": [1, 0, 2]}],
     "key 'trajectory.waypoints[0]': a hold needs a waypoint before it"),
    ("hold moving", [{"t": 0.0, "position": [1, 0, 2]}, {"t": 1.0, "position": [1, 0, 2], "velocity": [0.1, 0, 0]},
                     {"hold": 1.0}, {"t": 3.0, "position": [1, 0, 2]}],
     "key 'trajectory.waypoints[2]': a hold needs the waypoint before it at rest (key 'trajectory.waypoints[1]' "
     "has a non-zero velocity)"),
    ("t and dt", [{"t": 0.0, "position": [1, 0, 2]}, {"t": 1.0, "dt": 1.0, "position": [1, 0, 2]}],
     "key 'trajectory.waypoints[1].dt': give t (s from the start) or dt"),
    ("first not at 0", [{"t": 1.0, "position": [1, 0, 2]}, {"t": 2.0, "position": [1, 0, 2]}],
     "key 'trajectory.waypoints[0].t': the first waypoint must be at t = 0 s, not 1 s"),
    ("no time", [{"t": 0.0, "position": [1, 0, 2]}, {"position": [1, 0, 2]}],
     "key 'trajectory.waypoints[1].t': missing key"),
    ("both orientations", [{"t": 0.0, "position": [1, 0, 2], "rpy": [0, 0, 0], "quaternion": [0, 0, 0, 1]},
                           {"t": 1.0, "position": [1, 0, 2]}],
     "key 'trajectory.waypoints[0].rpy': give quaternion [x, y, z, w] or rpy"),
]


@pytest.mark.parametrize(("label", "waypoints", "message"), YAML_ERRORS, ids=[e[0] for e in YAML_ERRORS])
def test_waypoint_errors_name_the_file_and_key(tmp_path: pathlib.Path, label: str, waypoints: list,
                                               message: str) -> None:
    path = _yaml(tmp_path, {"kind": "waypoints", "waypoints": waypoints})
    with pytest.raises(ParamsError) as err:
        load_trajectory(path, 8)
    text = str(err.value)
    assert text.startswith(f"{path}: ") and message in text, text
    assert "\n" not in text


def test_kind_specific_keys_and_derivatives(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ParamsError, match=r"key 'trajectory.radius': unknown key"):
        load_trajectory(_yaml(tmp_path, {"kind": "waypoints", "waypoints": WAYPOINTS, "radius": 1.0}), 8)
    with pytest.raises(ParamsError, match=r"key 'trajectory.derivatives': unsupported value 'spline'"):
        load_trajectory(_yaml(tmp_path, {"kind": "waypoints", "waypoints": WAYPOINTS, "derivatives": "spline"}), 8)
    with pytest.raises(ParamsError, match=r"key 'trajectory.file': file not found"):
        load_trajectory(_yaml(tmp_path, {"kind": "csv", "file": "missing.csv"}), 8)
    with pytest.raises(ParamsError, match=r"key 'trajectory.kind': unsupported value 'spline' \(supported: circle, "
                                          r"waypoints, csv, caspr\)"):
        load_trajectory(_yaml(tmp_path, {"kind": "spline"}), 8)


GOOD_ROWS = "0,1,0,2,0,0,0,1\n1,1,0,1.5,0,0,0,1\n"
CSV_ERRORS = [
    ("missing column", "t,x,y,qx,qy,qz,qw\n0,1,0,0,0,0,1\n1,1,0,0,0,0,1\n",
     "line 1 (header): missing column 'z'"),
    ("extra column", "t,x,y,z,qx,qy,qz,qw,speed\n0,1,0,2,0,0,0,1,0\n1,1,0,2,0,0,0,1,0\n",
     "line 1 (header): extra column 'speed'"),
    ("partial group", "t,x,y,z,qx,qy,qz,qw,vx,vy\n0,1,0,2,0,0,0,1,0,0\n1,1,0,2,0,0,0,1,0,0\n",
     "line 1 (header): missing column 'vz' (the velocity columns vx, vy, vz come together)"),
    ("no orientation", "t,x,y,z\n0,1,0,2\n1,1,0,2\n", "line 1 (header): no orientation column groups"),
    ("two orientations", "t,x,y,z,qx,qy,qz,qw,roll,pitch,yaw\n0,1,0,2,0,0,0,1,0,0,0\n1,1,0,2,0,0,0,1,0,0,0\n",
     "line 1 (header): two orientation column groups"),
    ("row width", "t,x,y,z,qx,qy,qz,qw\n" + GOOD_ROWS + "2,1,0,2,0,0,1\n",
     "line 4: 7 values, the header has 8 columns"),
    ("not a number", "t,x,y,z,qx,qy,qz,qw\n" + GOOD_ROWS + "2,1,zero,2,0,0,0,1\n",
     "line 4: column 'y': not a number: 'zero'"),
    ("non-finite", "t,x,y,z,qx,qy,qz,qw\n" + GOOD_ROWS + "2,1,0,inf,0,0,0,1\n",
     "line 4: column 'z': not a finite number (inf)"),
    ("not increasing", "t,x,y,z,qx,qy,qz,qw\n# comment\n" + GOOD_ROWS + "1,1,0,2,0,0,0,1\n",
     "line 5: times not increasing: 1 s after 1 s (line 4)"),
    ("quaternion", "t,x,y,z,qx,qy,qz,qw\n" + GOOD_ROWS + "2,1,0,2,0,0,0.1,0.9\n",
     "line 4: quaternion (qx, qy, qz, qw) (0, 0, 0.1, 0.9) is not of unit norm"),
    ("one row", "t,x,y,z,qx,qy,qz,qw\n0,1,0,2,0,0,0,1\n", "fewer than two rows (1)"),
    ("empty", "# nothing\n\n", "no header line"),
]


@pytest.mark.parametrize(("label", "text", "message"), CSV_ERRORS, ids=[e[0] for e in CSV_ERRORS])
def test_csv_errors_name_the_file_and_line(tmp_path: pathlib.Path, label: str, text: str, message: str) -> None:
    csv = _csv(tmp_path, text)
    path = _yaml(tmp_path, {"kind": "csv", "file": csv.name})
    with pytest.raises(ParamsError) as err:
        load_trajectory(path, 8)
    text = str(err.value)
    assert text.startswith(f"{csv}: ") and message in text and f"(trajectory file {path})" in text, text
    assert "\n" not in text


def test_pose_outside_the_cable_length_range_names_the_row_and_cable(tmp_path: pathlib.Path) -> None:
    robot = yaml.safe_load((PARAMS / "cogiro.yaml").read_text())
    robot["robot"]["cable_length_range"] = [0.5, 12.0]
    robot_file = tmp_path / "robot.yaml"
    robot_file.write_text(yaml.safe_dump(robot))
    far = [{"t": 0.0, "position": [1.0, 0.0, 2.0]}, {"t": 2.0, "position": [5.5, 4.0, 2.0]},
           {"t": 4.0, "position": [1.0, 0.0, 2.0]}]
    traj_file = _yaml(tmp_path, {"kind": "waypoints", "waypoints": far})
    with pytest.raises(ParamsError) as err:
        load_trajectory(traj_file, 8, load_robot(robot_file))
    text = str(err.value)
    assert text.startswith(f"{traj_file}: key 'trajectory.waypoints[1]': the pose at t = 2 s") and \
        "cable 1 would be 16.2854 m long" in text and "outside the cable length range (0.5, 12] m" in text, text
    csv = _csv(tmp_path, "t,x,y,z,roll,pitch,yaw\n0,1,0,2,0,0,0\n1,1,0,2,0,0,0\n2,5.5,4,2,0,0,0\n")
    csv_traj = _yaml(tmp_path, {"kind": "csv", "file": csv.name}, "csv.yaml")
    case = tmp_path / "case.yaml"
    case.write_text(yaml.safe_dump({"case": {"name": "far", "robot": str(robot_file),
                                             "controller": str(PARAMS / "controller.yaml"),
                                             "trajectory": str(csv_traj), "tracker": str(PARAMS / "tracker.yaml")}}))
    with pytest.raises(ParamsError, match=rf"^{csv}: line 4: the pose at t = 2 s.*cable 1 would be"):
        load_case(case)
    # the same trajectory within the range loads, and the node path (trajectory_from_params) checks too
    traj, _ = load_trajectory(csv_traj, 8)
    with pytest.raises(ParamsError, match="line 4"):
        trajectory_from_params(traj, load_robot(robot_file))
    trajectory_from_params(traj, load_robot(PARAMS / "cogiro.yaml"))


# -- the caspr hook --------------------------------------------------------------------------------


def test_caspr_kind_without_the_caspr_module(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "cdpr_monitor.caspr", None)  # an installation without it
    xml = tmp_path / "traj.xml"
    xml.write_text("<trajectories/>")
    path = _yaml(tmp_path, {"kind": "caspr", "file": xml.name, "trajectory_id": "traj_1"})
    with pytest.raises(ParamsError, match=rf"^{path}: key 'trajectory.kind': caspr trajectories need "
                                          r"cdpr_monitor.caspr"):
        load_trajectory(path, 8)


def test_caspr_kind_dispatches_to_load_caspr_trajectory(tmp_path: pathlib.Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    fake_traj = WaypointTrajectory.through(np.array([0.0, 2.5]), np.array([[1.0, 0.0, 2.0], [0.5, 0.0, 2.0]]),
                                           np.stack([np.eye(3)] * 2))

    def load_caspr_trajectory(path: object, trajectory_id: str) -> WaypointTrajectory:
        calls.append((pathlib.Path(str(path)), trajectory_id))
        if trajectory_id == "bad":
            raise ValueError("no trajectory 'bad' in the file")
        return fake_traj

    fake = types.ModuleType("cdpr_monitor.caspr")
    fake.load_caspr_trajectory = load_caspr_trajectory  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "cdpr_monitor.caspr", fake)
    sub = tmp_path / "caspr"
    sub.mkdir()
    xml = sub / "traj.xml"
    xml.write_text("<trajectories/>")
    path = _yaml(tmp_path, {"kind": "caspr", "file": "caspr/traj.xml", "trajectory_id": "traj_1"})
    traj, _ = load_trajectory(path, 8, load_robot(PARAMS / "cogiro.yaml"))
    assert calls[0] == (xml, "traj_1")
    assert traj.kind == "caspr" and traj.duration == 2.5 and traj.trajectory_id == "traj_1"
    assert trajectory_from_params(traj) is fake_traj
    bad = _yaml(tmp_path, {"kind": "caspr", "file": "caspr/traj.xml", "trajectory_id": "bad"}, "bad.yaml")
    with pytest.raises(ParamsError, match=rf"^{bad}: key 'trajectory.file': .*traj.xml: trajectory 'bad': no "
                                          r"trajectory 'bad'"):
        load_trajectory(bad, 8)


# -- check_start ---------------------------------------------------------------------------------


def test_check_start_says_how_far_and_what_is_assumed() -> None:
    traj = trajectory_from_params(load_case(PARAMS / "case_pick_place.yaml").trajectory)
    near = check_start(traj, np.array([1.0, 0.0, 2.003]), np.eye(3), 0.01)
    assert near.within and near.distance == pytest.approx(0.003) and near.angle == 0.0
    assert "0.003 m and 0 deg from the current pose (1, 0, 2.003) m" in near.message
    assert "assumed to start from the current pose" in near.message
    assert near.require() is near
    turned = rotation_from_rpy(np.array([0.0, 0.0, 0.05]))
    far = check_start(traj, np.array([0.7, 0.4, 2.0]), turned, 0.01)
    assert not far.within and far.distance == pytest.approx(0.5) and far.angle == pytest.approx(0.05)
    assert "the trajectory starts at (1, 0, 2) m, 0.5 m and 2.86 deg from the current pose" in far.message
    assert "the plan assumes the platform at its first pose at t = 0" in far.message
    with pytest.raises(StartError, match="too far"):
        far.require()
    assert not check_start(traj, np.array([1.0, 0.0, 2.0]), turned, 0.01).within  # the angle alone
    assert check_start(traj, np.array([1.0, 0.0, 2.0]), turned, 0.01, angle_tolerance=0.06).within
    with pytest.raises(ValueError, match="tolerances"):
        check_start(traj, np.zeros(3), np.eye(3), -1.0)


def test_pose_table_checks_its_points() -> None:
    rot = np.stack([np.eye(3)] * 2)
    with pytest.raises(ValueError, match="fewer than two points"):
        PoseTable.checked(np.array([0.0]), np.zeros((1, 3)), rot[:1], ("a",), "src")
    with pytest.raises(ValueError, match="src: b: velocity not finite"):
        PoseTable.checked(np.array([0.0, 1.0]), np.zeros((2, 3)), rot, ("a", "b"), "src",
                          velocities=np.array([[0.0, 0, 0], [math.nan, 0, 0]]))


# -- the examples run ------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("case", ["case_pick_place.yaml", "case_figure_eight.yaml"])
def test_track_runs_the_examples(case: str, venv_dir: pathlib.Path) -> None:
    out = subprocess.run([str(venv_dir / "bin" / "cdpr-monitor"), "track", "--params", str(PARAMS / case),
                          "--duration", "0.3", "--json"], capture_output=True, text=True, timeout=300, check=True)
    res = json.loads(out.stdout)
    assert res["simulated_seconds"] == pytest.approx(0.3)
    assert res["declared_start"]["proved"] and res["initial_configuration"] == "345678"
    assert len(res["events"]) >= 4 and all(e["certified"] for e in res["events"])
    assert res["status_counts"] == {"FEASIBLE": 300}
