"""Conversions and QoS shared by the cdpr_monitor nodes (no node in here).

Topic names are relative (they follow the node's namespace) except ``/diagnostics`` and
``/clock``.  Times in message headers are *simulated* time (the segment times), frame "world".
"""

from __future__ import annotations

import argparse
import array
import dataclasses
import io
import math
import os
import signal
import struct
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException, ParameterException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from cdpr_msgs.msg import CableState, ConfigurationChange, WinchState

from .. import params
from ..certify import Status
from ..kinematics import pose_from_unknowns, position_box
from ..model import Model
from ..params import configuration_label
from ..tracker import ConfigurationChange as Change
from ..tracker import SegmentReport, bounds_time_range
from ..winch import WinchSegment

FRAME = "world"

# topic name -> message type (``pkg/msg/Type``) of every topic of the suite
TOPIC_WINCH_STATE = "winch_state"
TOPIC_JOINT_STATES = "joint_states"
TOPIC_CABLE_STATE = "cable_state"
TOPIC_CHANGE = "configuration_change"
TOPIC_ALARM = "slack_alarm"
TOPIC_POSE = "platform_pose"
TOPIC_MARKERS = "cable_markers"
TOPIC_DIAGNOSTICS = "/diagnostics"
TOPIC_CLOCK = "/clock"
TOPIC_READY = "ready"  # diagnostic_msgs/DiagnosticStatus, TRANSIENT_LOCAL: see ReadyAnnouncer

SUITE_TOPICS: dict[str, str] = {
    TOPIC_WINCH_STATE: "cdpr_msgs/msg/WinchState",
    TOPIC_JOINT_STATES: "sensor_msgs/msg/JointState",
    TOPIC_CABLE_STATE: "cdpr_msgs/msg/CableState",
    TOPIC_CHANGE: "cdpr_msgs/msg/ConfigurationChange",
    TOPIC_ALARM: "cdpr_msgs/msg/SlackAlarm",
    TOPIC_POSE: "geometry_msgs/msg/PoseStamped",
    TOPIC_MARKERS: "visualization_msgs/msg/MarkerArray",
    TOPIC_DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    TOPIC_CLOCK: "rosgraph_msgs/msg/Clock",
}

STREAM_DEPTH = 1000

#: Fast DDS profiles file (params/): default DataReader resource limits of 100 000 samples
DDS_PROFILES_FILE = "fastdds_profiles.xml"


def use_dds_profiles() -> str:
    """Point Fast DDS at ``params/fastdds_profiles.xml`` unless the user chose a profiles file
    (``FASTRTPS_DEFAULT_PROFILES_FILE`` or ``FASTDDS_DEFAULT_PROFILES_FILE``); returns the file
    in use ('' if none).  Must run before the first ``rclpy.init`` of the process: it is called
    when this module is imported, which every node module does.

    Fast DDS keeps at most 5000 samples per reader by default whatever the QoS depth, and what a
    reader cannot hold is lost without notice (measured: KEEP_ALL and KEEP_LAST(20000) readers
    both stopped at 5000 of 8000): the recorder lost 10 000 of 15 000 segments of a 5 kHz burst.
    The file raises that limit; the ROS QoS of each subscription still applies."""
    for var in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE"):
        if os.environ.get(var):
            return os.environ[var]
    try:
        path = params.default_params_dir() / DDS_PROFILES_FILE
    except params.ParamsError:
        return ""
    if not path.is_file():
        return ""
    os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(path)
    return str(path)


use_dds_profiles()


_NOT_OURS = ("use_sim_time", "start_type_description_service")


class ParameterError(ValueError):
    """A node parameter (or a file it names) that cannot be used; the message names it."""


_TYPE_NAMES = {
    ParameterType.PARAMETER_BOOL: "a boolean",
    ParameterType.PARAMETER_INTEGER: "an integer",
    ParameterType.PARAMETER_DOUBLE: "a number (double)",
    ParameterType.PARAMETER_STRING: "a string",
    ParameterType.PARAMETER_STRING_ARRAY: "a list of strings",
}


