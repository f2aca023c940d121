"""Loading and validation of the cdpr_monitor parameter files (YAML).

Four kinds of files live in the ``params/`` folder (see :func:`default_params_dir`):

* robot files (``robot:``): geometry and mass of a cable-driven parallel robot;
* controller files (``controller:``): gains and sampling periods of the two-loop controller;
* trajectory files (``trajectory:`` and ``initial_state:``): the desired trajectory and the
  state of the robot at t = 0;
* tracker files (``tracker:``): settings of the certified configuration tracker;

plus case files (``case:``) that name one file of each kind (paths relative to the case file).

Units are metres, kilograms, seconds, newtons and radians. The world frame has z up (REP 103);
platform points are expressed in the platform frame. Cable numbers in the files are ONE-based
(as in the paper); the loaded objects use ZERO-based indices.

Every problem is reported as a :class:`ParamsError` whose message names the file and the key,
e.g. ``robot.yaml: key 'robot.cables[3].exit_point': expected 3 numbers, got 2``. List indices in
key names are zero-based (``cables[3]`` is cable 4). Unknown keys are rejected so that typos are
never silently ignored; duplicate keys in a YAML mapping are rejected too.

This module does not import rclpy.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, NoReturn

import numpy as np
import yaml

from .kinematics import rotation_from_rpy
from .model import volume_and_scale
from .posetable import DERIVATIVES, PoseTable, PoseTableError, read_pose_csv
from .settings import TRACKER, Setting
from .waypoints import WaypointsError, rotation_from_quaternion

__all__ = [
    "Case",
    "ControllerParams",
    "InitialState",
    "ParamsError",
    "RobotParams",
    "TrackerParams",
    "TrajectoryParams",
    "check_trajectory_range",
    "configuration_label",
    "default_params_dir",
    "inner_per_outer",
    "load_case",
    "load_controller",
    "load_robot",
    "load_tracker",
    "load_trajectory",
    "parse_configuration",
]

PathLike = str | os.PathLike[str]

#: Environment variable that overrides the params folder.
PARAMS_ENV_VAR = "CDPR_MONITOR_PARAMS"
#: Name of the packaged default case file.
DEFAULT_CASE_FILE = "paper_case.yaml"
#: Minimal number of cables of a robot (6 degrees of freedom).
MIN_CABLES = 6
#: Relative tolerance of the coplanarity test of the reference points: rejected when
#: |det(b2 - b1, b3 - b1, b4 - b1)| < COPLANAR_RTOL * scale^3 (scale: largest distance between
#: them). 1e-6 would accept CoGiRo's b1, b3, b5, b7 (relative det 1.9e-4: b7 is 0.7 mm off the
#: plane z = 0 of a 1 m platform), which are meant to be rejected; b1..b4 give 5.0e-2.
COPLANAR_RTOL = 1e-3
#: Relative tolerance of the "outer period is a multiple of inner period" test.
PERIOD_RTOL = 1e-9
#: Supported trajectory kinds (docs/trajectories.md) and timing laws (of the circle).
TRAJECTORY_KINDS = ("circle", "waypoints", "csv", "caspr")
TRAJECTORY_TIMINGS = ("constant_speed",)


class ParamsError(ValueError):
    """A parameter file is malformed; the message names the file and the key.

    ``file`` (the path), ``key`` (the dotted key, e.g. ``tracker.epsilon``) and ``reason`` (the
    message after them) where the problem is a key of a file ('' otherwise)."""

    def __init__(self, message: str, *, file: str = "", key: str = "", reason: str = "") -> None:
        super().__init__(message)
        self.file = file
        self.key = key
        self.reason = reason


# --------------------------------------------------------------------------- dataclasses


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class RobotParams:
    """Geometry and mass of a cable-driven parallel robot (units: m, kg, s, N).

    Attributes:
        name: identifier of the robot.
        source: citation of where the numbers come from.
        exit_points: (m, 3) cable exit points A_i, m, world frame (read-only).
        attachment_points: (m, 3) cable attachment points b_i, m, platform frame (read-only).
        platform_mass: platform mass, kg (> 0).
        centre_of_mass: (3,) platform centre of mass, m, platform frame (read-only).
        gravity: (3,) gravity acceleration, m/s^2, world frame (read-only).
        reference_indices: for each of the 4 reference points that parametrise the
            platform pose (paper II-B, non-coplanar), the ZERO-based index of the cable whose
            attachment point it is, or None for a virtual point (``virtual_points``).
        tension_limits: (min, max) cable tension, N, or None (informative only).
        home_position: (3,) home position of the platform frame origin, m, world frame
            (orientation identity), or None.
        path: the file the parameters were read from.
        cable_length_range: (min, max) plausible cable length, m: a winch segment whose
            length is <= min or > max is rejected as bad data (key ``cable_length_range``;
            default ``[0, DEFAULT_LENGTH_FACTOR * D]``, D = the largest distance between two
            exit points).
        max_cable_speed: plausible bound on |actuator velocity| and |commanded velocity|,
            m/s: a segment above it is rejected as bad data (key ``max_cable_speed``;
            default ``DEFAULT_MAX_CABLE_SPEED``).
        virtual_points: (4, 3) platform-frame coordinates (m) of the virtual reference points,
            row i used where ``reference_indices[i]`` is None (other rows 0; read-only).
        reference_choice: how the reference points were chosen (for logs and docs).
    """

    name: str
    source: str
    exit_points: np.ndarray
    attachment_points: np.ndarray
    platform_mass: float
    centre_of_mass: np.ndarray
    gravity: np.ndarray
    reference_indices: tuple[int | None, int | None, int | None, int | None]
    tension_limits: tuple[float, float] | None
    home_position: np.ndarray | None
    path: str
    cable_length_range: tuple[float, float] = (0.0, math.inf)
    max_cable_speed: float = math.inf
    virtual_points: np.ndarray = field(default_factory=lambda: _frozen(np.zeros((4, 3))))
    reference_choice: str = "declared"

    @property
    def reference_points(self) -> np.ndarray:
        """(4, 3) platform-frame coordinates (m) of the 4 reference points."""
        return np.array([self.attachment_points[r] if r is not None else self.virtual_points[i]
                         for i, r in enumerate(self.reference_indices)], dtype=np.float64)

    @property
    def n_cables(self) -> int:
        """Number of cables m."""
        return int(self.exit_points.shape[0])


@dataclass(frozen=True, eq=False)
class ControllerParams:
    """Two-loop controller of the paper (units: s).

    Attributes:
        gain: outer-loop proportional gain K, 1/s.
        actuator_time_constant: first-order actuator time constant t_a, s.
        outer_period: outer loop sampling period dt_h, s.
        inner_period: inner loop sampling period dt_i, s.
        inner_per_outer: the integer dt_h / dt_i (>= 2).
        path: the file the parameters were read from.
        slack_offsets: ``(cable, offset)`` pairs, ZERO-based cable index and offset in m
            (>= 0), sorted by cable: the outer loop commands these cables at their
            inverse-kinematics length plus the offset (imposed slack, the paper's open
            question); empty (the default) = every cable at its inverse-kinematics length.
    """

    gain: float
    actuator_time_constant: float
    outer_period: float
    inner_period: float
    inner_per_outer: int
    path: str
    slack_offsets: tuple[tuple[int, float], ...] = ()


@dataclass(frozen=True, eq=False)
class TrajectoryParams:
    """Desired trajectory of the platform frame (units: m, s, rad; world frame); the kinds and
    their keys: docs/trajectories.md.  :func:`cdpr_monitor.trajectory.trajectory_from_params`
    builds the trajectory.

    Attributes:
        kind: trajectory kind (:data:`TRAJECTORY_KINDS`: "circle", "waypoints", "csv", "caspr").
        centre: (3,) circle centre, m, world frame; the circle lies in the horizontal plane
            through it (read-only). Other kinds: the first position.
        radius: circle radius, m (> 0). Other kinds: 0.
        duration: time of one full circle, s (> 0). Other kinds: the time of the last
            point (waypoints, csv) or the CASPR trajectory's duration, s.
        start_angle: azimuth at t = 0 about world z from world x, rad (circle; else 0).
        orientation_rpy: (3,) constant orientation, rad, roll-pitch-yaw about fixed x, y, z
            (circle; else zeros).
        timing: time law ("constant_speed"; other kinds: "").
        path: the file the parameters were read from.
        table: waypoints, csv: the timed poses (validated), else None.
        derivatives: waypoints, csv: how the derivatives the table does not give are filled
            (:data:`cdpr_monitor.posetable.DERIVATIVES`: "given" = zero, the default of
            waypoints; "estimated", the default of csv), else "".
        file: csv, caspr: the file read (its path resolved from the trajectory file's
            folder), else "".
        trajectory_id: caspr: the trajectory's id in the CASPR file, else "".
        loaded: caspr: the trajectory ``cdpr_monitor.caspr.load_caspr_trajectory`` returned
            (``pose(t)``, ``duration``), else None.
    """

    kind: str
    centre: np.ndarray
    radius: float
    duration: float
    start_angle: float
    orientation_rpy: np.ndarray
    timing: str
    path: str
    table: PoseTable | None = None
    derivatives: str = ""
    file: str = ""
    trajectory_id: str = ""
    loaded: Any = None


@dataclass(frozen=True, eq=False)
class InitialState:
    """State of the robot at t = 0.

    Attributes:
        configuration: ZERO-based sorted indices of the cables taut at t = 0.
        extra_length: (m,) length added to each cable's inverse-kinematics length at t = 0, m
            (zeros where not given; read-only).
        actuator_velocity: (m,) actuator (cable length) velocities at t = 0, m/s (read-only).
    """

    configuration: tuple[int, ...]
    extra_length: np.ndarray
    actuator_velocity: np.ndarray


@dataclass(frozen=True, eq=False)
class TrackerParams:
    """Settings of the certified configuration tracker: the keys of a tracker file, declared
    (type, default, unit, range, description) in :data:`cdpr_monitor.settings.TRACKER`, whose
    defaults these fields take and whose ranges they are checked against
    (:class:`~cdpr_monitor.settings.SettingError`).

    Attributes:
        epsilon: smallest time step of the adaptive halving, s (> 0).
        max_subdivision_depth: maximal number of halvings of one time step (>= 1).
        krawczyk_inflation: inflation factor around a point solution before the Krawczyk
            test (>= 1, dimensionless).
        successor_probe: offset t_alpha after an event enclosure's upper bound where the
            successor's feasibility is tested, s (>= 0; 0 => at the upper bound).
        max_certifications: work bound, certifications per segment (>= 1); when reached
            the rest of the segment is UNCERTAIN.
        near_taut_tolerance: tolerance delta of the NEAR_TAUT status, m (>= 0): a slack
            margin enclosed in [-delta, delta] is reported within delta of taut.
        acquisition_limit: most configurations certified by one re-acquisition (>= 1);
            with more candidates than that (many cables) only those formed from the
            cables nearest to taut at the current pose guess are tried.
        acquisition_search: "local" (from the pose guess) or "wide" (also from the guess
            rotated about the vertical: finds other branches, reports ambiguity).
        acquisition_yaw_step: angle between the start poses of the wide search, deg
            (0 < step <= 180).
        acquisition_reach: the local search takes a configuration only if its certified
            pose box lies within this distance of the pose guess, m (> 0, each coordinate of
            the 4 reference points); one farther away is another equilibrium branch of the
            same lengths, reported and not taken.
        acquisition_backoff: most segments between two acquisition attempts while the track
            stays lost (the wait doubles after each failed attempt, from 1; >= 1).
        successor_reach: a successor candidate certified feasible counts as a successor of a
            change only if its certified pose box lies within this distance of the pose at the
            event, m (> 0, each coordinate of the 4 reference points); one farther away is
            another equilibrium branch, named in the change's reason, not counted.
        path: the file the parameters were read from ('' = none: the defaults).
    """

    epsilon: float = TRACKER.default("epsilon")
    max_subdivision_depth: int = TRACKER.default("max_subdivision_depth")
    krawczyk_inflation: float = TRACKER.default("krawczyk_inflation")
    successor_probe: float = TRACKER.default("successor_probe")
    max_certifications: int = TRACKER.default("max_certifications")
    near_taut_tolerance: float = TRACKER.default("near_taut_tolerance")
    path: str = ""
    acquisition_limit: int = TRACKER.default("acquisition_limit")
    acquisition_search: str = TRACKER.default("acquisition_search")
    acquisition_yaw_step: float = TRACKER.default("acquisition_yaw_step")
    acquisition_reach: float = TRACKER.default("acquisition_reach")
    acquisition_backoff: int = TRACKER.default("acquisition_backoff")
    successor_reach: float = TRACKER.default("successor_reach")

    def __post_init__(self) -> None:
        TRACKER.check_object(self)


@dataclass(frozen=True, eq=False)
class Case:
    """A full test case: robot, controller, trajectory with initial state, tracker settings."""

    name: str
    robot: RobotParams
    controller: ControllerParams
    trajectory: TrajectoryParams
    initial_state: InitialState
    tracker: TrackerParams
    path: str


# --------------------------------------------------------------------------- YAML reading


MAX_FILE_BYTES = 1 << 20
"""Largest parameter file read, bytes (the shipped ones are under 4 kB); a larger one is refused
without reading it whole."""
MAX_DEPTH = 64
"""Deepest nesting of YAML sequences / mappings accepted (the shipped files nest 4 deep)."""


MAX_NODES = 100_000
"""Most YAML nodes a parameter file may hold once its aliases are expanded (an "alias bomb" of a
few hundred bytes expands to billions)."""


class _StrictLoader(yaml.SafeLoader):  # type: ignore[misc]  # PyYAML without type stubs
    """SafeLoader that rejects duplicate keys in a mapping, documents that hold more than
    :data:`MAX_NODES` nodes or nest deeper than :data:`MAX_DEPTH` once aliases are expanded
    (measured while composing, on the unexpanded graph: no expansion, no RecursionError)."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._size: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded nodes, expanded depth)
        self._open = 0  # collections being composed

    def compose_node(self, parent: Any, index: Any) -> Any:
        start = self.peek_event()
        nested = isinstance(start, yaml.SequenceStartEvent | yaml.MappingStartEvent)
        if nested:
            self._open += 1
            if self._open > MAX_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested more than {MAX_DEPTH} levels deep", start.start_mark)
        try:
            node = super().compose_node(parent, index)
        finally:
            if nested:
                self._open -= 1
        if id(node) not in self._size:
            if isinstance(node, yaml.SequenceNode):
                children = [self._size[id(c)] for c in node.value]
            elif isinstance(node, yaml.MappingNode):
                children = [self._size[id(c)] for kv in node.value for c in kv]
            else:
                children = []
            count = 1 + sum(c[0] for c in children)
            depth = 1 + max((c[1] for c in children), default=0)
            if count > MAX_NODES:
                raise yaml.composer.ComposerError(
                    None, None, f"more than {MAX_NODES} values once aliases are expanded", start.start_mark)
            if depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested more than {MAX_DEPTH} levels deep once aliases are expanded",
                    start.start_mark)
            self._size[id(node)] = (count, depth)
        return node


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    result: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in result:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {_short(key)}", key_node.start_mark
            )
        result[key] = loader.construct_object(value_node, deep=deep)
    return result


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _read_yaml(path: pathlib.Path) -> Any:
    """Read a YAML file of at most :data:`MAX_FILE_BYTES`; errors name the file (and the line
    for syntax errors)."""
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise ParamsError(f"{path}: larger than {MAX_FILE_BYTES} bytes: not a parameter file?")
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ParamsError(f"{path}: cannot read file: {reason}") from None
    try:
        return yaml.load(text, Loader=_StrictLoader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ParamsError(f"{path}: {where}YAML syntax error: {problem}") from None


# --------------------------------------------------------------------------- validation helpers


class _Section:
    """A YAML mapping with the file path and its dotted key, for error messages."""

    def __init__(self, path: pathlib.Path, key: str, data: Any) -> None:
        self.path = path
        self.key = key
        if not isinstance(data, Mapping):
            self.fail(f"expected a mapping, got {_describe(data)}")
        self.data: Mapping[Any, Any] = data

    def sub(self, name: str) -> str:
        return name if self.key == "<top level>" else f"{self.key}.{name}"

    def fail(self, message: str, key: str | None = None) -> NoReturn:
        key = key or self.key
        raise ParamsError(f"{self.path}: key '{key}': {message}", file=str(self.path), key=key,
                          reason=message) from None

    def check_keys(self, required: Iterable[str], optional: Iterable[str] = ()) -> None:
        required = tuple(required)
        allowed = set(required) | set(optional)
        for k in self.data:
            if k not in allowed:
                self.fail(
                    f"unknown key (allowed: {', '.join(sorted(allowed))})",
                    self.sub(str(k)[:80]),
                )
        for k in required:
            if k not in self.data:
                self.fail("missing key", self.sub(k))

    def has(self, name: str) -> bool:
        return name in self.data and self.data[name] is not None

    def get(self, name: str) -> Any:
        return self.data[name]


def _short(value: Any, limit: int = 80) -> str:
    """repr of ``value``, cut to ``limit`` characters (an error message stays one short line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 5] + " ...)"


def _describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, str):
        return f"string {_short(value)}"
    return f"{type(value).__name__} {_short(value)}"


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number(sec: _Section, name: str) -> float:
    """A finite float at ``sec[name]``."""
    return _as_number(sec, sec.sub(name), sec.get(name))


def _as_number(sec: _Section, key: str, value: Any) -> float:
    """``value`` (found at ``key``) as a finite float."""
    if not _is_number(value):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
                hint = " (YAML reads this as a string: write floats with a dot, e.g. 1.0e-10)"
            except ValueError:
                pass
        sec.fail(f"expected a number, got {_describe(value)}{hint}", key)
    result = float(value)
    if not math.isfinite(result):
        sec.fail(f"expected a finite number, got {result}", key)
    return result


def _positive(sec: _Section, name: str) -> float:
    value = _number(sec, name)
    if value <= 0.0:
        sec.fail(f"expected a positive number, got {value}", sec.sub(name))
    return value


def _non_negative(sec: _Section, name: str) -> float:
    value = _number(sec, name)
    if value < 0.0:
        sec.fail(f"expected a number >= 0, got {value}", sec.sub(name))
    return value


def _integer(sec: _Section, name: str, minimum: int) -> int:
    value = sec.get(name)
    if not isinstance(value, int) or isinstance(value, bool):
        sec.fail(f"expected an integer, got {_describe(value)}", sec.sub(name))
    if value < minimum:
        sec.fail(f"expected an integer >= {minimum}, got {value}", sec.sub(name))
    return int(value)


def _string(sec: _Section, name: str) -> str:
    value = sec.get(name)
    if not isinstance(value, str) or not value.strip():
        sec.fail(f"expected a non-empty string, got {_describe(value)}", sec.sub(name))
    return value.strip()


def _choice(sec: _Section, name: str, choices: tuple[str, ...]) -> str:
    value = _string(sec, name)
    if value not in choices:
        sec.fail(
            f"unsupported value {_short(value)} (supported: {', '.join(choices)})",
            sec.sub(name),
        )
    return value


def _vector(sec: _Section, name: str, size: int, *, what: str = "") -> np.ndarray:
    """A list of ``size`` finite numbers at ``sec[name]``."""
    key = sec.sub(name)
    value = sec.get(name)
    if not isinstance(value, list | tuple):
        sec.fail(f"expected a list of {size} numbers, got {_describe(value)}{what}", key)
    if len(value) != size:
        sec.fail(f"expected {size} numbers, got {len(value)}{what}", key)
    out = [_as_number(sec, f"{key}[{i}]", v) for i, v in enumerate(value)]
    return _frozen(np.array(out))


def _one_based_list(sec: _Section, name: str, n_cables: int) -> tuple[int, ...]:
    """A list of distinct one-based cable numbers -> zero-based indices (file order)."""
    key = sec.sub(name)
    value = sec.get(name)
    if not isinstance(value, list | tuple) or not value:
        sec.fail(f"expected a non-empty list of cable numbers, got {_describe(value)}", key)
    seen: list[int] = []
    for i, v in enumerate(value):
        if not isinstance(v, int) or isinstance(v, bool):
            sec.fail(f"expected a cable number (integer), got {_describe(v)}", f"{key}[{i}]")
        if not 1 <= v <= n_cables:
            sec.fail(f"cable {v} does not exist (cables are 1..{n_cables})", f"{key}[{i}]")
        if v - 1 in seen:
            sec.fail(f"duplicate cable {v}", f"{key}[{i}]")
        seen.append(v - 1)
    return tuple(seen)


def _top(
    path: pathlib.Path,
    data: Any,
    required: tuple[str, ...],
    optional: tuple[str, ...] = (),
) -> _Section:
    if data is None:
        raise ParamsError(f"{path}: key '{required[0]}': missing key (the file is empty)")
    top = _Section(path, "<top level>", data)
    top.check_keys(required, optional)
    return top


# --------------------------------------------------------------------------- robot

_ROBOT_REQUIRED = (
    "name",
    "source",
    "gravity",
    "platform_mass",
    "centre_of_mass",
    "cables",
)
_ROBOT_OPTIONAL = ("reference_points", "tension_limits", "home_position", "cable_length_range",
                   "max_cable_speed")
#: Default upper bound of the plausible cable length: this many times the largest distance
#: between two exit points (a slack cable may be longer than its chord, not 10 times the frame).
DEFAULT_LENGTH_FACTOR = 10.0
#: Default bound on plausible winch speeds (actuator and commanded velocity), m/s.
DEFAULT_MAX_CABLE_SPEED = 10.0


def load_robot(path: PathLike) -> RobotParams:
    """Load a robot file (top key ``robot:``); see the module docstring for units and frames."""
    path = pathlib.Path(path)
    top = _top(path, _read_yaml(path), ("robot",))
    sec = _Section(path, "robot", top.get("robot"))
    sec.check_keys(_ROBOT_REQUIRED, _ROBOT_OPTIONAL)
    exit_points, attachment_points = _cables(sec)
    if sec.has("reference_points"):
        refs, virtual = _reference_points(sec, attachment_points)
        choice = "declared (robot.reference_points)"
    else:
        refs, virtual, choice = _automatic_reference(sec, attachment_points)
    return RobotParams(
        name=_string(sec, "name"),
        source=_string(sec, "source"),
        exit_points=exit_points,
        attachment_points=attachment_points,
        platform_mass=_positive(sec, "platform_mass"),
        centre_of_mass=_vector(sec, "centre_of_mass", 3),
        gravity=_vector(sec, "gravity", 3),
        reference_indices=refs,
        tension_limits=_tension_limits(sec) if sec.has("tension_limits") else None,
        home_position=_vector(sec, "home_position", 3) if sec.has("home_position") else None,
        path=str(path),
        cable_length_range=_length_range(sec, exit_points),
        max_cable_speed=_positive(sec, "max_cable_speed") if sec.has("max_cable_speed")
        else DEFAULT_MAX_CABLE_SPEED,
        virtual_points=virtual,
        reference_choice=choice,
    )


def _cables(sec: _Section) -> tuple[np.ndarray, np.ndarray]:
    key = sec.sub("cables")
    cables = sec.get("cables")
    if not isinstance(cables, list):
        sec.fail(f"expected a list of cables, got {_describe(cables)}", key)
    if len(cables) < MIN_CABLES:
        sec.fail(f"expected at least {MIN_CABLES} cables, got {len(cables)}", key)
    exits, attachments = [], []
    for i, cable in enumerate(cables):
        csec = _Section(sec.path, f"{key}[{i}]", cable)
        csec.check_keys(("exit_point", "attachment_point"))
        what = f" (cable {i + 1})"
        exits.append(_vector(csec, "exit_point", 3, what=what))
        attachments.append(_vector(csec, "attachment_point", 3, what=what))
    return _frozen(np.vstack(exits)), _frozen(np.vstack(attachments))


#: Two attachment points closer than this (m, in every coordinate) are one point.
SAME_POINT_ATOL = 1e-12


def _point_groups(b: np.ndarray) -> list[list[int]]:
    """Zero-based cables grouped by shared attachment point (first-seen order)."""
    groups: list[list[int]] = []
    for k, pt in enumerate(b):
        for g in groups:
            if np.allclose(b[g[0]], pt, rtol=0.0, atol=SAME_POINT_ATOL):
                g.append(k)
                break
        else:
            groups.append([k])
    return groups


def _groups_text(groups: list[list[int]]) -> str:
    return ", ".join("cables " + "+".join(str(k + 1) for k in g) if len(g) > 1 else f"cable {g[0] + 1}"
                     for g in groups)


def _non_coplanar(pts: np.ndarray) -> bool:
    """4 distinct points, not (nearly) coplanar (the test of :data:`COPLANAR_RTOL`)."""
    if len(_point_groups(pts)) < 4:
        return False
    det, scale = volume_and_scale(pts)
    return det >= COPLANAR_RTOL * scale**3


def _spread(b: np.ndarray, groups: list[list[int]]) -> tuple[list[int], float, float]:
    """Greedy choice among the distinct attachment points: a = cable 1's, b the farthest
    from a, c the farthest from the line ab, d the farthest from the plane abc (lowest
    cable number on ties).  Returns ``([a, b, c, d], line ratio, plane ratio)``: the
    largest distance from the line ab over |ab|, and |det| / scale^3 of (a, b, c, d)."""
    reps = [g[0] for g in groups]
    pa = b[reps[0]]
    ib = max(reps, key=lambda k: (float(np.linalg.norm(b[k] - pa)), -k))
    u = b[ib] - pa
    lu = float(np.linalg.norm(u))
    ic = max(reps, key=lambda k: (float(np.linalg.norm(np.cross(u, b[k] - pa))), -k))
    line = float(np.linalg.norm(np.cross(u, b[ic] - pa))) / lu**2
    nrm = np.cross(u, b[ic] - pa)
    idd = max(reps, key=lambda k: (abs(float(np.dot(nrm, b[k] - pa))), -k))
    det, scale = volume_and_scale(b[[reps[0], ib, ic, idd]])
    return [reps[0], ib, ic, idd], line, det / scale**3


def _automatic_reference(
    sec: _Section, b: np.ndarray
) -> tuple[tuple[int | None, int | None, int | None, int | None], np.ndarray, str]:
    """The reference points when the file gives none (documented in docs/algorithm.md):
    cables 1-4 if their attachment points are 4 distinct non-coplanar points (the paper's
    choice); else 4 non-coplanar distinct attachment points chosen by :func:`_spread`; for
    a planar platform, its 3 spread points a, b, c and a virtual fourth point on the normal
    of their plane through their centroid g, at the distance max |p - g| (p = a, b, c) on
    the side where the normal's first non-zero coordinate is positive."""
    if _non_coplanar(b[:4]):
        return (0, 1, 2, 3), _frozen(np.zeros((4, 3))), "cables 1, 2, 3, 4 (default)"
    groups = _point_groups(b)
    if len(groups) < 3:
        sec.fail(f"only {len(groups)} distinct attachment points ({_groups_text(groups)}): "
                 "the cables cannot hold the platform's orientation (3 non-collinear ones needed)",
                 sec.sub("cables"))
    (ia, ib, ic, idd), line, plane = _spread(b, groups)
    if line < COPLANAR_RTOL:
        sec.fail(f"all {len(groups)} distinct attachment points lie (nearly) on one line "
                 f"({_groups_text(groups)}): the rotation of the platform about it is not "
                 "determined by the cables", sec.sub("cables"))
    why = ("they share attachment points" if len(_point_groups(b[:4])) < 4
           else "they are (nearly) coplanar")
    if plane >= COPLANAR_RTOL:
        return ((ia, ib, ic, idd), _frozen(np.zeros((4, 3))),
                f"automatic: cables {ia + 1}, {ib + 1}, {ic + 1}, {idd + 1} (cables 1-4: {why})")
    pa, pb, pc = b[ia], b[ib], b[ic]
    nrm = np.cross(pb - pa, pc - pa)
    nrm = nrm / np.linalg.norm(nrm)
    if nrm[np.flatnonzero(np.abs(nrm) > 1e-12)[0]] < 0.0:
        nrm = -nrm
    g = (pa + pb + pc) / 3.0
    h = max(float(np.linalg.norm(p - g)) for p in (pa, pb, pc))
    virtual = np.zeros((4, 3))
    virtual[3] = g + h * nrm
    pt = ", ".join(f"{v:.6g}" for v in virtual[3])
    return ((ia, ib, ic, None), _frozen(virtual),
            f"automatic: cables {ia + 1}, {ib + 1}, {ic + 1} and the virtual point [{pt}] m "
            f"(planar platform: its {len(groups)} distinct attachment points lie in one plane)")


def _reference_points(
    sec: _Section, b: np.ndarray
) -> tuple[tuple[int | None, int | None, int | None, int | None], np.ndarray]:
    """``reference_points``: 4 entries, each a one-based cable number (its attachment point)
    or a virtual point ``[x, y, z]`` (m, platform frame); non-coplanar."""
    key = sec.sub("reference_points")
    value = sec.get("reference_points")
    if not isinstance(value, list | tuple) or len(value) != 4:
        n = len(value) if isinstance(value, list | tuple) else _describe(value)
        sec.fail(f"expected 4 cable numbers or platform points [x, y, z], got {n}", key)
    m = b.shape[0]
    refs: list[int | None] = []
    virtual = np.zeros((4, 3))
    for i, v in enumerate(value):
        if isinstance(v, list | tuple):
            if len(v) != 3:
                sec.fail(f"expected a point [x, y, z] (3 numbers), got {len(v)}", f"{key}[{i}]")
            virtual[i] = [_as_number(sec, f"{key}[{i}][{c}]", x) for c, x in enumerate(v)]
            refs.append(None)
            continue
        if not isinstance(v, int) or isinstance(v, bool):
            sec.fail(f"expected a cable number (integer) or a point [x, y, z] (m, platform frame), "
                     f"got {_describe(v)}", f"{key}[{i}]")
        if not 1 <= v <= m:
            sec.fail(f"cable {v} does not exist (cables are 1..{m})", f"{key}[{i}]")
        if v - 1 in refs:
            sec.fail(f"duplicate cable {v}", f"{key}[{i}]")
        refs.append(v - 1)
    pts = np.array([b[r] if r is not None else virtual[i] for i, r in enumerate(refs)])
    names = [f"cable {r + 1}" if r is not None else f"virtual point {i + 1}" for i, r in enumerate(refs)]
    groups = _point_groups(b)
    hint = ("name cables with distinct non-coplanar points, add a virtual point [x, y, z] "
            "(m, platform frame), or omit robot.reference_points for the automatic choice")
    for i in range(4):
        for j in range(i + 1, 4):
            if np.allclose(pts[i], pts[j], rtol=0.0, atol=SAME_POINT_ATOL):
                ri, rj = refs[i], refs[j]
                if ri is not None and rj is not None:
                    sec.fail(f"cables {ri + 1} and {rj + 1} share their attachment point "
                             f"(the platform has {len(groups)} distinct attachment points: "
                             f"{_groups_text(groups)}); {hint}", key)
                sec.fail(f"reference points {i + 1} ({names[i]}) and {j + 1} ({names[j]}) coincide; {hint}",
                         key)
    det, scale = volume_and_scale(pts)
    if det < COPLANAR_RTOL * scale**3:
        planar = len(groups) < 4 or _spread(b, groups)[2] < COPLANAR_RTOL
        if planar and all(r is not None for r in refs):
            sec.fail(f"the platform is planar: its {len(groups)} distinct attachment points lie in "
                     "one plane, so no 4 of them are non-coplanar; add a virtual reference point "
                     "off that plane ([x, y, z], m, platform frame) or omit robot.reference_points "
                     "for the automatic choice", key)
        sec.fail(f"reference points ({', '.join(names)}) are (nearly) coplanar "
                 f"(|det| = {det:.3g} < {COPLANAR_RTOL:g} * {scale:.3g}^3); "
                 "the pose parametrisation needs 4 non-coplanar points", key)
    return (refs[0], refs[1], refs[2], refs[3]), _frozen(virtual)

def _length_range(sec: _Section, exit_points: np.ndarray) -> tuple[float, float]:
    """``cable_length_range: [min, max]`` (m, 0 <= min < max, finite), or the default."""
    if not sec.has("cable_length_range"):
        span = float(np.max(np.linalg.norm(exit_points[:, None, :] - exit_points[None, :, :], axis=-1)))
        return 0.0, DEFAULT_LENGTH_FACTOR * span
    lo, hi = (float(v) for v in _vector(sec, "cable_length_range", 2))
    if not (0.0 <= lo < hi < math.inf):
        sec.fail(f"expected [min, max] in m with 0 <= min < max (finite), got [{lo}, {hi}]",
                 sec.sub("cable_length_range"))
    return lo, hi


def _tension_limits(sec: _Section) -> tuple[float, float]:
    lo, hi = (float(v) for v in _vector(sec, "tension_limits", 2))
    if lo < 0.0 or hi <= lo:
        sec.fail(
            f"expected [min, max] with 0 <= min < max, got [{lo}, {hi}]",
            sec.sub("tension_limits"),
        )
    return lo, hi


# --------------------------------------------------------------------------- controller


def load_controller(path: PathLike, n_cables: int | None = None) -> ControllerParams:
    """Load a controller file (top key ``controller:``; units s and 1/s).

    Optional key ``slack_offsets``: a mapping one-based cable number -> offset (m, >= 0)
    added to that cable's inverse-kinematics length in every outer-loop command; with
    ``n_cables`` (the robot's) the cable numbers are checked against it.
    """
    path = pathlib.Path(path)
    top = _top(path, _read_yaml(path), ("controller",))
    sec = _Section(path, "controller", top.get("controller"))
    sec.check_keys(("gain", "actuator_time_constant", "outer_period", "inner_period"), ("slack_offsets",))
    gain = _positive(sec, "gain")
    t_a = _positive(sec, "actuator_time_constant")
    dt_h = _positive(sec, "outer_period")
    dt_i = _positive(sec, "inner_period")
    if dt_i >= dt_h:
        sec.fail(
            f"inner period {dt_i} s must be smaller than outer_period {dt_h} s",
            sec.sub("inner_period"),
        )
    n = inner_per_outer(dt_h, dt_i)
    if n is None:
        ratio = dt_h / dt_i
        sec.fail(
            f"outer period {dt_h} s is not an integer multiple of inner_period {dt_i} s "
            f"(ratio {ratio:.12g})",
            sec.sub("outer_period"),
        )
    offsets = _slack_offsets(sec, n_cables) if sec.has("slack_offsets") else ()
    return ControllerParams(gain, t_a, dt_h, dt_i, n, str(path), offsets)


def _slack_offsets(sec: _Section, n_cables: int | None) -> tuple[tuple[int, float], ...]:
    """``controller.slack_offsets``: one-based cable -> m (finite, >= 0), as sorted zero-based pairs."""
    key = sec.sub("slack_offsets")
    value = sec.get("slack_offsets")
    if not isinstance(value, Mapping):
        sec.fail(f"expected a mapping cable number -> metres, got {_describe(value)}", key)
    out: dict[int, float] = {}
    for cable, offset in value.items():
        ckey = f"{key}.{_short(cable, 20)}"
        if not isinstance(cable, int) or isinstance(cable, bool) or cable < 1:
            sec.fail(f"expected a cable number (integer >= 1) as key, got {_describe(cable)}", ckey)
        if n_cables is not None and cable > n_cables:
            sec.fail(f"cable {cable} does not exist (cables are 1..{n_cables})", ckey)
        length = _as_number(sec, ckey, offset)
        if length < 0.0:
            sec.fail(f"expected an offset >= 0 m (a slack offset lengthens the cable), got {length}", ckey)
        out[cable - 1] = length
    return tuple(sorted(out.items()))


def inner_per_outer(outer_period: float, inner_period: float) -> int | None:
    """N with ``outer_period = N inner_period`` (s), N >= 2, to within the relative
    tolerance :data:`PERIOD_RTOL`; None if the outer period is no such multiple."""
    ratio = outer_period / inner_period
    n = round(ratio)
    if n < 2 or abs(ratio - n) > PERIOD_RTOL * ratio:
        return None
    return int(n)


# --------------------------------------------------------------------------- trajectory

_TRAJ_REQUIRED = ("kind", "centre", "radius", "duration")
_TRAJ_OPTIONAL = ("start_angle", "orientation_rpy", "timing")
#: Keys of each trajectory kind: (required, optional).
_TRAJ_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "circle": (_TRAJ_REQUIRED, _TRAJ_OPTIONAL),
    "waypoints": (("kind", "waypoints"), ("derivatives",)),
    "csv": (("kind", "file"), ("derivatives",)),
    "caspr": (("kind", "file", "trajectory_id"), ()),
}
_WAYPOINT_KEYS = ("t", "dt", "position", "quaternion", "rpy", "velocity", "acceleration", "angular_velocity")
#: Pose samples per second of the range check of a CASPR trajectory (its points are h2's).
RANGE_CHECK_RATE = 100.0


