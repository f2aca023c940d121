"""Tests of cdpr_monitor.params: shipped files, validation errors, configuration labels."""

from __future__ import annotations

import copy
import pathlib
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import yaml

from cdpr_monitor import params as P
from cdpr_monitor.params import (
    ParamsError,
    configuration_label,
    load_case,
    load_controller,
    load_robot,
    load_tracker,
    load_trajectory,
    parse_configuration,
)

REPO = pathlib.Path(__file__).resolve().parents[2]
PARAMS = REPO / "params"
BAD = pathlib.Path(__file__).resolve().parents[1] / "data" / "bad_params"

COGIRO_A = [
    (-7.1775, -5.4361, 5.3911),
    (-7.4594, -5.1504, 5.3999),
    (-7.3911, 5.1940, 5.3976),
    (-7.1026, 5.4753, 5.4094),
    (7.2398, 5.3759, 5.4093),
    (7.5208, 5.0851, 5.4200),
    (7.4461, -5.2539, 5.3874),
    (7.1608, -5.5342, 5.3973),
]
COGIRO_B = [
    (0.5032, -0.4928, 0.0000),
    (-0.5097, 0.3508, 0.9976),
    (-0.5032, -0.2700, 0.0000),
    (0.4960, 0.3561, 0.9996),
    (-0.5032, 0.4928, 0.0000),
    (0.4998, -0.3404, 0.9991),
    (0.5021, 0.2750, -0.0007),
    (-0.5045, -0.3463, 0.9976),
]


# --------------------------------------------------------------------------- shipped files


def test_cogiro_values() -> None:
    robot = load_robot(PARAMS / "cogiro.yaml")
    assert robot.n_cables == 8
    assert robot.name == "cogiro"
    assert "SCDM/spatial_manipulators/CoGiRo" in robot.source
    assert "Gouttefarde" in robot.source and "31(2)" in robot.source
    np.testing.assert_array_equal(robot.exit_points, COGIRO_A)
    np.testing.assert_array_equal(robot.attachment_points, COGIRO_B)
    np.testing.assert_array_equal(robot.exit_points[0], (-7.1775, -5.4361, 5.3911))
    assert robot.platform_mass == 91.058
    np.testing.assert_array_equal(robot.centre_of_mass, (-0.034, -0.013, 0.264))
    np.testing.assert_array_equal(robot.gravity, (0.0, 0.0, -9.81))
    assert robot.reference_indices == (0, 1, 2, 3)
    assert robot.tension_limits == (100.0, 5000.0)
    np.testing.assert_array_equal(robot.home_position, (0.0, 0.0, 2.0))
    assert robot.path.endswith("cogiro.yaml")


def test_arrays_are_read_only() -> None:
    robot = load_robot(PARAMS / "cogiro.yaml")
    for arr in (
        robot.exit_points,
        robot.attachment_points,
        robot.centre_of_mass,
        robot.gravity,
    ):
        with pytest.raises(ValueError):
            arr[0] = 1.0
    with pytest.raises(AttributeError):
        robot.platform_mass = 1.0  # type: ignore[misc]


def test_controller_values() -> None:
    ctl = load_controller(PARAMS / "controller.yaml")
    assert (ctl.gain, ctl.actuator_time_constant) == (35.0, 0.005)
    assert (ctl.outer_period, ctl.inner_period, ctl.inner_per_outer) == (
        0.010,
        0.001,
        10,
    )


