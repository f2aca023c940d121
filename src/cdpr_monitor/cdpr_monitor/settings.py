"""Every setting declared once: type, default, unit, range and description.

The one table of settings, in the manner of ros2_controllers' ``generate_parameter_library``
(one YAML per controller: ``type``, ``default_value``, ``description``, ``read_only``,
``validation: {bounds<>: [lo, hi], one_of<>: [[...]]}``), here as Python objects so that the
library's settings stay statically typed (mypy strict).  Everything else is derived from it, at
import time or, for the nodes' typed parameters, by a generated module checked to be current:

- the library's frozen settings dataclasses take their defaults from it and check their
  values against it (:meth:`Setting.check`): :class:`cdpr_monitor.params.TrackerParams`
  (the keys of a tracker file), :class:`cdpr_monitor.tracker.TrackerSettings` (the same
  settings under the tracker's attribute names, :attr:`Setting.field`) and
  :class:`cdpr_monitor.stream.StreamSettings`;
- :func:`cdpr_monitor.params.load_tracker` reads and checks a tracker file's keys from it;
- the nodes' ROS parameters (type, default, description, range as ``FloatingPointRange`` /
  ``IntegerRange``, read-only or live) are made from it by
  :func:`cdpr_monitor.nodes.parameters.parameters_of`, and docs/nodes.md's parameter tables
  from those (``python -m cdpr_monitor.nodes.paramdoc``);
- each node's typed parameters, one frozen class per node with one typed attribute per
  parameter (:mod:`cdpr_monitor.node_params`, :class:`NodeParams`), are generated from
  :data:`NODES` (``python -m cdpr_monitor.settingsgen --write``), as generate_parameter_library
  generates a ``Params`` struct; a node reads its parameters once into one
  (:func:`cdpr_monitor.nodes.parameters.read_parameters`).

``test/lib/test_settings.py`` and ``test/lib/test_node_params.py`` check that every setting is
declared once and that the library defaults, the node defaults, ``params/tracker.yaml``,
``params/nodes/*.yaml``, the generated classes and the documentation agree with it.

Declared here: the tracker file's settings (:data:`TRACKER`), the tracker's settings no file
sets (:data:`TRACKER_INTERNAL`), the stream tolerances (:data:`STREAM`), the case files
(:data:`CASE_FILES`) and the parameters of the certifier, winch_sim, joint_input,
trajectory_checker and recorder nodes (:data:`CERTIFIER`, :data:`WINCH_SIM`,
:data:`JOINT_INPUT`, :data:`TRAJECTORY_CHECKER`, :data:`RECORDER`); :data:`NODES` gives each
node's whole list (its case files first).  ``bringup`` has options, not parameters: their
defaults are winch_sim's.

ROS-free: the library and the nodes import it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Self

__all__ = [
    "CASE_FILES",
    "CERTIFIER",
    "GROUPS",
    "JOINT_INPUT",
    "KINDS",
    "LIBRARY_GROUPS",
    "NODES",
    "RECORDER",
    "STREAM",
    "TRACKER",
    "TRACKER_INTERNAL",
    "TRAJECTORY_CHECKER",
    "WINCH_SIM",
    "NodeParams",
    "Setting",
    "SettingError",
    "SettingGroup",
    "markdown_table",
    "typed",
]

#: the setting types, as ROS parameter types are named (generate_parameter_library's words)
KINDS = ("bool", "int", "double", "string", "string[]", "double[]")


class SettingError(ValueError):
    """A value a setting refuses: ``group`` (e.g. 'tracker'), ``name`` (the setting), ``value``
    and ``reason`` (why, e.g. 'expected a number >= 0, got -1.0'); the message names them."""

    def __init__(self, group: str, name: str, value: object, reason: str) -> None:
        super().__init__(f"{group} setting {name}: {reason}")
        self.group = group
        self.name = name
        self.value = value
        self.reason = reason


def _g(x: float) -> str:
    return f"{x:g}"


@dataclass(frozen=True)
class Setting:
    """One setting.

    Attributes:
        name: its key (the tracker file's key, the node's parameter name).
        kind: one of :data:`KINDS`.
        default: its default value (a tuple for the array kinds).
        description: what it sets, as ``ros2 param describe`` shows it.
        unit: its SI unit ('' = dimensionless, a count or a text), e.g. 's', 'm', 'deg'.
        lower, upper: inclusive bounds of an int or double (None = unbounded);
            ``lower_open``: the lower bound itself is excluded (> lower).
        one_of: the values a string may take (empty: any).
        read_only: False = may be changed while a node runs (``ros2 param set``).
        constraints: further constraints in words (a ROS descriptor's additional_constraints).
        field: its attribute name in :class:`cdpr_monitor.tracker.TrackerSettings` where that
            differs from ``name`` ('' = the same).
    """

    name: str
    kind: str
    default: Any
    description: str
    unit: str = ""
    lower: float | None = None
    upper: float | None = None
    lower_open: bool = False
    one_of: tuple[str, ...] = ()
    read_only: bool = True
    constraints: str = ""
    field: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise TypeError(f"setting {self.name}: kind {self.kind!r} is not one of {', '.join(KINDS)}")
        if (self.lower is not None or self.upper is not None) and self.kind not in ("int", "double"):
            raise TypeError(f"setting {self.name}: bounds need an int or double setting")
        if self.one_of and self.kind != "string":
            raise TypeError(f"setting {self.name}: one_of needs a string setting")
        self.check(self.default, "declaration")

    @property
    def attribute(self) -> str:
        """The library's attribute name of this setting (``field`` or ``name``)."""
        return self.field or self.name

    @property
    def python_type(self) -> type:
        """The Python type of its value."""
        return {"bool": bool, "int": int, "double": float, "string": str}.get(self.kind, tuple)

    def range_text(self) -> str:
        """Its range in interval notation, e.g. '(0, 180]', '[1, inf)', '' if unbounded."""
        if self.lower is None and self.upper is None:
            return ""
        lo = "-inf" if self.lower is None else _g(self.lower)
        hi = "inf" if self.upper is None else _g(self.upper)
        left = "(" if self.lower_open or self.lower is None else "["
        return f"{left}{lo}, {hi}{']' if self.upper is not None else ')'}"

    def problem(self, value: object) -> str:
        """Why ``value`` is refused ('' if it is accepted): the type, then the range."""
        k = self.kind
        if k == "bool":
            return "" if isinstance(value, bool) else f"expected a boolean, got {value!r}"
        if k == "string":
            if not isinstance(value, str):
                return f"expected a string, got {value!r}"
            if self.one_of and value not in self.one_of:
                return f"unsupported value {value!r} (supported: {', '.join(self.one_of)})"
            return ""
        if k in ("string[]", "double[]"):
            item = str if k == "string[]" else float
            ok = isinstance(value, list | tuple) and all(
                isinstance(x, item) and not isinstance(x, bool) for x in value)
            return "" if ok else f"expected a list of {'strings' if item is str else 'numbers'}, got {value!r}"
        if k == "int":
            if not isinstance(value, int) or isinstance(value, bool):
                return f"expected an integer, got {value!r}"
            if self.lower is not None and value < self.lower:
                return f"expected an integer >= {_g(self.lower)}, got {value}"
        else:
            if not isinstance(value, int | float) or isinstance(value, bool):
                return f"expected a number, got {value!r}"
            if not math.isfinite(value):
                return f"expected a finite number, got {value}"
            if self.lower is not None and self.lower_open and not value > self.lower:
                what = "positive number" if self.lower == 0.0 else f"number > {_g(self.lower)}"
                return f"expected a {what}, got {value}"
            if self.lower is not None and not value >= self.lower:
                return f"expected a number >= {_g(self.lower)}, got {value}"
        if self.upper is not None and not value <= self.upper:
            what = "an angle" if self.unit == "deg" else ("an integer" if k == "int" else "a number")
            unit = f" {self.unit}" if self.unit else ""
            return f"expected {what} in {self.range_text()}{unit}, got {value}"
        return ""

    def check(self, value: object, group: str = "") -> Any:
        """``value`` if this setting accepts it, else :class:`SettingError`."""
        why = self.problem(value)
        if why:
            raise SettingError(group, self.name, value, why)
        return value


class SettingGroup(Mapping[str, Setting]):
    """The settings of one concern (a file section, a node), in their documented order."""

    def __init__(self, name: str, *settings: Setting) -> None:
        self.name = name
        self._settings = {s.name: s for s in settings}
        if len(self._settings) != len(settings):
            raise TypeError(f"settings {name}: a name declared twice")

    def __getitem__(self, name: str) -> Setting:
        return self._settings[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._settings)

    def __len__(self) -> int:
        return len(self._settings)

    def default(self, name: str) -> Any:
        """The default of setting ``name``."""
        return self._settings[name].default

    def defaults(self) -> dict[str, Any]:
        """name -> default, in order."""
        return {n: s.default for n, s in self._settings.items()}

    def check_object(self, obj: object) -> None:
        """Check every setting of this group on the attributes of ``obj`` (by :attr:`Setting.attribute`,
        those it has): :class:`SettingError` naming the first refused one (the attribute's name)."""
        for s in self._settings.values():
            if hasattr(obj, s.attribute):
                value = getattr(obj, s.attribute)
                why = s.problem(value)
                if why:
                    raise SettingError(self.name, s.attribute, value, why)


class NodeParams:
    """The base of a node's typed parameters (:mod:`cdpr_monitor.node_params`, generated): a
    frozen dataclass with one attribute per setting of :attr:`SETTINGS`, of its type (a tuple for
    the array kinds), whose values are checked against their declarations when built
    (:class:`SettingError` naming the first refused one), as generate_parameter_library's
    ``Params`` struct is."""

    SETTINGS: ClassVar[SettingGroup]

    def __post_init__(self) -> None:
        for name, st in self.SETTINGS.items():
            st.check(getattr(self, name), self.SETTINGS.name)

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> Self:
        """From parameter values (name -> value of the declared type; lists for the array
        kinds): the settings not in ``values`` keep their defaults."""
        return cls(**{n: typed(cls.SETTINGS[n], v) for n, v in values.items() if n in cls.SETTINGS})

    def replaced(self, values: Mapping[str, Any]) -> Self:
        """A copy with ``values`` (name -> value) set, checked; names not declared are ignored
        (a live parameter update: the node keeps the new object)."""
        return type(self)(**{**self.values(), **{n: typed(self.SETTINGS[n], v) for n, v in values.items()
                                                  if n in self.SETTINGS}})

    def values(self) -> dict[str, Any]:
        """name -> value, in the declared order."""
        return {n: getattr(self, n) for n in self.SETTINGS}


def typed(st: Setting, value: Any) -> Any:
    """``value`` as a :class:`NodeParams` attribute holds it: a tuple for the array kinds, a
    float for an integer given to a double (the rest is checked by the dataclass)."""
    if st.kind.endswith("[]") and isinstance(value, list | tuple):
        return tuple(float(v) if st.kind == "double[]" and type(v) is int else v for v in value)
    if st.kind == "double" and type(value) is int:
        return float(value)
    return value


def _shown(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"`{value:g}`"
    if isinstance(value, str):
        return f"`'{value}'`"
    return f"`{value}`"


def markdown_table(group: SettingGroup) -> str:
    """The Markdown table of a group of settings (key, type, default, unit, range, description):
    docs/nodes.md's table of the tracker file (``python -m cdpr_monitor.nodes.paramdoc``)."""
    out = ["| key | type | default | unit | range | description |", "| --- | --- | --- | --- | --- | --- |"]
    for name, st in group.items():
        rng = st.range_text() or (", ".join(f"`{v}`" for v in st.one_of) if st.one_of else "")
        out.append(f"| `{name}` | {st.kind} | {_shown(st.default)} | {st.unit or '-'} | {rng or '-'} | "
                   f"{st.description.replace('|', '/')} |")
    return "\n".join(out)


# --------------------------------------------------------------------------- tracker file

#: The tracker file's settings (top key ``tracker:``, ``params/tracker.yaml``): the keys of
#: :class:`cdpr_monitor.params.TrackerParams`; :class:`cdpr_monitor.tracker.TrackerSettings`
#: holds them under their ``field`` names.
TRACKER = SettingGroup(
    "tracker",
    # below ~2e-10 s double precision cannot resolve the paper case
    Setting("epsilon", "double", 1.0e-9, "smallest time step of the adaptive halving", "s", lower=0.0,
            lower_open=True),
    Setting("max_subdivision_depth", "int", 40, "maximal number of halvings of one time step", lower=1,
            field="max_depth"),
    Setting("krawczyk_inflation", "double", 2.0, "inflation factor around a point solution before the "
            "Krawczyk test", lower=1.0, field="inflation"),
    Setting("successor_probe", "double", 0.0, "offset t_alpha after an event enclosure's upper bound where the "
            "successor's feasibility is tested (0: at the upper bound)", "s", lower=0.0),
    # from the measured distribution of certifications per segment (scripts/work_distribution.py,
    # docs/performance.md "The work bound"): 125 000 segments of the paper circle, the
    # high-gain circle and 15 sweep seeds, p99.99 744, max 992 (seed 36 run 2), none above
    # 1000; about 50 us each in the compiled kernel (quiet machine): <= ~50 ms per segment
    Setting("max_certifications", "int", 1000, "work bound: certifications per segment, acquisition included; "
            "when reached the rest of the segment is UNCERTAIN", lower=1),
    # 10 nm: far below a cable's elastic stretch, far above the ~1e-10 m margin
    # enclosures of the paper case at rest
    Setting("near_taut_tolerance", "double", 1.0e-8, "tolerance delta of the NEAR_TAUT status: a slack margin "
            "enclosed in [-delta, delta] is reported within delta of taut", "m", lower=0.0, field="near_taut"),
    # C(8,6) + C(8,5) = 84 for CoGiRo; C(12,6) + C(12,5) = 1716
    Setting("acquisition_limit", "int", 2000, "most configurations certified by one re-acquisition; with more "
            "candidates only those formed from the cables nearest to taut at the pose guess are tried", lower=1),
    Setting("acquisition_search", "string", "local", "re-acquisition search: local (from the pose guess) or wide "
            "(also from the guess rotated about the vertical: finds other branches, reports ambiguity)",
            one_of=("local", "wide")),
    Setting("acquisition_yaw_step", "double", 30.0, "angle between the start poses of the wide search", "deg",
            lower=0.0, lower_open=True, upper=180.0),
    Setting("acquisition_reach", "double", 0.05, "the local search takes a configuration only if its certified "
            "pose box lies within this distance of the pose guess (each coordinate of the 4 reference points); "
            "one farther away is another equilibrium branch, reported and not taken", "m", lower=0.0,
            lower_open=True),
    Setting("acquisition_backoff", "int", 16, "most segments between two acquisition attempts while the track "
            "stays lost (the wait doubles after each failed attempt, from 1; 1 = every segment)", lower=1),
    # a continuous change moves the pose by micrometres within the successor window
    Setting("successor_reach", "double", 0.01, "a successor candidate certified feasible counts only if its pose "
            "box lies within this distance of the pose at the change (each coordinate of the 4 reference "
            "points); one farther away is another equilibrium branch, named in the change's reason", "m",
            lower=0.0, lower_open=True),
)


#: The tracker's settings that no tracker file sets (a library caller may, e.g. ``backend``):
#: :class:`cdpr_monitor.tracker.TrackerSettings` takes their defaults from here.
TRACKER_INTERNAL = SettingGroup(
    "tracker_internal",
    Setting("method", "string", "gauss", "statics method of the certification: gauss (Gaussian elimination, "
            "the paper's) or krawczyk (the linear Krawczyk operator over the box)", one_of=("gauss", "krawczyk")),
    Setting("successor_window", "double", 1e-5, "time after an event enclosure's upper bound up to which the "
            "successor configuration may be certified", "s", lower=0.0),
    # "near the pose": a candidate without equilibrium (tensions >= 0) at every pose within this
    # distance (each coordinate of the 4 reference points) is excluded
    Setting("successor_radius", "double", 1e-3, "distance (each coordinate of the 4 reference points) within "
            "which a successor candidate proven to have no equilibrium is excluded", "m", lower=0.0),
    Setting("backend", "string", "compiled",
            "certification backend: compiled (the numba kernel) or reference (numpy, 20-100x slower)",
            one_of=("compiled", "reference")),
)


# --------------------------------------------------------------------------- stream checks

#: The tolerances of the stream checks (:class:`cdpr_monitor.stream.StreamSettings`), also the
#: certifier's parameters of the same names.
STREAM = SettingGroup(
    "stream",
    Setting("time_tolerance", "double", 0.0, "allowed mismatch between a segment's start and the previous end "
            "beyond what rounding explains, s (0: the exact model, docs/nodes.md 'Stream rules')", "s",
            lower=0.0, upper=1.0),
    Setting("length_tolerance", "double", 0.0, "allowed mismatch between a segment's start lengths and the "
            "previous segment's model at its end beyond what rounding and the measurement bounds explain, m (0: "
            "the exact model)", "m", lower=0.0, upper=1.0),
    Setting("velocity_tolerance", "double", 0.0, "allowed mismatch between a segment's start actuator velocities "
            "and the previous segment's model at its end beyond what rounding and the measurement bounds "
            "explain, m/s (0: the exact model)", "m/s", lower=0.0, upper=10.0),
)


# --------------------------------------------------------------------------- certifier node

#: The certifier node's parameters after its case-file parameters, in their documented order.
CERTIFIER = SettingGroup(
    "certifier",
    Setting("initial_configuration", "string", "",
            "taut cables at segment 0, e.g. '345678'; '' = the case's initial state; 'acquire' = certify it from "
            "the first segment. A declared configuration is certified at the first segment's start before "
            "anything is published in its name; if it does not hold there it is refused (ERROR DATA_FAULT alarm "
            "naming the failing cables) and the configuration is acquired instead"),
    STREAM["time_tolerance"],
    Setting("diagnostics_period", "double", 1.0, "period of /diagnostics, s (wall)", "s", lower=0.01, upper=60.0),
    Setting("lag_warning", "double", 1.0, "wall-clock lag behind the winch above which diagnostics WARN, s", "s",
            lower=0.0, upper=1.0e6, read_only=False),
    Setting("markers_every", "int", 20, "publish cable_markers every n-th segment (20: 50 Hz at 1 kHz, plenty for "
            "RViz / Foxglove; 1 = every segment, which costs about a quarter of a millisecond per segment)",
            lower=1, upper=1_000_000, read_only=False),
    Setting("pose_every", "int", 10, "publish platform_pose every n-th certified segment (10: 100 Hz at 1 kHz, "
            "for RViz / Foxglove; every CableState carries the same pose, the certified box's midpoint; 1 = every "
            "one: one more message per segment for every subscriber, the recorder's included)",
            lower=1, upper=1_000_000, read_only=False),
    STREAM["length_tolerance"],
    STREAM["velocity_tolerance"],
    Setting("stall_timeout", "double", 2.0, "wall s without winch_state (once a stream has started) after which "
            "the stream is reported stalled (DATA_FAULT WARN, diagnostics WARN); 0 = never", "s", lower=0.0,
            upper=3600.0),
    Setting("max_queue", "int", 300_000, "WinchStates waiting for the worker at most (about 0.3 kB each); "
            "beyond, arrivals are dropped and reported (DATA_FAULT, GAP states, segments_dropped)", lower=1,
            upper=100_000_000),
    Setting("thread_priority", "int", 10, "SCHED_FIFO priority of the worker thread that certifies the segments "
            "(Linux; 0 = the normal scheduler). Lets a certifier that fell behind catch up on a loaded machine. "
            "Needs CAP_SYS_NICE or an rtprio limit; if refused, the worker runs normally and the log and "
            "/diagnostics (worker_scheduling) say so", lower=0, upper=98),
    Setting("cpu_dma_latency", "int", -1, "while the certifier is active, hold a Linux PM QoS request of this "
            "many us on /dev/cpu_dma_latency (as cyclictest does): 0 = idle CPUs poll instead of halting, so that "
            "a 1 kHz stream finds them awake with warm caches (less CPU per segment and lower latency, at the cost "
            "of power, and of host CPU on a virtual machine). Machine-wide while held. Needs write access to "
            "/dev/cpu_dma_latency (root); if refused, nothing is held and the log and /diagnostics "
            "(cpu_dma_latency) say so; -1 = leave the machine as it is", "us", lower=-1, upper=100_000_000),
    Setting("change_history", "int", 100, "configuration changes, and withdrawals, kept for late subscribers "
            "(TRANSIENT_LOCAL depth)", lower=1, upper=100_000),
    Setting("max_gap_states", "int", 100, "at most this many GAP CableStates per gap (one per missing segment)",
            lower=1, upper=1_000_000),
    Setting("alarm_history", "int", 1000, "slack alarms kept for subscribers that match later, e.g. after a "
            "restart (TRANSIENT_LOCAL depth)", lower=1, upper=100_000),
    Setting("start_hold", "double", 5.0, "wall s the worker holds its first publication after start until every "
            "subscription the ROS graph shows on cable_state, slack_alarm and configuration_change is matched "
            "(the segments queue meanwhile, nothing is lost); 0 = do not wait", "s", lower=0.0, upper=600.0),
    Setting("autostart", "bool", True,
            "configure and activate the node (a managed, lifecycle node) when it starts, so that it certifies at "
            "once; false = stay unconfigured until a lifecycle manager (or ros2 lifecycle set) configures and "
            "activates it through ~/change_state"),
)


# --------------------------------------------------------------------------- other nodes

#: The winch_sim node's parameters after its case-file parameters, in their documented order.
WINCH_SIM = SettingGroup(
    "winch_sim",
    Setting("gain", "double", 0.0,
            "outer-loop gain K, 1/s (0 = the controller file's)",
            unit="1/s", lower=0.0, upper=10000.0),
    Setting("actuator_time_constant", "double", 0.0,
            "first-order actuator time constant t_a, s (0 = the file's)",
            unit="s", lower=0.0, upper=10.0),
    Setting("inner_period", "double", 0.0,
            "inner loop (segment) period, s (0 = the file's)",
            unit="s", lower=0.0, upper=1.0),
    Setting("outer_period", "double", 0.0,
            "outer loop period, s; integer multiple >= 2 of inner_period (0 = the file's)",
            unit="s", lower=0.0, upper=10.0),
    Setting("duration", "double", 0.2,
            "simulated time to run, s (0 = the trajectory's duration)",
            unit="s", lower=0.0, upper=1000000.0),
    Setting("rate", "double", 0.0,
            "real-time factor (1 = real time); 0 = as fast as the certifier acknowledges (flow control on "
            "cable_state)",
            lower=0.0, upper=1000.0, read_only=False),
    Setting("publish_clock", "bool", True,
            "publish /clock (rosgraph_msgs/Clock) with the segment start times"),
    Setting("joint_states_every", "int", 10,
            "output winch_state: publish joint_states (the cable lengths, for robot_state_publisher and RViz) "
            "every n-th segment and with the last (10: 100 Hz at 1 kHz; every WinchState carries the same lengths; "
            "1 = every segment: one more message per segment for every subscriber, the recorder's included); "
            "output standard publishes every sample (joint_input reads them)",
            lower=1, upper=1_000_000, read_only=False),
    Setting("max_in_flight", "int", 8,
            "flow-control window: segments published ahead of the last cable_state acknowledgement; 0 = "
            "unlimited (only with rate > 0)",
            lower=0, upper=1000000, read_only=False),
    Setting("wait_for_certifiers", "int", 1,
            "start once this many certifiers said ready (kernel loaded, subscribed) on 'ready' and their "
            "winch_state subscriptions (and, with flow control, cable_state publishers) are matched; 0 = do "
            "not wait for any",
            lower=0, upper=1000),
    Setting("wait_for_recorder", "bool", True,
            "also wait for a ready recorder (bag open, subscribed), so that the bag holds the run from "
            "segment 0 whatever the start order; false = do not (no recorder, or a recorder that may join "
            "late: it then says so)"),
    Setting("recorder_timeout", "double", 0.0,
            "with wait_for_recorder: once everything else is there, start without a recorder after this many "
            "wall s, with a warning; 0 = wait as long as it takes",
            unit="s", lower=0.0, upper=3600.0),
    Setting("exit_when_done", "bool", True,
            "exit once the run is over: every segment published (the last with last_segment true) and, when "
            "certifiers were waited for, acknowledged; false = stay up idle, the stream publishers withdrawn "
            "(a next run by another publisher is no second publisher)"),
    Setting("wait_for_subscribers", "int", 0,
            "and for at least this many winch_state subscriptions (any node; joint_states with output "
            "standard)",
            lower=0, upper=1000),
    Setting("start_delay", "double", 0.5,
            "wall time to wait once all the above are there (discovery of the other topics), s",
            unit="s", lower=0.0, upper=60.0),
    Setting("output", "string", "winch_state",
            "winch_state (cdpr_msgs/WinchState and joint_states of the cable lengths) or standard (what a "
            "ros2_control robot publishes: joint_states in rad with quantised encoder positions, velocity "
            "commands on velocity_controller/commands; joint_input converts them, and the start then also "
            "waits for a ready joint_input)",
            one_of=("winch_state", "standard")),
    Setting("joints", "string[]", (),
            "output standard: the winch joint names of cables 1..m; [] = winch_1..winch_m"),
    Setting("length_scale", "double[]", (0.0625,),
            "output standard: cable length per joint angle, m/rad (drum radius): one value or one per joint",
            unit="m/rad"),
    Setting("length_offset", "double[]", (0.0,),
            "output standard: cable length at joint position 0, m: one value or one per joint",
            unit="m"),
    Setting("counts_per_revolution", "double[]", (1048576.0,),
            "output standard: encoder counts per joint revolution (positions are truncated to whole counts); "
            "0 = not quantised: one value or one per joint"),
    Setting("trajectory_source", "string", "file",
            "file (the trajectory file's trajectory) or topic (plans received as "
            "trajectory_msgs/MultiDOFJointTrajectory on planned_trajectory; the platform holds the trajectory"
            " file's start pose until the first, and each plan's last pose after it; duration 0 = no set end)",
            one_of=("file", "topic")),
    Setting("plan_joint", "string", "platform",
            "trajectory_source topic: the one joint name a plan must have (the platform)"),
    Setting("plan_position_tolerance", "double", 0.001,
            "trajectory_source topic: largest jump of the desired position accepted at a plan's start, m",
            unit="m", lower=0.0, upper=100.0),
    Setting("plan_orientation_tolerance", "double", 0.01,
            "trajectory_source topic: largest jump of the desired orientation accepted at a plan's start "
            "(angle of the relative rotation), rad",
            unit="rad", lower=0.0, upper=3.15),
)


#: The joint_input node's parameters after its case-file parameters, in their documented order.
JOINT_INPUT = SettingGroup(
    "joint_input",
    Setting("joints", "string[]", (),
            "winch joint names in cable order (the JointState names of cables 1..m); [] = winch_1..winch_m "
            "(m: the robot file's cables)"),
    Setting("command_joints", "string[]", (),
            "the velocity controller's joints, in the order of its commands' data; [] = joints"),
    Setting("length_scale", "double[]", (0.0625,),
            "cable length per joint angle, m/rad (the drum radius; negative if the cable pays out for a "
            "negative angle): one value for every joint or one per joint",
            unit="m/rad"),
    Setting("length_offset", "double[]", (0.0,),
            "cable length at joint position 0, m: one value or one per joint",
            unit="m"),
    Setting("counts_per_revolution", "double[]", (1048576.0,),
            "encoder counts per joint revolution (the position is a whole number of counts; the length error "
            "counts one whole count); 0 = positions not quantised: one value or one per joint"),
    Setting("calibration_error", "double[]", (0.0,),
            "bound on the error of length_offset + length_scale * position beyond quantisation (calibration, "
            "drum radius), m: one value or one per joint",
            unit="m"),
    Setting("velocity_error", "double[]", (0.0,),
            "bound on the error of the JointState velocity (times length_scale), m/s: one value or one per "
            "joint (estimated velocities get their own derived error)",
            unit="m/s"),
    Setting("velocity_source", "string", "auto",
            "start velocities: joint_states (required in each sample), estimate (from two lengths under the "
            "winch model), auto (the sample's if it has velocities, else estimated)",
            one_of=("auto", "joint_states", "estimate")),
    Setting("actuator_time_constant", "double", 0.0,
            "nominal first-order actuator time constant t_a, s (0 = the controller file's)",
            unit="s", lower=0.0, upper=10.0),
    Setting("time_constant_min", "double", 0.0,
            "smallest true t_a, s (0 with time_constant_max 0 = exactly actuator_time_constant)",
            unit="s", lower=0.0, upper=10.0),
    Setting("time_constant_max", "double", 0.0,
            "largest true t_a, s",
            unit="s", lower=0.0, upper=10.0),
    Setting("max_segment_duration", "double", 0.0,
            "refuse a segment longer than this, s (samples lost: a command may have been applied in between, "
            "and the winch model holds one command per segment); the samples lost are counted (samples_lost);"
            " 0 = 1.5 x sample_period (give a large value, e.g. 3600, for no limit)",
            unit="s", lower=0.0, upper=3600.0),
    Setting("sample_period", "double", 0.0,
            "expected period of the JointStates (the joint state broadcaster's, i.e. the controller manager's"
            " update period), s; 0 = the controller file's inner_period",
            unit="s", lower=0.0, upper=60.0),
    Setting("bounds", "bool", True,
            "publish the measurement bounds; false = exact segments (the certificates are then about the "
            "converted floats only: simulations without encoders)"),
    Setting("wait_for_certifiers", "int", 1,
            "start converting once this many certifiers said ready on 'ready' with a matched winch_state "
            "subscription (earlier samples are dropped, counted); 0 = at once",
            lower=0, upper=1000),
    Setting("poll_period", "double", 0.001,
            "take the JointStates and commands every this many s (wall) and convert them in the order of "
            "their DDS reception times (whatever the executor's callback order)",
            unit="s", lower=0.0001, upper=1.0),
    Setting("diagnostics_period", "double", 1.0,
            "period of /diagnostics, s (wall)",
            unit="s", lower=0.01, upper=60.0),
    Setting("log_period", "double", 5.0,
            "faults of one kind are logged at most once per this many s (wall; the first at once, then a "
            "count)",
            unit="s", lower=0.0, upper=3600.0, read_only=False),
)


#: The trajectory_checker node's parameters after its case-file parameters, in their documented order.
TRAJECTORY_CHECKER = SettingGroup(
    "trajectory_checker",
    Setting("action_name", "string", "check_trajectory",
            "name of the CheckTrajectory action (relative: in the node's namespace)"),
    Setting("feedback_period", "double", 0.1,
            "plan time between two feedback messages, s",
            unit="s", lower=0.001, upper=3600.0),
    Setting("max_duration", "double", 3600.0,
            "refuse a plan longer than this, s (bounds the work of one goal)",
            unit="s", lower=0.001, upper=1000000.0),
    TRACKER_INTERNAL["backend"],
    Setting("forecast_plans", "bool", True,
            "forecast every plan winch_sim accepts (planned_trajectory, plan_status) and publish it on "
            "forecast (cdpr_msgs/Forecast); needs winch_sim's case files"),
    Setting("plan_joint", "string", "platform",
            "forecast_plans: the plan joint name (winch_sim's plan_joint)"),
    Setting("plan_start_tolerance", "double", 0.01,
            "forecast_plans: distance between a plan's first pose and the certified pose at its start beyond "
            "which the forecast says the plan starts elsewhere, m",
            unit="m", lower=0.0, upper=100.0),
    Setting("plan_start_angle_tolerance", "double", 0.01,
            "forecast_plans: the same for the orientation (angle), rad",
            unit="rad", lower=0.0, upper=3.2),
    Setting("live_enclosure_width", "double", 0.0,
            "forecast_plans: the change enclosures of a plan forecast from a later start (a live state) are "
            "published widened by this on each side (outward rounded), so that each holds every certified live "
            "enclosure of the same change no wider than this, s; 0 = the tracker's bound for a change with no "
            "undecided stretch before it in its segment (tracker.change_width_bound: 1.31e-4 s with the default "
            "tracker file; docs/forecast.md)",
            unit="s", lower=0.0, upper=1.0),
)

#: The recorder node's parameters, in their documented order.
RECORDER = SettingGroup(
    "recorder",
    # the suite's topic names (nodes/topics.py SUITE_TOPICS, ROS-side; nodes/recorder.py checks at
    # import that this default is exactly those names, in their order)
    Setting("topics", "string[]", ("winch_state", "joint_states", "cable_state", "configuration_change",
                                   "slack_alarm", "platform_pose", "cable_markers", "/diagnostics", "/clock",
                                   "velocity_controller/commands", "withdrawal", "planned_trajectory",
                                   "plan_status", "forecast"),
            "topics to record (relative names follow the node's namespace); types of the suite's topics are known, "
            "others are taken from the graph when they appear"),
    Setting("output", "string", "", "bag folder to create ('' = bags/rosbag2_<date-time>)"),
    Setting("compression", "string", "zstd", "chunk compression: zstd, lz4 or none",
            one_of=("zstd", "lz4", "none")),
    Setting("chunk_size", "int", 1024 * 1024, "chunk size, bytes (uncompressed); kill -9 loses at most the open "
            "chunk", "B", lower=1024, upper=1 << 30),
    Setting("flush_period", "double", 1.0, "write the open chunk to the file at least every this many s (wall), so "
            "that kill -9 loses at most this much; 0 = only when a chunk is full", "s", lower=0.0, upper=3600.0),
    Setting("max_bag_size", "int", 0, "split files at this size, bytes (0 = never)", "B", lower=0, upper=1 << 50),
    Setting("max_bag_duration", "double", 0.0, "split files after this much time, s (0 = never)", "s", lower=0.0,
            upper=1.0e9),
    Setting("poll_period", "double", 0.01, "take the recorded topics' messages in batches every this many s (wall, "
            "also on sim time; their subscriptions belong to the hidden node _<name>_inbox, which nobody spins); 0 = "
            "one callback per message (several times the CPU per message at 1 kHz)", "s", lower=0.0, upper=1.0),
    Setting("discovery_period", "double", 0.5, "period of the graph look-up for topics of unknown type and for type "
            "hashes, s", "s", lower=0.01, upper=3600.0),
)


# --------------------------------------------------------------------------- case files

#: The case file and the part files replacing the case's (:func:`cdpr_monitor.nodes.cases.load_case`):
#: read-only paths, '' = the case's own; each node declares those it reads first (:data:`NODES`).
CASE_FILES = SettingGroup(
    "case_files",
    Setting("case_file", "string", "", "case file (YAML); '' = params/paper_case.yaml"),
    Setting("robot_file", "string", "", "robot file replacing the case's ('' = the case's)"),
    Setting("controller_file", "string", "", "controller file replacing the case's ('' = the case's)"),
    Setting("trajectory_file", "string", "", "trajectory + initial state file replacing the case's ('' = the "
            "case's)"),
    Setting("tracker_file", "string", "", "tracker settings file replacing the case's ('' = the case's)"),
)


def _node(group: SettingGroup, *files: str) -> SettingGroup:
    """A node's parameters: ``case_file``, the part files ``files`` (e.g. 'robot'), then ``group``."""
    parts = [CASE_FILES["case_file"], *(CASE_FILES[f"{f}_file"] for f in files)]
    return SettingGroup(group.name, *parts, *group.values())


#: node executable -> every parameter it declares, in its documented order (docs/nodes.md): the
#: typed parameter classes of :mod:`cdpr_monitor.node_params` are generated from these
#: (``python -m cdpr_monitor.settingsgen``)
NODES: dict[str, SettingGroup] = {
    "winch_sim": _node(WINCH_SIM, "robot", "controller", "trajectory"),
    "certifier": _node(CERTIFIER, "robot", "trajectory", "tracker"),
    "recorder": RECORDER,
    "joint_input": _node(JOINT_INPUT, "robot", "controller"),
    "trajectory_checker": _node(TRAJECTORY_CHECKER, "robot", "controller", "trajectory", "tracker"),
}

#: every group, by name
GROUPS: dict[str, SettingGroup] = {g.name: g for g in (TRACKER, TRACKER_INTERNAL, STREAM, CASE_FILES, CERTIFIER,
                                                       WINCH_SIM, JOINT_INPUT, TRAJECTORY_CHECKER, RECORDER)}
#: the groups of the library's settings (the others are node parameters)
LIBRARY_GROUPS = ("tracker", "tracker_internal", "stream")