def load_trajectory(path: PathLike, n_cables: int, robot: RobotParams | None = None
                    ) -> tuple[TrajectoryParams, InitialState]:
    """Load a trajectory file (``trajectory:`` and ``initial_state:``).

    ``n_cables`` is the number of cables of the robot, used to validate the initial state;
    with ``robot``, the trajectory's poses are also checked against its cable length range
    (:func:`check_trajectory_range`).  Kinds and keys: docs/trajectories.md.  The circle's
    optional keys: ``start_angle`` (default 0 rad), ``orientation_rpy`` (default zeros),
    ``timing`` (default constant_speed); ``initial_state.extra_length`` (default none),
    ``initial_state.actuator_velocity`` (default 0 m/s).
    """
    path = pathlib.Path(path)
    top = _top(path, _read_yaml(path), ("trajectory", "initial_state"))
    traj = _trajectory(_Section(path, "trajectory", top.get("trajectory")))
    state = _initial_state(_Section(path, "initial_state", top.get("initial_state")), n_cables)
    if robot is not None:
        check_trajectory_range(traj, robot)
    return traj, state


def _trajectory(sec: _Section) -> TrajectoryParams:
    kind = _choice(sec, "kind", TRAJECTORY_KINDS) if sec.has("kind") else "circle"
    sec.check_keys(*_TRAJ_KEYS[kind])
    if kind == "waypoints":
        return _table_params(sec, kind, _waypoint_table(sec), "", _derivatives(sec, "given"))
    if kind == "csv":
        file = _relative_file(sec, "file")
        try:
            table = read_pose_csv(file)
        except PoseTableError as err:
            raise ParamsError(f"{err} (trajectory file {sec.path})") from None
        return _table_params(sec, kind, table, str(file), _derivatives(sec, "estimated"))
    if kind == "caspr":
        return _caspr_params(sec)
    return TrajectoryParams(
        kind=kind,
        centre=_vector(sec, "centre", 3),
        radius=_positive(sec, "radius"),
        duration=_positive(sec, "duration"),
        start_angle=_number(sec, "start_angle") if sec.has("start_angle") else 0.0,
        orientation_rpy=(
            _vector(sec, "orientation_rpy", 3)
            if sec.has("orientation_rpy")
            else _frozen(np.zeros(3))
        ),
        timing=_choice(sec, "timing", TRAJECTORY_TIMINGS)
        if sec.has("timing")
        else "constant_speed",
        path=str(sec.path),
    )