#: a node's parameter table: name -> (default, descriptor), declared by :func:`declare_parameters`
ParameterTable = dict[str, tuple[object, ParameterDescriptor]]


def parameter(
    default: object,
    description: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    live: bool = False,
    constraints: str = "",
) -> tuple[object, ParameterDescriptor]:
    """One entry of a node's parameter table: ``(default, descriptor)``.

    The type follows the default (bool, int, float, str, list of str); ``lo``/``hi`` give the
    inclusive range of an int or float parameter (both or neither); ``live`` parameters may be
    changed while the node runs (``ros2 param set``), the others are read-only.  The
    description is what ``ros2 param describe`` shows: state the unit."""
    if isinstance(default, bool):
        kind = ParameterType.PARAMETER_BOOL
    elif isinstance(default, int):
        kind = ParameterType.PARAMETER_INTEGER
    elif isinstance(default, float):
        kind = ParameterType.PARAMETER_DOUBLE
    elif isinstance(default, str):
        kind = ParameterType.PARAMETER_STRING
    elif isinstance(default, list) and all(isinstance(x, str) for x in default):
        kind = ParameterType.PARAMETER_STRING_ARRAY
    else:
        raise TypeError(f"parameter default {default!r}: no parameter type for {type(default).__name__}")
    d = ParameterDescriptor(type=kind, description=description, read_only=not live,
                            additional_constraints=constraints)
    if (lo is None) != (hi is None):
        raise TypeError(f"parameter {description!r}: give both lo and hi, or neither")
    if lo is not None and hi is not None:
        if kind == ParameterType.PARAMETER_INTEGER:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        elif kind == ParameterType.PARAMETER_DOUBLE:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
        else:
            raise TypeError(f"parameter {description!r}: a range needs an int or float default")
    return default, d


def _range_text(d: ParameterDescriptor) -> str:
    if d.integer_range:
        r = d.integer_range[0]
        return f"[{r.from_value}, {r.to_value}]"
    if d.floating_point_range:
        r = d.floating_point_range[0]
        return f"[{r.from_value:g}, {r.to_value:g}]"
    return ""


def parameter_table(table: ParameterTable) -> str:
    """The Markdown table of a node's parameters (docs/nodes.md is checked against it by
    ``test/test_names.py``): name, type and range, default, live or read-only, description."""
    kinds = {ParameterType.PARAMETER_BOOL: "bool", ParameterType.PARAMETER_INTEGER: "int",
             ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_STRING: "string",
             ParameterType.PARAMETER_STRING_ARRAY: "string[]"}
    out = ["| name | type | default | changes | description |", "| --- | --- | --- | --- | --- |"]
    for name, (default, d) in table.items():
        kind = " ".join(x for x in (kinds.get(int(d.type), "?"), _range_text(d)) if x)
        if isinstance(default, bool):
            shown = "true" if default else "false"
        elif isinstance(default, list):
            shown = ", ".join(f"`{x}`" for x in default)
        elif isinstance(default, str):
            shown = f"`'{default}'`"
        else:
            shown = f"`{default:g}`" if isinstance(default, float) else f"`{default}`"
        desc = d.description + (f" ({d.additional_constraints})" if d.additional_constraints else "")
        out.append(f"| `{name}` | {kind} | {shown} | {'read-only' if d.read_only else 'live'} | "
                   f"{desc.replace('|', '/')} |")
    return "\n".join(out)


def coerce_parameter(param: Parameter, kind: int) -> Parameter:
    """``param`` as the declared type ``kind`` where that loses nothing: an integer for a double
    (``-p duration:=20``) and an integer for a string (``-p initial_configuration:=345678``,
    which the ROS argument parser reads as an integer).  Anything else is returned as is (the
    declaration then refuses it with a type error)."""
    if param.type_ == Parameter.Type.INTEGER:
        if kind == ParameterType.PARAMETER_DOUBLE and abs(param.value) <= 2**53:
            return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
        if kind == ParameterType.PARAMETER_STRING:
            return Parameter(param.name, Parameter.Type.STRING, str(param.value))
    return param