def test_trajectory_values() -> None:
    traj, state = load_trajectory(PARAMS / "trajectory_circle.yaml", 8)
    assert (traj.kind, traj.timing) == ("circle", "constant_speed")
    np.testing.assert_array_equal(traj.centre, (0.0, 0.0, 2.0))
    assert (traj.radius, traj.duration, traj.start_angle) == (1.0, 20.0, 0.0)
    np.testing.assert_array_equal(traj.orientation_rpy, (0.0, 0.0, 0.0))
    assert state.configuration == (2, 3, 4, 5, 6, 7)
    assert configuration_label(state.configuration) == "345678"
    np.testing.assert_array_equal(state.extra_length, [0.05, 0.05, 0, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(state.actuator_velocity, np.zeros(8))


def test_tracker_values_and_defaults(tmp_path: pathlib.Path) -> None:
    trk = load_tracker(PARAMS / "tracker.yaml")
    assert trk.epsilon == 1.0e-9
    assert (trk.max_subdivision_depth, trk.krawczyk_inflation) == (40, 2.0)
    assert (trk.max_certifications, trk.near_taut_tolerance, trk.successor_probe) == (1000, 1.0e-8, 0.0)
    empty = tmp_path / "tracker.yaml"
    empty.write_text("tracker: {}\n")
    dflt = load_tracker(empty)
    assert (dflt.epsilon, dflt.max_subdivision_depth, dflt.max_certifications, dflt.near_taut_tolerance) == (
        1.0e-9,
        40,
        1000,
        1.0e-8,
    )


def test_tracker_settings_defaults_match_the_file() -> None:
    # one set of defaults: the library's TrackerSettings and params/tracker.yaml agree
    from cdpr_monitor.tracker import TrackerSettings

    assert TrackerSettings.from_params(load_tracker(PARAMS / "tracker.yaml")) == TrackerSettings()


def test_paper_case_default() -> None:
    case = load_case()
    assert case.robot.n_cables == 8
    assert case.controller.inner_per_outer == 10
    assert case.initial_state.configuration == (2, 3, 4, 5, 6, 7)
    assert pathlib.Path(case.path).name == "paper_case.yaml"
    assert load_case(PARAMS / "paper_case.yaml").name == case.name


def test_default_params_dir_env(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(P.PARAMS_ENV_VAR, raising=False)
    assert P.default_params_dir().resolve() == PARAMS.resolve()
    monkeypatch.setenv(P.PARAMS_ENV_VAR, str(tmp_path))
    assert P.default_params_dir() == tmp_path
    monkeypatch.setenv(P.PARAMS_ENV_VAR, str(tmp_path / "missing"))
    with pytest.raises(ParamsError, match=P.PARAMS_ENV_VAR):
        P.default_params_dir()


def _wrench_matrix(robot: P.RobotParams, position: np.ndarray) -> np.ndarray:
    """6 x m wrench matrix at the given position, identity orientation."""
    cables = robot.exit_points - (position + robot.attachment_points)
    units = cables / np.linalg.norm(cables, axis=1)[:, None]
    return np.vstack([units.T, np.cross(robot.attachment_points, units).T])


def _gravity_wrench(robot: P.RobotParams) -> np.ndarray:
    weight = robot.platform_mass * robot.gravity
    return np.concatenate([weight, np.cross(robot.centre_of_mass, weight)])


def test_robot_6cable_positive_tensions_at_home() -> None:
    robot = load_robot(PARAMS / "robot_6cable.yaml")
    assert robot.n_cables == 6
    assert robot.home_position is not None
    w = _wrench_matrix(robot, robot.home_position)
    assert np.linalg.cond(w) < 10.0
    tensions = np.linalg.solve(w, -_gravity_wrench(robot))
    assert np.all(tensions > 100.0), tensions


def test_robot_12cable_loads_and_is_feasible_at_home() -> None:
    robot = load_robot(PARAMS / "robot_12cable.yaml")
    assert robot.n_cables == 12
    assert len({tuple(b) for b in robot.attachment_points}) == 12
    assert robot.home_position is not None
    w = _wrench_matrix(robot, robot.home_position)
    assert np.linalg.matrix_rank(w) == 6
    # least-norm tension is a balancing tension distribution; check one positive one exists
    optimize = pytest.importorskip("scipy.optimize")
    res = optimize.linprog(
        np.ones(12), A_eq=w, b_eq=-_gravity_wrench(robot), bounds=[(50.0, 5000.0)] * 12
    )
    assert res.status == 0


# --------------------------------------------------------------------------- coplanarity


def test_cogiro_reference_points_coplanarity() -> None:
    b = np.array(COGIRO_B)

    def scaled_det(idx: list[int]) -> float:
        pts = b[idx]
        scale = max(np.linalg.norm(p - q) for p in pts for q in pts)
        return abs(np.linalg.det(pts[1:] - pts[0])) / scale**3

    assert scaled_det([0, 1, 2, 3]) > 10 * P.COPLANAR_RTOL
    assert scaled_det([0, 2, 4, 6]) < P.COPLANAR_RTOL


def test_cogiro_reference_1357_rejected(tmp_path: pathlib.Path) -> None:
    data = _good("cogiro.yaml")
    data["robot"]["reference_points"] = [1, 3, 5, 7]
    path = _write(tmp_path, "cogiro_1357.yaml", data)
    with pytest.raises(ParamsError, match="coplanar") as info:
        load_robot(path)
    assert "cogiro_1357.yaml" in str(info.value)
    assert "robot.reference_points" in str(info.value)


# --------------------------------------------------------------------------- bad files


def _bad_files() -> list[pathlib.Path]:
    return sorted(BAD.glob("*.yaml"))


def _load_any(kind: str, path: pathlib.Path) -> Any:
    loaders: dict[str, Callable[[pathlib.Path], Any]] = {
        "robot": load_robot,
        "controller": load_controller,
        "trajectory": lambda p: load_trajectory(p, 8),
        "tracker": load_tracker,
        "case": load_case,
    }
    return loaders[kind](path)


@pytest.mark.parametrize("path", _bad_files(), ids=lambda p: p.name)
def test_bad_param_files(path: pathlib.Path) -> None:
    header = path.read_text().splitlines()[0]
    assert header.startswith("# expect:"), path
    kind, key, text = (part.strip() for part in header.removeprefix("# expect:").split("|"))
    with pytest.raises(ParamsError) as info:
        _load_any(kind, path)
    message = str(info.value)
    assert path.name in message
    assert key in message
    assert text in message


def test_bad_param_files_exist() -> None:
    assert len(_bad_files()) >= 10


def _good(name: str) -> dict[str, Any]:
    return copy.deepcopy(yaml.safe_load((PARAMS / name).read_text()))


def _write(tmp_path: pathlib.Path, name: str, data: Any) -> pathlib.Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    """Set (or with value DELETE, remove) a dotted key; integers index lists."""
    keys: list[Any] = [int(k) if k.isdigit() else k for k in dotted.split(".")]
    node: Any = data
    for k in keys[:-1]:
        node = node[k]
    if value is DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value


DELETE = object()

ROBOT_CASES = [
    ("robot.name", 12, "robot.name", "string"),
    ("robot.platform_mass", 0.0, "robot.platform_mass", "positive"),
    ("robot.platform_mass", "heavy", "robot.platform_mass", "number"),
    ("robot.platform_mass", True, "robot.platform_mass", "number"),
    ("robot.platform_mass", float("inf"), "robot.platform_mass", "finite"),
    ("robot.gravity", [0.0, -9.81], "robot.gravity", "expected 3 numbers, got 2"),
    ("robot.gravity", [0.0, 0.0, float("nan")], "robot.gravity[2]", "finite"),
    ("robot.centre_of_mass", 0.2, "robot.centre_of_mass", "list of 3"),
    ("robot.source", DELETE, "robot.source", "missing key"),
    ("robot.cables.2.exit_point", DELETE, "robot.cables[2].exit_point", "missing key"),
    ("robot.cables.2.exit_pont", [0, 0, 0], "robot.cables[2].exit_pont", "unknown key"),
    ("robot.cables.3.exit_point", [1.0, 2.0], "robot.cables[3].exit_point", "got 2"),
    (
        "robot.cables.0.attachment_point",
        [0.0, "x", 0.0],
        "cables[0].attachment_point[1]",
        "number",
    ),
    ("robot.cables.0", [1, 2, 3], "robot.cables[0]", "mapping"),
    ("robot.cables", "none", "robot.cables", "list"),
    ("robot.masss", 1.0, "robot.masss", "unknown key"),
    ("robot.reference_points", [1, 2, 3], "robot.reference_points", "4 cable numbers"),
    ("robot.reference_points", [1, 2, 3, 3], "robot.reference_points[3]", "duplicate"),
    (
        "robot.reference_points",
        [1, 2, 3, 9],
        "robot.reference_points[3]",
        "does not exist",
    ),
    (
        "robot.reference_points",
        [0, 1, 2, 3],
        "robot.reference_points[0]",
        "does not exist",
    ),
    ("robot.reference_points", [1, 3, 5, 7], "robot.reference_points", "coplanar"),
    ("robot.tension_limits", [500.0, 100.0], "robot.tension_limits", "min < max"),
    ("robot.home_position", [0.0, 2.0], "robot.home_position", "got 2"),
    ("extra_top", 1, "extra_top", "unknown key"),
]


@pytest.mark.parametrize(("key", "value", "expect_key", "expect_text"), ROBOT_CASES)
def test_bad_robot(
    tmp_path: pathlib.Path, key: str, value: Any, expect_key: str, expect_text: str
) -> None:
    data = _good("cogiro.yaml")
    _set(data, key, value)
    path = _write(tmp_path, "bad_robot.yaml", data)
    with pytest.raises(ParamsError) as info:
        load_robot(path)
    message = str(info.value)
    assert "bad_robot.yaml" in message
    assert f"'{expect_key}'" in message or expect_key in message
    assert expect_text in message


def test_robot_fewer_than_6_cables(tmp_path: pathlib.Path) -> None:
    data = _good("cogiro.yaml")
    data["robot"]["cables"] = data["robot"]["cables"][:5]
    with pytest.raises(ParamsError, match=r"bad\.yaml: key 'robot\.cables': expected at least 6"):
        load_robot(_write(tmp_path, "bad.yaml", data))


def test_robot_duplicate_attachment_points(tmp_path: pathlib.Path) -> None:
    data = _good("cogiro.yaml")
    data["robot"]["cables"][1]["attachment_point"] = data["robot"]["cables"][0]["attachment_point"]
    with pytest.raises(ParamsError, match="cables 1 and 2 share their attachment point") as info:
        load_robot(_write(tmp_path, "dup.yaml", data))
    assert "robot.reference_points" in str(info.value) and "7 distinct attachment points" in str(info.value)


def test_unreadable_and_empty_files(tmp_path: pathlib.Path) -> None:
    missing = tmp_path / "nothere.yaml"
    with pytest.raises(ParamsError, match=r"nothere\.yaml: cannot read file"):
        load_robot(missing)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(ParamsError, match=r"empty\.yaml: key 'robot': missing key"):
        load_robot(empty)
    listing = tmp_path / "list.yaml"
    listing.write_text("- 1\n- 2\n")
    with pytest.raises(ParamsError, match=r"list\.yaml: .*expected a mapping"):
        load_controller(listing)


def _alias_bomb(levels: int) -> str:
    """A YAML alias bomb: 9**levels strings once expanded, a few hundred bytes as written."""
    lines = ['a0: &a0 ["x","x","x","x","x","x","x","x","x"]']
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]")
    lines.append(f"robot: *a{levels - 1}")
    return "\n".join(lines) + "\n"


def test_yaml_limits(tmp_path: pathlib.Path) -> None:
    import resource
    import time

    cases = {
        "bomb.yaml": (_alias_bomb(9), "more than 100000 values once aliases are expanded"),
        "deep.yaml": ("robot: " + "[" * 5000 + "]" * 5000 + "\n", "nested more than 64 levels deep"),
        "deepmap.yaml": ("robot:\n" + "".join("  " * (i + 1) + f"k{i}:\n" for i in range(100)),
                         "nested more than 64 levels deep"),
        "chain.yaml": ("a0: &a0 [x]\n" + "".join(f"a{i}: &a{i} [*a{i - 1}]\n" for i in range(1, 100))
                       + "robot: *a99\n", "nested more than 64 levels deep once aliases are expanded"),
    }
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for name, (text, why) in cases.items():
        path = tmp_path / name
        path.write_text(text)
        t0 = time.monotonic()
        with pytest.raises(ParamsError, match=why) as info:
            load_robot(path)
        assert time.monotonic() - t0 < 5.0 and len(str(info.value)) < 300, name
    big = tmp_path / "big.yaml"
    with open(big, "wb") as f:
        f.truncate(300 * 1024 * 1024)  # sparse: 300 MB, nothing to read but zeros
    with pytest.raises(ParamsError, match="larger than 1048576 bytes"):
        load_robot(big)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss < 100 * 1024  # kB: nothing read whole
    # anchors and aliases within the limits are fine (yaml.safe_dump writes them for shared
    # lists: test_robot_duplicate_attachment_points reads such a file)
    text = (PARAMS / "cogiro.yaml").read_text()
    first = next(line for line in text.splitlines() if "exit_point" in line)
    tagged = text.replace(first, first.replace("exit_point:", "exit_point: &e0"), 1)
    path = tmp_path / "anchor.yaml"
    path.write_text(tagged)
    assert "&e0" in path.read_text()
    assert load_robot(path).n_cables == 8


CONTROLLER_CASES = [
    ("controller.gain", 0.0, "controller.gain", "positive"),
    ("controller.gain", -35.0, "controller.gain", "positive"),
    (
        "controller.actuator_time_constant",
        0,
        "controller.actuator_time_constant",
        "positive",
    ),
    ("controller.inner_period", -0.001, "controller.inner_period", "positive"),
    ("controller.inner_period", 0.010, "controller.inner_period", "smaller"),
    ("controller.inner_period", 0.02, "controller.inner_period", "smaller"),
    ("controller.outer_period", 0.0101, "controller.outer_period", "multiple"),
    ("controller.outer_period", DELETE, "controller.outer_period", "missing key"),
    ("controller.outer_period", "10ms", "controller.outer_period", "number"),
]


@pytest.mark.parametrize(("key", "value", "expect_key", "expect_text"), CONTROLLER_CASES)
def test_bad_controller(
    tmp_path: pathlib.Path, key: str, value: Any, expect_key: str, expect_text: str
) -> None:
    data = _good("controller.yaml")
    _set(data, key, value)
    with pytest.raises(ParamsError) as info:
        load_controller(_write(tmp_path, "ctl.yaml", data))
    message = str(info.value)
    assert "ctl.yaml" in message and f"'{expect_key}'" in message and expect_text in message


def test_controller_multiple_tolerance(tmp_path: pathlib.Path) -> None:
    data = _good("controller.yaml")
    data["controller"]["outer_period"] = 0.3
    data["controller"]["inner_period"] = 0.1  # 0.3 / 0.1 = 2.9999999999999996
    assert load_controller(_write(tmp_path, "c.yaml", data)).inner_per_outer == 3


TRAJECTORY_CASES = [
    ("trajectory.kind", "line", "trajectory.kind", "unsupported"),
    ("trajectory.timing", "trapezoidal", "trajectory.timing", "unsupported"),
    ("trajectory.radius", -1.0, "trajectory.radius", "positive"),
    ("trajectory.duration", 0.0, "trajectory.duration", "positive"),
    ("trajectory.centre", [0.0, 0.0], "trajectory.centre", "got 2"),
    ("trajectory.orientation_rpy", [0, 0, 0, 0], "trajectory.orientation_rpy", "got 4"),
    ("trajectory.start_angle", "zero", "trajectory.start_angle", "number"),
    ("trajectory.centre", DELETE, "trajectory.centre", "missing key"),
    ("trajectory.radus", 1.0, "trajectory.radus", "unknown key"),
    ("initial_state", DELETE, "initial_state", "missing key"),
    (
        "initial_state.configuration",
        [3, 4, 5, 6, 7, 7],
        "configuration[5]",
        "duplicate",
    ),
    (
        "initial_state.configuration",
        [0, 4, 5, 6, 7, 8],
        "configuration[0]",
        "does not exist",
    ),
    ("initial_state.configuration", [], "initial_state.configuration", "non-empty"),
    ("initial_state.configuration", [3.0, 4], "configuration[0]", "integer"),
    (
        "initial_state.extra_length",
        {9: 0.05},
        "initial_state.extra_length.9",
        "does not exist",
    ),
    (
        "initial_state.extra_length",
        {"one": 0.05},
        "initial_state.extra_length.one",
        "cable number",
    ),
    ("initial_state.extra_length", {1: "x"}, "initial_state.extra_length.1", "number"),
    ("initial_state.extra_length", [0.05], "initial_state.extra_length", "mapping"),
    (
        "initial_state.actuator_velocity",
        [0.0] * 7,
        "initial_state.actuator_velocity",
        "got 7",
    ),
    (
        "initial_state.actuator_velocity",
        "slow",
        "initial_state.actuator_velocity",
        "number",
    ),
    ("initial_state.extra", 1, "initial_state.extra", "unknown key"),
]


@pytest.mark.parametrize(("key", "value", "expect_key", "expect_text"), TRAJECTORY_CASES)
def test_bad_trajectory(
    tmp_path: pathlib.Path, key: str, value: Any, expect_key: str, expect_text: str
) -> None:
    data = _good("trajectory_circle.yaml")
    _set(data, key, value)
    with pytest.raises(ParamsError) as info:
        load_trajectory(_write(tmp_path, "traj.yaml", data), 8)
    message = str(info.value)
    assert "traj.yaml" in message and expect_key in message and expect_text in message


def test_trajectory_velocity_list(tmp_path: pathlib.Path) -> None:
    data = _good("trajectory_circle.yaml")
    data["initial_state"]["actuator_velocity"] = [0.1] * 8
    _, state = load_trajectory(_write(tmp_path, "t.yaml", data), 8)
    np.testing.assert_array_equal(state.actuator_velocity, [0.1] * 8)


TRACKER_CASES = [
    ("tracker.epsilon", 0.0, "tracker.epsilon", "positive"),
    ("tracker.epsilon", -1.0e-10, "tracker.epsilon", "positive"),
    ("tracker.max_subdivision_depth", 4.5, "tracker.max_subdivision_depth", "integer"),
    ("tracker.max_subdivision_depth", 0, "tracker.max_subdivision_depth", ">= 1"),
    ("tracker.batch_segments", 1, "tracker.batch_segments", "unknown key"),
    ("tracker.max_certifications", 0, "tracker.max_certifications", ">= 1"),
    ("tracker.max_certifications", 1.5, "tracker.max_certifications", "integer"),
    ("tracker.near_taut_tolerance", -1.0e-9, "tracker.near_taut_tolerance", ">= 0"),
    ("tracker.near_taut_tolerance", "1e-9", "tracker.near_taut_tolerance", "write floats with a dot"),
    ("tracker.krawczyk_inflation", 0.5, "tracker.krawczyk_inflation", ">= 1"),
    ("tracker.successor_probe", -0.1, "tracker.successor_probe", ">= 0"),
    ("tracker.epsilom", 1.0e-10, "tracker.epsilom", "unknown key"),
]


@pytest.mark.parametrize(("key", "value", "expect_key", "expect_text"), TRACKER_CASES)
def test_bad_tracker(
    tmp_path: pathlib.Path, key: str, value: Any, expect_key: str, expect_text: str
) -> None:
    data = _good("tracker.yaml")
    _set(data, key, value)
    with pytest.raises(ParamsError) as info:
        load_tracker(_write(tmp_path, "trk.yaml", data))
    message = str(info.value)
    assert "trk.yaml" in message and f"'{expect_key}'" in message and expect_text in message


def test_bad_case(tmp_path: pathlib.Path) -> None:
    for name in (
        "cogiro.yaml",
        "controller.yaml",
        "trajectory_circle.yaml",
        "tracker.yaml",
    ):
        (tmp_path / name).write_text((PARAMS / name).read_text())
    data = _good("paper_case.yaml")
    data["case"]["tracker"] = "nothere.yaml"
    with pytest.raises(ParamsError, match=r"case\.yaml: key 'case\.tracker': file not found"):
        load_case(_write(tmp_path, "case.yaml", data))
    data = _good("paper_case.yaml")
    data["case"]["robots"] = "cogiro.yaml"
    with pytest.raises(ParamsError, match=r"key 'case\.robots': unknown key"):
        load_case(_write(tmp_path, "case.yaml", data))
    data = _good("paper_case.yaml")
    assert load_case(_write(tmp_path, "case.yaml", data)).robot.n_cables == 8
    # the trajectory is validated against the robot's cable count
    data["case"]["robot"] = str(PARAMS / "robot_6cable.yaml")
    with pytest.raises(ParamsError, match="cable 7 does not exist"):
        load_case(_write(tmp_path, "case.yaml", data))


# --------------------------------------------------------------------------- labels


def test_configuration_label() -> None:
    assert configuration_label((2, 3, 4, 5, 6, 7)) == "345678"
    assert configuration_label([7, 2, 3, 4, 5, 6]) == "345678"
    assert configuration_label((0, 1, 9, 10)) == "1,2,10,11"
    assert configuration_label((0, 1, 2), n_cables=12) == "1,2,3"


@pytest.mark.parametrize(
    ("label", "n_cables"),
    [
        ("345678", 8),
        ("125678", 8),
        ("12345678", 8),
        ("1,2,10,11", 12),
        ("3,4,5,6,7,8", 12),
    ],
)
def test_configuration_round_trip(label: str, n_cables: int) -> None:
    indices = parse_configuration(label, n_cables)
    assert configuration_label(indices, n_cables) == label
    assert parse_configuration(configuration_label(indices, n_cables), n_cables) == indices
    numbers = [i + 1 for i in indices]
    assert parse_configuration(numbers, n_cables) == indices


def test_parse_configuration_values() -> None:
    assert parse_configuration("345678", 8) == (2, 3, 4, 5, 6, 7)
    assert parse_configuration([8, 3, 4, 5, 6, 7], 8) == (2, 3, 4, 5, 6, 7)
    assert parse_configuration("1,2,10,11", 12) == (0, 1, 9, 10)


@pytest.mark.parametrize(
    ("value", "n_cables", "text"),
    [
        ("3459", 8, "does not exist"),
        ("3445", 8, "duplicate"),
        ("34a5", 8, "not a cable"),
        ([0, 1], 8, "does not exist"),
        ([1.5], 8, "not a cable"),
        ("1,13", 12, "does not exist"),
    ],
)
def test_parse_configuration_errors(value: Any, n_cables: int, text: str) -> None:
    with pytest.raises(ParamsError, match=text):
        parse_configuration(value, n_cables)


def test_inner_per_outer_one_tolerance() -> None:
    """The period check of the controller file and of the node's override is one function."""
    assert P.inner_per_outer(0.01, 0.001) == 10
    assert P.inner_per_outer(0.01 * (1 + 0.5 * P.PERIOD_RTOL), 0.001) == 10
    assert P.inner_per_outer(0.0105, 0.001) is None
    assert P.inner_per_outer(0.001, 0.001) is None  # N >= 2