def _table_params(sec: _Section, kind: str, table: PoseTable, file: str, derivatives: str) -> TrajectoryParams:
    return TrajectoryParams(kind=kind, centre=_frozen(table.positions[0]), radius=0.0, duration=table.duration,
                            start_angle=0.0, orientation_rpy=_frozen(np.zeros(3)), timing="", path=str(sec.path),
                            table=table, derivatives=derivatives, file=file)


def _derivatives(sec: _Section, default: str) -> str:
    return _choice(sec, "derivatives", DERIVATIVES) if sec.has("derivatives") else default


def _relative_file(sec: _Section, name: str) -> pathlib.Path:
    """``sec[name]``: a file, relative to the folder of the file being read (or absolute)."""
    target = sec.path.parent / _string(sec, name)
    if not target.is_file():
        sec.fail(f"file not found: {target}", sec.sub(name))
    return target


def _waypoint_table(sec: _Section) -> PoseTable:
    """The points of ``trajectory.waypoints``: a list of waypoints (``t`` or ``dt``, s;
    ``position``, m; ``quaternion`` [x, y, z, w] or ``rpy`` [roll, pitch, yaw], rad, else the
    previous orientation (identity first); optional ``velocity`` m/s, ``acceleration`` m/s^2,
    ``angular_velocity`` rad/s platform frame) and holds (``hold: seconds``: the previous
    waypoint, which must be at rest, repeated that much later)."""
    key = sec.sub("waypoints")
    entries = sec.get("waypoints")
    if not isinstance(entries, list):
        sec.fail(f"expected a list of waypoints, got {_describe(entries)}", key)
    times: list[float] = []
    positions: list[np.ndarray] = []
    rotations: list[np.ndarray] = []
    derivs: dict[str, list[np.ndarray]] = {"velocity": [], "acceleration": [], "angular_velocity": []}
    given = dict.fromkeys(derivs, False)
    rows: list[str] = []
    for i, entry in enumerate(entries):
        wkey = f"{key}[{i}]"
        if isinstance(entry, Mapping) and "hold" in entry:
            hsec = _Section(sec.path, wkey, entry)
            hsec.check_keys(("hold",))
            if not times:
                hsec.fail("a hold needs a waypoint before it (the first entry must be a waypoint)", wkey)
            moving = [name for name, vals in derivs.items() if np.any(vals[-1] != 0.0)]
            if moving:
                hsec.fail(f"a hold needs the waypoint before it at rest ({rows[-1]} has a non-zero "
                          f"{moving[0].replace('_', ' ')})", wkey)
            times.append(times[-1] + _positive(hsec, "hold"))
            positions.append(positions[-1])
            rotations.append(rotations[-1])
            for vals in derivs.values():
                vals.append(np.zeros(3))
            rows.append(f"key '{wkey}' (hold)")
            continue
        wsec = _Section(sec.path, wkey, entry)
        wsec.check_keys(("position",), _WAYPOINT_KEYS)
        if wsec.has("t") and wsec.has("dt"):
            wsec.fail("give t (s from the start) or dt (s after the previous entry), not both", wsec.sub("dt"))
        if wsec.has("t"):
            t = _number(wsec, "t")
        elif wsec.has("dt"):
            if not times:
                wsec.fail("the first waypoint has no previous entry: give t (0) or nothing", wsec.sub("dt"))
            t = times[-1] + _positive(wsec, "dt")
        elif not times:
            t = 0.0
        else:
            wsec.fail("missing key (t, s from the start, or dt, s after the previous entry)", wsec.sub("t"))
        if not times and t != 0.0:
            wsec.fail(f"the first waypoint must be at t = 0 s, not {t:g} s", wsec.sub("t"))
        if times and not t > times[-1]:
            wsec.fail(f"times not increasing: {t:.9g} s after {times[-1]:.9g} s ({rows[-1]})", wsec.sub("t"))
        times.append(t)
        positions.append(_vector(wsec, "position", 3))
        rotations.append(_waypoint_rotation(wsec, rotations[-1] if rotations else np.eye(3)))
        for name, vals in derivs.items():
            if wsec.has(name):
                given[name] = True
                vals.append(_vector(wsec, name, 3))
            else:
                vals.append(np.zeros(3))
        rows.append(f"key '{wkey}'")
    if len(times) < 2:
        sec.fail(f"fewer than two points ({len(times)}): a trajectory needs at least two "
                 "(waypoints, or a waypoint and a hold)", key)
    opt = {name: np.array(vals) if given[name] else None for name, vals in derivs.items()}
    try:
        return PoseTable.checked(np.array(times), np.array(positions), np.array(rotations), tuple(rows),
                                 str(sec.path), velocities=opt["velocity"], accelerations=opt["acceleration"],
                                 angular_velocities=opt["angular_velocity"])
    except PoseTableError as err:  # the checks above leave nothing for it: named anyway
        raise ParamsError(str(err)) from None