def declare_parameters(
    node: Any, table: ParameterTable, shared: Iterable[str] = ()
) -> dict[str, Any]:
    """Declare every parameter of ``table`` (name -> (default, descriptor)) on ``node`` and return
    their values.

    Overrides (``-p``, parameter files) of an integer for a double or a string are converted
    (:func:`coerce_parameter`), at start and on later set requests.  A refused value raises
    :class:`ParameterError` naming the parameter and why; so does a parameter given to the node
    that it does not declare (rclpy would drop it silently), unless it is in ``shared`` (names
    that another node of the same process declares, see ``bringup``)."""
    overrides = getattr(node, "_parameter_overrides", {})
    kinds = {name: int(d.type) for name, (_, d) in table.items()}
    for name, (default, descriptor) in table.items():
        given = overrides.get(name)
        if given is not None:
            overrides[name] = coerce_parameter(given, kinds[name])
        try:
            node.declare_parameter(name, default, descriptor)
        except InvalidParameterTypeException:
            value = overrides[name].value if name in overrides else default
            raise ParameterError(
                f"parameter '{name}': wrong type: {value!r} is not {_TYPE_NAMES.get(kinds[name], 'of its type')}"
                + (f" (quote a text: -p \"{name}:='...'\")" if kinds[name] == ParameterType.PARAMETER_STRING else "")
            ) from None
        except InvalidParameterValueException as err:
            reason = str(err).split("Reason: ", 1)[-1].rsplit(f": {name}", 1)[0]
            raise ParameterError(f"parameter '{name}': {reason}") from None
    reject_unknown_parameters(node, shared)

    def coerce_all(changed: list[Parameter]) -> list[Parameter]:
        return [coerce_parameter(q, kinds[q.name]) if q.name in kinds else q for q in changed]

    node.add_pre_set_parameters_callback(coerce_all)
    return {name: node.get_parameter(name).value for name in table}


def reject_unknown_parameters(node: Any, shared: Iterable[str] = ()) -> None:
    """Raise :class:`ParameterError` naming every parameter given to ``node`` (parameter file,
    ``-p``, overrides) that it does not declare and that is not in ``shared``: rclpy silently
    drops them, so a misspelt key would otherwise be ignored."""
    known = set(shared)
    unknown = sorted(
        name
        for name in getattr(node, "_parameter_overrides", {})
        if not node.has_parameter(name) and name not in _NOT_OURS and name not in known
        and not name.startswith("qos_overrides.")
    )
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)} (misspelt?)")