def _waypoint_rotation(wsec: _Section, previous: np.ndarray) -> np.ndarray:
    if wsec.has("quaternion") and wsec.has("rpy"):
        wsec.fail("give quaternion [x, y, z, w] or rpy [roll, pitch, yaw], not both", wsec.sub("rpy"))
    if wsec.has("quaternion"):
        q = _vector(wsec, "quaternion", 4, what=" ([x, y, z, w])")
        try:
            return rotation_from_quaternion(q, "quaternion [x, y, z, w]")
        except WaypointsError as err:
            wsec.fail(str(err), wsec.sub("quaternion"))
    if wsec.has("rpy"):
        return rotation_from_rpy(_vector(wsec, "rpy", 3))
    return previous


def _caspr_params(sec: _Section) -> TrajectoryParams:
    """A CASPR trajectory (``file``, ``trajectory_id``), read by
    ``cdpr_monitor.caspr.load_caspr_trajectory(path, trajectory_id)`` (imported here, when a file
    needs it)."""
    file = _relative_file(sec, "file")
    trajectory_id = _string(sec, "trajectory_id")
    try:
        from .caspr import load_caspr_trajectory  # type: ignore[attr-defined,unused-ignore]
    except ImportError as err:
        if err.name not in (f"{__package__}.caspr", "caspr"):
            raise
        sec.fail("caspr trajectories need cdpr_monitor.caspr (not in this installation)", sec.sub("kind"))
    try:
        loaded = load_caspr_trajectory(file, trajectory_id)
    except ParamsError:
        raise
    except (ValueError, OSError) as err:
        sec.fail(f"{file}: trajectory {trajectory_id!r}: {err}", sec.sub("file"))
    duration = float(loaded.duration)
    if not (math.isfinite(duration) and duration > 0.0):
        sec.fail(f"{file}: trajectory {trajectory_id!r}: duration {duration} s: expected a positive number",
                 sec.sub("trajectory_id"))
    p0, _ = loaded.pose(0.0)
    return TrajectoryParams(kind="caspr", centre=_frozen(np.asarray(p0, dtype=float)), radius=0.0, duration=duration,
                            start_angle=0.0, orientation_rpy=_frozen(np.zeros(3)), timing="", path=str(sec.path),
                            file=str(file), trajectory_id=trajectory_id, loaded=loaded)