def stream_qos(depth: int = STREAM_DEPTH) -> QoSProfile:
    """Per-segment data streams: RELIABLE, KEEP_LAST(depth), VOLATILE.

    A deep history so that a burst (flow-control window, 1 kHz) never overwrites an
    unacknowledged sample of a reliable reader.
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def input_qos() -> QoSProfile:
    """What the certifier asks of ``winch_state``: RELIABLE, KEEP_ALL (nothing dropped)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        depth=STREAM_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def latched_qos(depth: int = 100) -> QoSProfile:
    """``configuration_change``: RELIABLE, KEEP_LAST(depth), TRANSIENT_LOCAL (late joiners get
    the last ``depth`` changes)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def ready_qos() -> QoSProfile:
    """``ready``: RELIABLE, KEEP_LAST(100), TRANSIENT_LOCAL (a winch that starts later still gets
    every ready message of the nodes alive; it goes away with its node)."""
    return latched_qos(100)


ROLE_CERTIFIER = "certifier"
ROLE_RECORDER = "recorder"


READY_PERIOD = 0.1  # s wall: matched counts re-checked this often by ReadyAnnouncer


class ReadyAnnouncer:
    """Publishes on ``ready`` (TRANSIENT_LOCAL) that ``node`` can take ``winch_state`` from
    segment 0 on, with the number of publishers each of its subscriptions in ``subscriptions``
    (key -> subscription) is matched with, again whenever one changes (checked every
    :data:`READY_PERIOD`).  Create it last in the node's ``__init__``: kernel loaded, bag open,
    subscriptions created.

    Message (diagnostic_msgs/DiagnosticStatus): ``name`` = the node's fully qualified name,
    ``message`` "ready", ``hardware_id`` and key ``role`` = certifier / recorder, then one key
    ``<key>_publishers`` per subscription (its reader-side matched publisher count: what
    decides whether it receives a message published now)."""

    def __init__(self, node: Any, role: str, subscriptions: dict[str, Any]) -> None:
        from diagnostic_msgs.msg import DiagnosticStatus as Status

        self.node = node
        self.role = role
        self.subscriptions = subscriptions
        self.pub = node.create_publisher(Status, TOPIC_READY, ready_qos())
        self._last: tuple[int, ...] | None = None
        self.announce()
        self.timer = node.create_timer(READY_PERIOD, self.announce)

    def announce(self) -> None:
        counts = tuple(int(sub.get_publisher_count()) for sub in self.subscriptions.values())
        if counts == self._last:
            return
        self._last = counts
        values = [KeyValue(key="role", value=self.role)]
        values += [KeyValue(key=f"{key}_publishers", value=str(n)) for key, n in zip(self.subscriptions, counts)]
        self.pub.publish(DiagnosticStatus(level=DiagnosticStatus.OK, name=self.node.get_fully_qualified_name(),
                                          message="ready", hardware_id=self.role, values=values))


def stamp(t: float) -> Time:
    """builtin_interfaces/Time of a non-negative time in s (floor to the nanosecond)."""
    ns = max(0, int(math.floor(t * 1e9 + 0.5)))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(t: Time) -> float:
    return float(t.sec) + 1e-9 * float(t.nanosec)


def one_based(indices: Sequence[int] | None) -> list[int]:
    return [int(i) + 1 for i in sorted(indices)] if indices else []


def label(indices: Sequence[int] | None, n_cables: int) -> str:
    return configuration_label(indices, n_cables) if indices else ""


# --------------------------------------------------------------------------- executors

EXECUTORS = ("events", "single", "multi")
DEFAULT_EXECUTOR = "events"


def add_executor_argument(parser: argparse.ArgumentParser, default: str = DEFAULT_EXECUTOR) -> None:
    parser.add_argument(
        "--executor", choices=EXECUTORS, default=default,
        help=f"rclpy executor (default {default}): 'events' = rclpy.experimental.EventsExecutor "
        "(C++ event queue, several times less overhead per callback than the Python executors: "
        "what lets the suite keep up with a 1 kHz winch), 'single' = SingleThreadedExecutor, "
        "'multi' = MultiThreadedExecutor(2)")


def make_executor(kind: str = DEFAULT_EXECUTOR, context: Any = None, num_threads: int = 2) -> Any:
    """An rclpy executor: ``events`` (EventsExecutor, single-threaded, falls back to ``single``
    where this rclpy has none), ``single`` or ``multi``."""
    from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor

    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # rclpy before Jazzy's 7.1 has none
            kind = "single"
        else:
            try:
                return EventsExecutor(context=context)
            except io.UnsupportedOperation:
                # its wrapper calls faulthandler.enable(), which needs a stderr with a file
                # descriptor (not so under pytest's capture): build it as the wrapper does
                import rclpy
                from rclpy.impl.implementation_singleton import rclpy_implementation

                ctx = context if context is not None else rclpy.get_default_context()
                ex = rclpy_implementation.EventsExecutor(ctx)
                ctx.on_shutdown(ex.wake)
                return ex
    if kind == "multi":
        return MultiThreadedExecutor(num_threads=num_threads, context=context)
    if kind == "single":
        return SingleThreadedExecutor(context=context)
    raise ValueError(f"unknown executor {kind!r} (one of {', '.join(EXECUTORS)})")


def freeze_gc() -> None:
    """Move every object alive now (modules, numba's compiled kernel, the nodes) to the
    garbage collector's permanent generation.

    A full collection of a certifier process scans about 130 000 objects and takes about 40 ms
    here: it came every 0.5-1 s at 1 kHz and stalled the certifier (lag spikes of 50-90 ms).
    After the freeze a full collection only scans what was created since (well under 1 ms)."""
    import gc

    gc.collect()
    gc.freeze()


class StopSignals:
    """SIGINT and SIGTERM as the executables handle them (rclpy's own handlers are not installed).

    While the node starts, SIGINT raises KeyboardInterrupt (SIGTERM keeps its default); once
    :meth:`arm` is called, the first SIGINT / SIGTERM only sets :attr:`received` (the spin loop
    then ends and the node closes in order: bag written, nodes destroyed, context shut down), and
    every later one is ignored, so that the second SIGINT that ``ros2 launch`` sends after the
    terminal's (to the whole process group) cannot interrupt the close; :meth:`ignore` then
    keeps them ignored through the close and the interpreter's exit."""

    def __init__(self) -> None:
        self.received: int | None = None

    def arm(self) -> None:
        signal.signal(signal.SIGINT, self._on_signal)
        signal.signal(signal.SIGTERM, self._on_signal)

    def _on_signal(self, signum: int, frame: Any) -> None:
        if self.received is None:
            self.received = signum

    def ignore(self) -> None:
        """Ignore SIGINT and SIGTERM from now on (closing, then exiting: SIG_IGN stays in force
        while the interpreter finalizes, where a Python-level handler would already be reset to
        the default and a late second SIGINT would kill the process)."""
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)

    @property
    def requested(self) -> bool:
        return self.received is not None


START_ERRORS: tuple[type[BaseException], ...] = (
    params.ParamsError, ParameterError, ValueError, OSError, ParameterException, _rclpy.RCLError)


def one_line(err: BaseException) -> str:
    """The message of ``err`` on one line."""
    text = " ".join(str(err).split())
    return text or type(err).__name__


def run_main(prog: str, ros_args: Sequence[str], factory: Callable[[], Any], executor_kind: str,
             done: Callable[[Any], bool] | None = None) -> int:
    """What every executable's ``main`` does: ``rclpy.init`` (ROS arguments ``ros_args``, no
    rclpy signal handlers), build the node with ``factory()``, spin it (:func:`run_node`) until
    ``done(node)``, SIGINT or SIGTERM (:class:`StopSignals`), then destroy it (the node's
    ``destroy_node`` closes what it holds) and shut the context down.

    A bad parameter, parameter file or path at start (:data:`START_ERRORS`) is one line on
    stderr, ``<prog>: error: ...``, and exit code 2; Ctrl-C while starting exits with 130, no
    traceback.  Returns the exit code."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    stop = StopSignals()
    try:
        rclpy.init(args=[prog, *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    except START_ERRORS as err:
        print(f"{prog}: error: {one_line(err)}", file=sys.stderr)
        return 2
    node = None
    try:
        try:
            node = factory()
        except START_ERRORS as err:
            print(f"{prog}: error: {one_line(err)}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(f"{prog}: interrupted while starting", file=sys.stderr)
            return 130
        stop.arm()
        run_node(node, executor_kind, lambda: stop.requested or (done is not None and done(node)))
        return 0
    finally:
        stop.ignore()  # nothing interrupts the close and the exit (the process's main: not restored)
        if node is not None:
            flush_publishers(node)
            node.destroy_node()
        rclpy.try_shutdown()


FLUSH_TIMEOUT = 2.0  # s: at most this long in all for the readers' acknowledgements at exit


def flush_publishers(node: Any, timeout: float = FLUSH_TIMEOUT) -> bool:
    """Wait (at most ``timeout`` s in all) until every matched RELIABLE reader acknowledged what
    ``node``'s publishers sent: a process that exits drops the samples its writers still hold, so
    a winch that exits once the certifier acknowledged its last segment could otherwise leave the
    recorder short of the last messages.  Logs the publishers not flushed; returns True if all were."""
    from rclpy.duration import Duration

    t_end = time.monotonic() + timeout
    late = []
    for pub in list(node.publishers):
        left = max(0.0, t_end - time.monotonic())
        try:
            if not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                late.append(pub.topic_name)
        except Exception:  # noqa: BLE001 - destroyed or context gone: nothing left to flush
            continue
    if late:
        node.get_logger().warning(f"exiting with unacknowledged messages on {', '.join(late)} "
                                  f"(waited {timeout:g} s)")
    return not late


def run_node(node: Any, executor_kind: str, done: Any = None) -> None:
    """Freeze the garbage collector's generations (:func:`freeze_gc`), spin ``node`` on an
    executor of ``executor_kind`` until shutdown, Ctrl-C (KeyboardInterrupt) or ``done()``.
    The caller destroys the node."""
    freeze_gc()
    executor = make_executor(executor_kind, node.context)
    executor.add_node(node)
    try:
        spin_until(executor, node.context, done)
    except KeyboardInterrupt:
        pass


def spin_until(executor: Any, context: Any, done: Any = None, period: float = 0.1) -> None:
    """Spin ``executor`` until ``context`` shuts down or ``done()`` is true.

    ``spin_once`` in a loop rather than ``spin()``: the EventsExecutor's ``spin()`` here never
    ran a timer when called from a thread, and this gives every executor the same exit path."""
    from rclpy.executors import ExternalShutdownException

    try:
        while context.ok() and not (done is not None and done()):
            executor.spin_once(timeout_sec=period)
    except ExternalShutdownException:
        pass


# --------------------------------------------------------------------------- case loading


def add_case_arguments_help(parser: argparse.ArgumentParser) -> None:
    parser.epilog = (
        "ROS arguments follow --ros-args, e.g. --ros-args --params-file params/nodes/<node>.yaml "
        "-p duration:=0.1 (parameters are listed in docs/nodes.md)."
    )


def load_case(
    case_file: str = "",
    robot_file: str = "",
    controller_file: str = "",
    trajectory_file: str = "",
    tracker_file: str = "",
) -> Any:
    """The case file (``''``: params/paper_case.yaml) with any of its files replaced."""
    case = params.load_case(case_file or None)
    changes: dict[str, Any] = {}
    if robot_file:
        changes["robot"] = params.load_robot(robot_file)
    robot = changes.get("robot", case.robot)
    if controller_file:
        changes["controller"] = params.load_controller(controller_file)
    if trajectory_file:
        changes["trajectory"], changes["initial_state"] = params.load_trajectory(
            trajectory_file, robot.n_cables
        )
    elif robot_file and robot.n_cables != case.robot.n_cables:
        raise params.ParamsError(
            f"robot {robot_file} has {robot.n_cables} cables but the trajectory's initial state "
            f"is for {case.robot.n_cables}: give trajectory_file too"
        )
    if tracker_file:
        changes["tracker"] = params.load_tracker(tracker_file)
    return dataclasses.replace(case, **changes) if changes else case


def override_controller(
    case: Any,
    gain: float = 0.0,
    actuator_time_constant: float = 0.0,
    inner_period: float = 0.0,
    outer_period: float = 0.0,
) -> Any:
    """The case with controller values replaced where the argument is > 0 (0 keeps the file's)."""
    ctl = case.controller
    inner = inner_period if inner_period > 0 else ctl.inner_period
    outer = outer_period if outer_period > 0 else ctl.outer_period
    n = params.inner_per_outer(outer, inner)
    if n is None:
        raise params.ParamsError(
            f"outer_period {outer} s must be an integer multiple (>= 2) of inner_period {inner} s"
        )
    new = dataclasses.replace(
        ctl,
        gain=gain if gain > 0 else ctl.gain,
        actuator_time_constant=actuator_time_constant if actuator_time_constant > 0
        else ctl.actuator_time_constant,
        inner_period=inner,
        outer_period=outer,
        inner_per_outer=n,
    )
    return dataclasses.replace(case, controller=new)


# --------------------------------------------------------------------------- WinchState


def _doubles(values: Any) -> array.array[float]:
    """float64[] field value (array.array('d'): what the generated setter keeps as is)."""
    return array.array("d", np.asarray(values, dtype=np.float64).tolist())


def winch_state_msg(seg: WinchSegment, inner_per_outer: int) -> WinchState:
    msg = WinchState()
    msg.header.stamp = stamp(seg.start)
    msg.header.frame_id = FRAME
    msg.sequence = int(seg.sequence)
    msg.segment_start = float(seg.start)
    msg.segment_duration = float(seg.duration)
    msg.actuator_time_constant = float(seg.time_constant)
    msg.length = _doubles(seg.length)
    msg.actuator_velocity = _doubles(seg.velocity)
    msg.commanded_velocity = _doubles(seg.commanded)
    msg.outer_tick = int(seg.sequence // inner_per_outer)
    msg.outer_update = bool(seg.sequence % inner_per_outer == 0)
    return msg


def _float64s(values: Any) -> np.ndarray:
    if isinstance(values, array.array) and values.typecode == "d":
        return np.frombuffer(values, dtype=np.float64).copy()
    return np.array(values, dtype=np.float64)


def segment_from_msg(msg: WinchState) -> WinchSegment:
    """The exact segment of a WinchState, unchecked (:meth:`cdpr_monitor.stream.StreamMonitor.validate`
    checks it)."""
    return WinchSegment(
        sequence=int(msg.sequence),
        start=float(msg.segment_start),
        duration=float(msg.segment_duration),
        time_constant=float(msg.actuator_time_constant),
        length=_float64s(msg.length),
        velocity=_float64s(msg.actuator_velocity),
        commanded=_float64s(msg.commanded_velocity),
    )


# --------------------------------------------------------------------------- verdicts


def change_msg(ev: Change, n_cables: int) -> ConfigurationChange:
    msg = ConfigurationChange()
    msg.header.stamp = stamp(ev.t_lower)
    msg.header.frame_id = FRAME
    msg.t_lower = float(ev.t_lower)
    msg.t_upper = float(ev.t_upper)
    msg.configuration_before = label(ev.before, n_cables)
    msg.configuration_after = label(ev.after, n_cables)
    msg.taut_before = one_based(ev.before)
    msg.taut_after = one_based(ev.after)
    msg.cause = int(ev.cause)
    msg.cable = int(ev.cable) + 1 if ev.cable >= 0 else 0
    msg.certified = bool(ev.certified)
    msg.reason = ev.reason
    return msg


def _quaternion(rot: Any) -> tuple[float, float, float, float]:
    """``kinematics.quaternion_from_rotation`` in plain Python floats (the same branches and
    formulas; no numpy call per segment)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.asarray(rot, dtype=np.float64).tolist()
    tr = m00 + m11 + m22
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def pose_msg(position: np.ndarray, rotation: np.ndarray) -> Pose:
    pose = Pose()
    p, o = pose.position, pose.orientation
    p.x, p.y, p.z = np.asarray(position, dtype=np.float64).tolist()
    o.x, o.y, o.z, o.w = _quaternion(rotation)
    return pose


def mid_pose(model: Model, report: SegmentReport) -> tuple[np.ndarray, np.ndarray] | None:
    """Position (3,) and rotation of the mid of the report's certified box (None: no box)."""
    v = report.verdict
    if v is None or v.box is None:
        return None
    return pose_from_unknowns(model, v.box.mid())


_NO_MID: Any = object()


def cable_state_msg(report: SegmentReport, model: Model, mid: Any = _NO_MID) -> CableState:
    """The CableState of a segment report; ``mid`` = :func:`mid_pose` of it if already known."""
    n = model.n_cables
    msg = CableState()
    msg.header.stamp = stamp(report.t_start)
    msg.header.frame_id = FRAME
    msg.sequence = int(report.sequence)
    msg.t_start = float(report.t_start)
    msg.t_end = float(report.t_end)
    msg.status = int(report.status)
    msg.reason = report.reason
    msg.taut_cables = one_based(report.taut)
    msg.configuration = label(report.taut, n)
    msg.subdivisions = int(report.subdivisions)
    v = report.verdict
    bounds = bounds_time_range(report)
    if bounds is not None:
        msg.bounds_t_start, msg.bounds_t_end = bounds
    if v is not None and v.box is not None:
        p, rot = pose_from_unknowns(model, v.box.mid()) if mid is _NO_MID or mid is None else mid
        msg.pose = pose_msg(p, rot)
        h = msg.position_half_width
        h.x, h.y, h.z = np.asarray(position_box(model, v.box).rad(), dtype=np.float64).tolist()
        msg.attachment_box_half_width = np.asarray(v.box[:12].rad(), dtype=np.float64)  # float64[12]
    if v is not None and v.tensions is not None:
        msg.tension_lower = _doubles(v.tensions.lo)
        msg.tension_upper = _doubles(v.tensions.hi)
    if v is not None and v.margins is not None:
        msg.slack_margin_lower = _doubles(v.margins.lo)
        msg.slack_margin_upper = _doubles(v.margins.hi)
    if report.status == Status.NEAR_TAUT and v is not None:
        msg.near_taut_cables = one_based(v.near_taut)
        msg.near_taut_tolerance = float(report.near_taut_tolerance)
    return msg


def header_sequence(data: bytes | bytearray | memoryview) -> int:
    """``sequence`` of a serialized (CDR) CableState or WinchState without deserializing it.

    Both start with ``std_msgs/Header header`` (int32 sec, uint32 nanosec, string frame_id)
    then ``uint64 sequence``: 4 bytes of encapsulation header (byte 1: 1 = little endian), then
    the fields aligned to their size relative to byte 4.  About 1 us against about 40 us for
    ``deserialize_message`` of a CableState (what a winch acknowledgement at 1 kHz costs)."""
    endian = "<" if data[1] & 1 else ">"
    (n,) = struct.unpack_from(endian + "I", data, 12)
    offset = 12 + n  # relative to byte 4: 4 + 4 + 4 + n
    offset += -offset % 8
    (seq,) = struct.unpack_from(endian + "Q", data, 4 + offset)
    return int(seq)


def segment_from_cdr(data: bytes | bytearray | memoryview) -> WinchSegment | None:
    """The segment of a serialized (CDR, XCDR1) WinchState read directly with ``struct`` and
    ``numpy.frombuffer``, or None where this reader does not apply (another encapsulation, an
    empty array, sizes that do not add up): then deserialize it with rclpy.

    What :func:`segment_from_msg` of ``deserialize_message(data, WinchState)`` gives, at a
    fraction of the cost (measured: rclpy's deserialization and the message's construction were
    the certifier's largest cost after the tracker and the publications).  Layout after the 4
    encapsulation bytes, alignments relative to byte 4: Header (int32, uint32, string), uint64
    sequence, 3 float64, 3 x (uint32 count, float64[count] aligned to 8), uint32, bool."""
    if len(data) < 16 or data[0] != 0 or data[1] > 1:
        return None
    endian = "<" if data[1] & 1 else ">"
    size = len(data) - 4
    (n,) = struct.unpack_from(endian + "I", data, 12)
    off = 12 + n
    off += -off % 8
    if off + 32 > size:
        return None
    seq, start, duration, t_a = struct.unpack_from(endian + "Q3d", data, 4 + off)
    off += 32
    arrays = []
    dtype = np.dtype(endian + "f8")
    for _ in range(3):
        off += -off % 4
        if off + 4 > size:
            return None
        (count,) = struct.unpack_from(endian + "I", data, 4 + off)
        off += 4
        if count == 0:
            return None
        off += -off % 8
        if off + 8 * count > size:
            return None
        arrays.append(np.frombuffer(data, dtype=dtype, count=count, offset=4 + off).astype(np.float64))
        off += 8 * count
    off += -off % 4
    if off + 5 > size:  # uint32 outer_tick, bool outer_update
        return None
    return WinchSegment(sequence=int(seq), start=float(start), duration=float(duration), time_constant=float(t_a),
                        length=arrays[0], velocity=arrays[1], commanded=arrays[2])


def gap_state_msg(sequence: int, t_start: float, t_end: float, reason: str) -> CableState:
    """CableState with status GAP: nothing is certified for this segment."""
    msg = CableState()
    msg.header.stamp = stamp(t_start if math.isfinite(t_start) else 0.0)
    msg.header.frame_id = FRAME
    msg.sequence = int(sequence)
    msg.t_start = float(t_start)
    msg.t_end = float(t_end)
    msg.status = int(Status.GAP)
    msg.reason = reason
    return msg