def check_trajectory_range(traj: TrajectoryParams, robot: RobotParams) -> None:
    """Refuse (:class:`ParamsError` naming the point and the cable) a trajectory with a pose whose
    inverse-kinematics length ``|A_i - (p + R b_i)|`` of some cable is outside the robot's
    ``cable_length_range`` ``(min, max]`` (what a certifier accepts as winch data): each waypoint
    or CSV row; a CASPR trajectory at :data:`RANGE_CHECK_RATE` poses per second.  The circle is
    not checked (unchanged)."""
    table = traj.table
    if table is None and traj.loaded is not None:
        n = max(2, math.ceil(traj.duration * RANGE_CHECK_RATE) + 1)
        ts = np.linspace(0.0, traj.duration, n)
        poses = [traj.loaded.pose(float(t)) for t in ts]
        table = PoseTable(ts, np.array([p for p, _ in poses], dtype=float),
                          np.array([r for _, r in poses], dtype=float), None, None, None,
                          tuple(f"t = {t:.6g} s" for t in ts), traj.file)
    if table is None:
        return
    bad = table.lengths_outside(robot.exit_points, robot.attachment_points, robot.cable_length_range)
    if bad is None:
        return
    i, k, length = bad
    lo, hi = robot.cable_length_range
    p = table.positions[i]
    raise ParamsError(f"{table.source}: {table.rows[i]}: the pose at t = {table.times[i]:.6g} s, position "
                      f"({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g}) m, is outside the robot's range: cable {k + 1} "
                      f"would be {length:.6g} m long, outside the cable length range ({lo:g}, {hi:g}] m of "
                      f"{robot.path}")


def _initial_state(sec: _Section, n_cables: int) -> InitialState:
    sec.check_keys(("configuration",), ("extra_length", "actuator_velocity"))
    configuration = tuple(sorted(_one_based_list(sec, "configuration", n_cables)))
    extra = _extra_length(sec, n_cables) if sec.has("extra_length") else _frozen(np.zeros(n_cables))
    velocity = (
        _actuator_velocity(sec, n_cables)
        if sec.has("actuator_velocity")
        else _frozen(np.zeros(n_cables))
    )
    return InitialState(configuration, extra, velocity)


def _extra_length(sec: _Section, n_cables: int) -> np.ndarray:
    key = sec.sub("extra_length")
    value = sec.get("extra_length")
    if not isinstance(value, Mapping):
        sec.fail(f"expected a mapping cable number -> metres, got {_describe(value)}", key)
    out = np.zeros(n_cables)
    for cable, length in value.items():
        ckey = f"{key}.{cable}"
        if not isinstance(cable, int) or isinstance(cable, bool):
            sec.fail(
                f"expected a cable number (integer) as key, got {_describe(cable)}",
                ckey,
            )
        if not 1 <= cable <= n_cables:
            sec.fail(f"cable {cable} does not exist (cables are 1..{n_cables})", ckey)
        out[cable - 1] = _as_number(sec, ckey, length)
    return _frozen(out)


def _actuator_velocity(sec: _Section, n_cables: int) -> np.ndarray:
    value = sec.get("actuator_velocity")
    if isinstance(value, list | tuple):
        return _vector(
            sec,
            "actuator_velocity",
            n_cables,
            what=f" (one per cable, {n_cables} cables)",
        )
    return _frozen(np.full(n_cables, _number(sec, "actuator_velocity")))


# --------------------------------------------------------------------------- tracker

def _setting(sec: _Section, setting: Setting) -> Any:
    """``sec[setting.name]`` checked against its declaration (:mod:`cdpr_monitor.settings`)."""
    value = sec.get(setting.name)
    if setting.kind == "double":
        value = _number(sec, setting.name)  # a number (an integer is one), finite
    elif setting.kind == "int" and (not isinstance(value, int) or isinstance(value, bool)):
        sec.fail(f"expected an integer, got {_describe(value)}", sec.sub(setting.name))
    elif setting.kind == "string":
        value = _choice(sec, setting.name, setting.one_of) if setting.one_of else _string(sec, setting.name)
    why = setting.problem(value)
    if why:
        sec.fail(why, sec.sub(setting.name))
    return value


def load_tracker(path: PathLike) -> TrackerParams:
    """Load a tracker file (top key ``tracker:``); missing keys take their defaults."""
    path = pathlib.Path(path)
    top = _top(path, _read_yaml(path), ("tracker",))
    raw = top.get("tracker")
    sec = _Section(path, "tracker", {} if raw is None else raw)
    sec.check_keys((), tuple(TRACKER))
    given = {k: v for k, v in sec.data.items() if v is not None}
    sec = _Section(path, "tracker", {**TRACKER.defaults(), **given})
    return TrackerParams(path=str(path), **{name: _setting(sec, s) for name, s in TRACKER.items()})


# --------------------------------------------------------------------------- case


def load_case(path: PathLike | None = None) -> Case:
    """Load a case file; ``None`` loads the packaged default ``params/paper_case.yaml``.

    The robot, controller, trajectory and tracker paths are relative to the case file's folder
    (absolute paths are used as they are).  ``robot:`` may name a CASPR model folder instead of a
    robot file (e.g. ``caspr/models/CoGiRo``), with the optional ``cable_set:``.
    """
    path = pathlib.Path(path) if path is not None else default_params_dir() / DEFAULT_CASE_FILE
    top = _top(path, _read_yaml(path), ("case",))
    sec = _Section(path, "case", top.get("case"))
    sec.check_keys(("name", "robot", "controller", "trajectory", "tracker"), ("cable_set",))
    name = _string(sec, "name")
    robot = _case_robot(sec)
    files = {k: _case_file(sec, k) for k in ("controller", "trajectory", "tracker")}
    trajectory, initial_state = load_trajectory(files["trajectory"], robot.n_cables, robot)
    return Case(
        name=name,
        robot=robot,
        controller=load_controller(files["controller"], robot.n_cables),
        trajectory=trajectory,
        initial_state=initial_state,
        tracker=load_tracker(files["tracker"]),
        path=str(path),
    )


def _case_robot(sec: _Section) -> RobotParams:
    """``robot:`` a robot YAML file, or a CASPR model folder ``NAME/`` (NAME_bodies.xml and
    NAME_cables.xml, :func:`cdpr_monitor.caspr.load_caspr_model`) with the optional
    ``cable_set:`` (default: the file's default cable set)."""
    target = sec.path.parent / _string(sec, "robot")
    if target.is_dir():
        from .caspr import CasprError, load_caspr_model  # lazy: caspr imports this module

        cable_set = _string(sec, "cable_set") if sec.has("cable_set") else None
        try:
            return load_caspr_model(target, cable_set)
        except CasprError as e:
            sec.fail(f"CASPR model not loaded: {e}", sec.sub("robot"))
    if sec.has("cable_set"):
        sec.fail("a cable set is chosen only for a CASPR model folder (robot: is a file)", sec.sub("cable_set"))
    return load_robot(_case_file(sec, "robot"))


def _case_file(sec: _Section, name: str) -> pathlib.Path:
    target = sec.path.parent / _string(sec, name)
    if not target.is_file():
        sec.fail(f"file not found: {target}", sec.sub(name))
    return target


def default_params_dir() -> pathlib.Path:
    """The params/ folder.

    Looked up in this order: the environment variable ``CDPR_MONITOR_PARAMS``; the repository's
    ``params/`` relative to this file (``src/cdpr_monitor/cdpr_monitor/params.py`` ->
    ``../../../params``); the installed ``share/cdpr_monitor/params`` found with
    ament_index_python (if importable).
    """
    env = os.environ.get(PARAMS_ENV_VAR)
    if env:
        folder = pathlib.Path(env)
        if not folder.is_dir():
            raise ParamsError(f"{PARAMS_ENV_VAR}={env}: not a folder")
        return folder
    repo = pathlib.Path(__file__).resolve().parents[3] / "params"
    if repo.is_dir():
        return repo
    share = _ament_share_params()
    if share is not None:
        return share
    raise ParamsError(
        f"cannot find the params folder: set {PARAMS_ENV_VAR}, or run from the repository, "
        "or install the cdpr_monitor package"
    )


def _ament_share_params() -> pathlib.Path | None:
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return None
    try:
        folder = pathlib.Path(get_package_share_directory("cdpr_monitor")) / "params"
    except (LookupError, ValueError, OSError):
        return None
    return folder if folder.is_dir() else None


# --------------------------------------------------------------------------- labels


def configuration_label(indices: Iterable[int], n_cables: int | None = None) -> str:
    """The paper's label of a cable configuration, from ZERO-based indices.

    Example: ``(2, 3, 4, 5, 6, 7) -> "345678"``. The one-based numbers are sorted. For robots
    with 10 or more cables (``n_cables >= 10``, or, when ``n_cables`` is None, when a number
    is >= 10) they are joined with ",": ``(0, 1, 9, 10) -> "1,2,10,11"``.
    """
    numbers = sorted(int(i) + 1 for i in indices)
    wide = (n_cables is not None and n_cables >= 10) or any(n >= 10 for n in numbers)
    return ("," if wide else "").join(str(n) for n in numbers)


def parse_configuration(label_or_list: str | Iterable[int], n_cables: int) -> tuple[int, ...]:
    """ZERO-based sorted indices of a configuration given as a label or a list.

    A label is the paper's string of one-based cable numbers ("345678"; for ``n_cables >= 10``
    or any label containing "," the numbers are separated by ","). A list holds one-based
    cable numbers. Raises :class:`ParamsError` on unknown or duplicate cables.
    """
    numbers = _label_numbers(label_or_list, n_cables)
    seen: set[int] = set()
    for n in numbers:
        if not 1 <= n <= n_cables:
            raise ParamsError(
                f"configuration {label_or_list!r}: cable {n} does not exist (1..{n_cables})"
            )
        if n in seen:
            raise ParamsError(f"configuration {label_or_list!r}: duplicate cable {n}")
        seen.add(n)
    return tuple(sorted(n - 1 for n in numbers))


def _label_numbers(label_or_list: str | Iterable[int], n_cables: int) -> list[int]:
    if isinstance(label_or_list, str):
        text = label_or_list.strip()
        parts = text.split(",") if ("," in text or n_cables >= 10) else list(text)
        try:
            return [int(p) for p in parts]
        except ValueError:
            raise ParamsError(f"configuration {label_or_list!r}: not a cable label") from None
    numbers = list(label_or_list)
    for n in numbers:
        if not _is_number(n) or int(n) != n:
            raise ParamsError(f"configuration {label_or_list!r}: {n!r} is not a cable number")
    return [int(n) for n in numbers]
