"""Conversions and QoS shared by the cdpr_monitor nodes (no node in here).

Topic names are relative (they follow the node's namespace) except ``/diagnostics`` and
``/clock``.  Times in message headers are *simulated* time (the segment times), frame "world".
"""

from __future__ import annotations

import argparse
import array
import contextlib
import dataclasses
import io
import math
import os
import signal
import struct
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, NamedTuple

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterException,
    ParameterUninitializedException,
)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from cdpr_msgs.msg import CableState, ConfigurationChange, WinchState, Withdrawal

from .. import params
from ..analysis import change_of_event, state_of_report
from ..certify import Status
from ..interval import _ETA, _U, _gamma
from ..kinematics import pose_from_unknowns
from ..kinematics import quaternion_from_rotation as _quaternion
from ..kinematics import quaternion_of as _quaternion_of
from ..model import Model
from ..params import configuration_label
from ..tracker import ConfigurationChange as Change
from ..tracker import SegmentReport
from ..winch import WinchSegment, bounds_from_fields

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
# std_msgs/Float64MultiArray: a ros2_control velocity controller's command topic (winch_sim
# output standard, joint_input); remap it to your controller's (``<controller>/commands``)
TOPIC_COMMANDS = "velocity_controller/commands"
# cdpr_msgs/Withdrawal, TRANSIENT_LOCAL: verdicts and changes withdrawn (docs/nodes.md, "Stream rules")
TOPIC_WITHDRAWAL = "withdrawal"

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
    TOPIC_COMMANDS: "std_msgs/msg/Float64MultiArray",
    TOPIC_WITHDRAWAL: "cdpr_msgs/msg/Withdrawal",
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
    ParameterType.PARAMETER_DOUBLE_ARRAY: "a list of numbers (doubles)",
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

    The type follows the default (bool, int, float, str, list of str, non-empty list of float);
    ``lo``/``hi`` give the inclusive range of an int or float parameter (both or neither); ``live`` parameters may be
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
    elif isinstance(default, list) and all(isinstance(x, float) for x in default):
        kind = ParameterType.PARAMETER_DOUBLE_ARRAY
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


def case_file_parameters(*files: str) -> ParameterTable:
    """The case file and the part files (``robot``, ``controller``, ``trajectory``,
    ``tracker``) a node reads, as entries of its parameter table: read-only paths, '' = the
    case's own (:func:`load_case`)."""
    what = {"robot": "robot file", "controller": "controller file",
            "trajectory": "trajectory + initial state file", "tracker": "tracker settings file"}
    table = {"case_file": parameter("", "case file (YAML); '' = params/paper_case.yaml")}
    for f in files:
        table[f"{f}_file"] = parameter("", f"{what[f]} replacing the case's ('' = the case's)")
    return table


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
             ParameterType.PARAMETER_STRING_ARRAY: "string[]", ParameterType.PARAMETER_DOUBLE_ARRAY: "double[]"}
    out = ["| name | type | default | changes | description |", "| --- | --- | --- | --- | --- |"]
    for name, (default, d) in table.items():
        kind = " ".join(x for x in (kinds.get(int(d.type), "?"), _range_text(d)) if x)
        if isinstance(default, bool):
            shown = "true" if default else "false"
        elif isinstance(default, list) and default and isinstance(default[0], float):
            shown = "`[" + ", ".join(f"{x:g}" for x in default) + "]`"
        elif isinstance(default, list):
            shown = ", ".join(f"`{x}`" for x in default) or "`[]`"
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
    (``-p duration:=20``), an integer for a string (``-p initial_configuration:=345678``,
    which the ROS argument parser reads as an integer) and a list of integers for a list of
    doubles (``-p length_scale:=[1]``).  Anything else is returned as is (the declaration then
    refuses it with a type error)."""
    if (param.type_ == Parameter.Type.INTEGER_ARRAY and kind == ParameterType.PARAMETER_DOUBLE_ARRAY
            and all(abs(v) <= 2**53 for v in param.value)):
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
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
            if isinstance(default, list) and not default:
                # rclpy infers a byte array from [] (then refuses a list of strings): declare the
                # type instead; without an override it stays unset and reads as the default
                node.declare_parameter(name, Parameter.Type(kinds[name]), descriptor)
            else:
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

    def current(name: str) -> Any:
        try:
            return node.get_parameter(name).value
        except ParameterUninitializedException:  # an empty-list default not overridden
            return table[name][0]

    return {name: current(name) for name in table}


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

    The writer keeps the last ``depth`` samples for retransmission: a reliable reader more than
    ``depth`` samples behind loses the oldest (the writer never blocks on a slow reader); a
    ``cable_state`` reader tells what it lost from the sequence jumps (docs/nodes.md, "QoS for
    consumers").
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
ROLE_JOINT_INPUT = "joint_input"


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
        self.timer = wall_timer(node, READY_PERIOD, self.announce)

    def announce(self) -> None:
        """Publish the ready message when the matched publisher counts changed."""
        counts = tuple(int(sub.get_publisher_count()) for sub in self.subscriptions.values())
        if counts == self._last:
            return
        self._last = counts
        values = [KeyValue(key="role", value=self.role)]
        values += [KeyValue(key=f"{key}_publishers", value=str(n)) for key, n in zip(self.subscriptions, counts)]
        self.pub.publish(DiagnosticStatus(level=DiagnosticStatus.OK, name=self.node.get_fully_qualified_name(),
                                          message="ready", hardware_id=self.role, values=values))


def wall_timer(node: Any, period: float, callback: Callable[[], None]) -> Any:
    """A timer of ``node`` on the steady (wall) clock: pacing, polling, watchdogs and the
    diagnostics period run in wall seconds whether or not the node follows ``/clock``
    (``use_sim_time``; on simulated time a ROS-time timer stops with the simulation, and a
    winch_sim that publishes ``/clock`` itself would never start)."""
    from rclpy.clock import Clock, ClockType

    return node.create_timer(period, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def diagnostic_array(node: Any, status: DiagnosticStatus) -> DiagnosticArray:
    """The ``/diagnostics`` message of ``node``: header stamp from the node's clock (ROS time:
    the simulated time of ``/clock`` with ``use_sim_time``, else the system time), ``frame_id``
    :data:`FRAME`, the one status."""
    out = DiagnosticArray()
    out.header.stamp = node.get_clock().now().to_msg()
    out.header.frame_id = FRAME
    out.status = [status]
    return out


def stamp(t: float) -> Time:
    """builtin_interfaces/Time of a non-negative time in s (floor to the nanosecond)."""
    ns = max(0, math.floor(t * 1e9 + 0.5))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(t: Time) -> float:
    """A ``builtin_interfaces/Time`` in s."""
    return float(t.sec) + 1e-9 * float(t.nanosec)


def one_based(indices: Sequence[int] | None) -> list[int]:
    """Zero-based cable indices as sorted one-based cable numbers (the messages' convention)."""
    return [int(i) + 1 for i in sorted(indices)] if indices else []


def label(indices: Sequence[int] | None, n_cables: int) -> str:
    """The configuration label of zero-based cable indices ("" for none)."""
    return configuration_label(indices, n_cables) if indices else ""


# --------------------------------------------------------------------------- executors

EXECUTORS = ("events", "single", "multi")
DEFAULT_EXECUTOR = "events"


def add_executor_argument(parser: argparse.ArgumentParser, default: str = DEFAULT_EXECUTOR) -> None:
    """Add ``--executor {events,single,multi}`` to a node's argument parser."""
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


def real_time_priority(priority: int) -> str:
    """Run the calling thread under SCHED_FIFO at ``priority`` (Linux; 0: leave it to the normal
    scheduler); returns what the thread runs under, with the reason where the request was refused.

    A thread of the normal scheduler shares its core with whatever else runs: on a loaded machine
    a certifier that fell behind by one long segment got half a core and caught up at barely
    more than the segments' arrival rate (measured on 2 cores at 1 kHz: a 5 ms stretch became
    80 ms of segments waiting).  SCHED_FIFO needs CAP_SYS_NICE or an rtprio limit
    (``/etc/security/limits.conf``: ``@realtime - rtprio 98``); the kernel's RT throttling
    (``/proc/sys/kernel/sched_rt_runtime_us``) still leaves every core 5 % for the others."""
    if priority <= 0:
        return "SCHED_OTHER (thread_priority 0)"
    if not hasattr(os, "sched_setscheduler"):
        return f"SCHED_OTHER (SCHED_FIFO {priority} not supported on this system)"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))  # 0: this thread (Linux)
    except OSError as err:
        return (f"SCHED_OTHER (SCHED_FIFO {priority} refused: {err.strerror or err}; "
                "grant CAP_SYS_NICE or an rtprio limit, or set thread_priority to 0)")
    return f"SCHED_FIFO {priority}"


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
        """Install the SIGINT and SIGTERM handlers."""
        signal.signal(signal.SIGINT, self._on_signal)
        signal.signal(signal.SIGTERM, self._on_signal)

    def _on_signal(self, signum: int, _frame: Any) -> None:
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
        """Whether a stop signal was received."""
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
        except Exception:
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
    with contextlib.suppress(KeyboardInterrupt):
        spin_until(executor, node.context, done)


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
    """Add the epilog on ``--ros-args`` and parameter files to a node's ``--help``."""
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


def winch_state_msg(seg: WinchSegment, inner_per_outer: int, msg: WinchState | None = None,
                    last: bool = False) -> WinchState:
    """The WinchState of a segment: a new message, or ``msg`` with every field overwritten (a
    publisher that serializes it at once can reuse one message); ``last``: ``last_segment``."""
    if msg is None:
        msg = WinchState()
    ns = max(0, math.floor(seg.start * 1e9 + 0.5))  # as stamp(), in place
    st = msg.header.stamp
    st.sec, st.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    msg.header.frame_id = FRAME
    msg.sequence = int(seg.sequence)
    msg.segment_start = float(seg.start)
    msg.segment_duration = float(seg.duration)
    msg.actuator_time_constant = float(seg.time_constant)
    msg.length = array.array("d", seg.length.tolist())
    msg.actuator_velocity = array.array("d", seg.velocity.tolist())
    msg.commanded_velocity = array.array("d", seg.commanded.tolist())
    msg.outer_tick = int(seg.sequence // inner_per_outer)
    msg.outer_update = bool(seg.sequence % inner_per_outer == 0)
    le, ve, rng = seg.length_error, seg.velocity_error, seg.time_constant_range
    msg.length_error = array.array("d") if le is None else array.array("d", le.tolist())
    msg.velocity_error = array.array("d") if ve is None else array.array("d", ve.tolist())
    msg.actuator_time_constant_min, msg.actuator_time_constant_max = (0.0, 0.0) if rng is None else rng
    msg.last_segment = bool(last)
    return msg


def _float64s(values: Any) -> np.ndarray:
    if isinstance(values, array.array) and values.typecode == "d":
        return np.frombuffer(values, dtype=np.float64).copy()
    return np.array(values, dtype=np.float64)


def segment_from_msg(msg: WinchState) -> WinchSegment:
    """The segment of a WinchState (with its measurement bounds, if any), unchecked
    (:meth:`cdpr_monitor.stream.StreamMonitor.validate` checks it)."""
    return WinchSegment(
        sequence=int(msg.sequence),
        start=float(msg.segment_start),
        duration=float(msg.segment_duration),
        time_constant=float(msg.actuator_time_constant),
        length=_float64s(msg.length),
        velocity=_float64s(msg.actuator_velocity),
        commanded=_float64s(msg.commanded_velocity),
        **bounds_from_fields(msg.length_error, msg.velocity_error,
                             msg.actuator_time_constant_min, msg.actuator_time_constant_max),
    )


# --------------------------------------------------------------------------- verdicts


def change_msg(ev: Change, n_cables: int) -> ConfigurationChange:
    """The ConfigurationChange of a tracker event (fields from
    :func:`cdpr_monitor.analysis.change_of_event`)."""
    f = change_of_event(ev, n_cables)
    msg = ConfigurationChange()
    msg.header.stamp = stamp(f.t_lower)
    msg.header.frame_id = FRAME
    msg.t_lower = f.t_lower
    msg.t_upper = f.t_upper
    msg.configuration_before = f.before
    msg.configuration_after = f.after
    msg.taut_before = list(f.taut_before)
    msg.taut_after = list(f.taut_after)
    msg.cause = f.cause
    msg.cable = f.cable
    msg.certified = f.certified
    msg.reason = f.reason
    msg.cables_taut = list(f.became_taut)
    msg.cables_slack = list(f.became_slack)
    return msg


def pose_msg(position: np.ndarray, rotation: np.ndarray) -> Pose:
    """A ``geometry_msgs/Pose`` of a position (m, world frame) and a rotation matrix (platform to world)."""
    pose = Pose()
    p, o = pose.position, pose.orientation
    p.x, p.y, p.z = np.asarray(position, dtype=np.float64).tolist()
    o.x, o.y, o.z, o.w = _quaternion(rotation)
    return pose


#: Rotation matrices as 9 floats, row by row.
Rotation9 = tuple[float, float, float, float, float, float, float, float, float]

_POLAR_STEPS = 8  # Newton steps of the polar decomposition at most (3 go from 1e-3 to 1e-16)


def _nearest_rotation(m: Rotation9) -> Rotation9 | None:
    """The rotation nearest (Frobenius) to the 3x3 matrix ``m``: the orthogonal factor of its
    polar decomposition, what ``kinematics.pose_from_unknowns`` gets from an SVD, by Newton's
    iteration ``R <- (R + R^-T) / 2`` (quadratic convergence; ``R^-T`` = cofactors / det).
    None where ``m`` is not close to a rotation (det <= 0 or no convergence): the caller then
    takes the SVD."""
    a, b, c, d, e, f, g, h, i = m
    for _ in range(_POLAR_STEPS):
        # cofactors of [[a, b, c], [d, e, f], [g, h, i]]: R^-T = cof / det
        ca, cb, cc = e * i - f * h, f * g - d * i, d * h - e * g
        cd, ce, cf = c * h - b * i, a * i - c * g, b * g - a * h
        cg, ch, ci = b * f - c * e, c * d - a * f, a * e - b * d
        det = a * ca + b * cb + c * cc
        if not det > 0.0:
            return None
        k = 0.5 / det
        na, nb, nc = 0.5 * a + k * ca, 0.5 * b + k * cb, 0.5 * c + k * cc
        nd, ne, nf = 0.5 * d + k * cd, 0.5 * e + k * ce, 0.5 * f + k * cf
        ng, nh, ni = 0.5 * g + k * cg, 0.5 * h + k * ch, 0.5 * i + k * ci
        step = max(abs(na - a), abs(nb - b), abs(nc - c), abs(nd - d), abs(ne - e), abs(nf - f),
                   abs(ng - g), abs(nh - h), abs(ni - i))
        a, b, c, d, e, f, g, h, i = na, nb, nc, nd, ne, nf, ng, nh, ni
        if step <= 1e-8:  # the error after a step is about half the square of the step before
            return (a, b, c, d, e, f, g, h, i)
    return None


class MidPose(NamedTuple):
    """The mid pose of a certified box (reporting only, not certified): platform frame origin
    (m, world) and its rotation (9 floats, row by row) and unit quaternion (x, y, z, w)."""

    position: tuple[float, float, float]
    rotation: Rotation9
    quaternion: tuple[float, float, float, float]

    def rotation_matrix(self) -> np.ndarray:
        """The rotation (3, 3), platform to world."""
        return np.array(self.rotation, dtype=np.float64).reshape(3, 3)


class BoxSummary(NamedTuple):
    """What a CableState publishes of a certified box of the 12 unknowns (m, world)."""

    mid: MidPose  # the mid pose of the box (display)
    position_half_width: tuple[float, float, float]  # certified, m
    half_width: np.ndarray  # (12,) Interval.rad() of the box, m


_K = 4  # reference points: the length of the sums of the platform origin
_G_POINT = _gamma(_K) * (1.0 + 4 * _U)  # interval.matmul's constants for a length-4 product
_G1 = 1.0 + _gamma(_K) + 4 * _U
_G_ADD = 1.0 + 4 * _U
_K_ETA = _K * _ETA


class BoxSummarizer:
    """The mid pose, the certified half-widths of the platform origin's position and the
    half-widths of a box of unknowns, for one model, in plain Python floats.

    Same results as ``kinematics.pose_from_unknowns(model, box.mid())`` (rotation to rounding)
    and ``kinematics.position_box(model, box).rad()`` (to a few ulps: the same midpoint-radius
    enclosure of :func:`cdpr_monitor.interval.matmul` with Rump's bound, valid for any
    summation order, the sums taken left to right here), without their numpy calls and SVD on
    3- and 4-vectors (about 60 us per segment before)."""

    def __init__(self, model: Model) -> None:
        self.model = model
        om, orad = model.origin_affine.mid_rad()
        self._o = tuple(om.tolist())  # midpoints of the origin's affine coefficients
        self._o_rad = tuple(orad.tolist())
        self._o_mid = tuple(model.origin_affine_mid.tolist())  # what pose_from_unknowns uses
        self._rot_map = tuple(tuple(row) for row in model.rotation_map.tolist())

    def summary(self, box: Any) -> BoxSummary:
        """Of the first 12 entries of ``box`` (a 5-cable verdict's box carries the multipliers
        of its combined system after them)."""
        lo, hi = box.lo[:12], box.hi[:12]
        # box.mid_rad() (the same floats; np.clip costs more than the rest together)
        mid = np.minimum(np.maximum(0.5 * (lo + hi), lo), hi)
        rad = np.maximum(np.nextafter(mid - lo, math.inf), np.nextafter(hi - mid, math.inf))
        x = mid.tolist()
        r = rad.tolist()
        return BoxSummary(self.mid_pose(x), self.position_half_width(x, r), rad)

    def mid_pose(self, x: list[float]) -> MidPose:
        """The pose of the unknowns ``x`` (12 floats): origin ``origin_affine_mid . X`` and the
        rotation nearest to ``rotation_map . (X - mean X)`` transposed."""
        o0, o1, o2, o3 = self._o_mid
        x0, y0, z0, x1, y1, z1, x2, y2, z2, x3, y3, z3 = x
        position = (o0 * x0 + o1 * x1 + o2 * x2 + o3 * x3, o0 * y0 + o1 * y1 + o2 * y2 + o3 * y3,
                    o0 * z0 + o1 * z1 + o2 * z2 + o3 * z3)
        mx, my, mz = (x0 + x1 + x2 + x3) / 4.0, (y0 + y1 + y2 + y3) / 4.0, (z0 + z1 + z2 + z3) / 4.0
        cols = ((x0 - mx, x1 - mx, x2 - mx, x3 - mx), (y0 - my, y1 - my, y2 - my, y3 - my),
                (z0 - mz, z1 - mz, z2 - mz, z3 - mz))
        # R[a][b] = (rotation_map @ (X - mean))[b][a]
        m = tuple(r0 * c0 + r1 * c1 + r2 * c2 + r3 * c3 for c0, c1, c2, c3 in cols
                  for r0, r1, r2, r3 in self._rot_map)
        rot = _nearest_rotation(m)
        if rot is None:  # far from a rotation (not seen on certified boxes): the SVD
            p, rm = pose_from_unknowns(self.model, np.asarray(x, dtype=np.float64))
            rot = tuple(rm.reshape(9).tolist())
            position = tuple(p.tolist())
        assert rot is not None
        return MidPose(position, rot, _quaternion_of(*rot))

    def position_half_width(self, x: list[float], r: list[float]) -> tuple[float, float, float]:
        """``position_box(model, box).rad()`` of the box with midpoints ``x`` and radii ``r``
        (``box.mid_rad()``, 12 floats each): the radius of :meth:`position_box` about its own
        midpoint (m, per world axis)."""
        nd, inf = math.nextafter, math.inf
        lo, hi = self.position_box(x, r)
        out = []
        for j in range(3):
            mid = min(max(0.5 * (lo[j] + hi[j]), lo[j]), hi[j])
            out.append(max(nd(mid - lo[j], inf), nd(hi[j] - mid, inf)))
        return (out[0], out[1], out[2])

    def position_box(self, x: list[float], r: list[float]) -> tuple[list[float], list[float]]:
        """Lower and upper bounds (m, world axes) of the platform origin over the box with
        midpoints ``x`` and radii ``r`` (12 floats each): ``<oM xM, |oM| xR + oR (|xM| + xR)>``
        for the origin's coefficients ``<oM, oR>``, plus the rounding bound of ``oM xM``, each
        step rounded outward (:func:`cdpr_monitor.interval.matmul`)."""
        nd, inf = math.nextafter, math.inf
        o0, o1, o2, o3 = self._o
        a0, a1, a2, a3 = abs(o0), abs(o1), abs(o2), abs(o3)
        s0, s1, s2, s3 = self._o_rad
        lo: list[float] = []
        hi: list[float] = []
        for j in range(3):
            m0, m1, m2, m3 = x[j], x[3 + j], x[6 + j], x[9 + j]
            r0, r1, r2, r3 = r[j], r[3 + j], r[6 + j], r[9 + j]
            b0, b1, b2, b3 = abs(m0), abs(m1), abs(m2), abs(m3)
            c = o0 * m0 + o1 * m1 + o2 * m2 + o3 * m3
            rad = nd((a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3) * _G_POINT + _K_ETA, inf)
            rad = rad + (a0 * r0 + a1 * r1 + a2 * r2 + a3 * r3) * _G1
            rad = rad + (s0 * nd(b0 + r0, inf) + s1 * nd(b1 + r1, inf) + s2 * nd(b2 + r2, inf)
                         + s3 * nd(b3 + r3, inf)) * _G1
            rad = nd(rad * _G_ADD + _K_ETA, inf)
            lo.append(nd(c - rad, -inf))
            hi.append(nd(c + rad, inf))
        return lo, hi


class CableStateBuilder:
    """The CableState of each segment report, built into one message object that is reused.

    Every field is written on every call (nothing of the previous report stays); publishing
    serializes the message at once, so filling it again after ``publish`` returns is safe.  A
    caller that keeps messages uses :func:`cable_state_msg` (a new message each call).  Labels
    and taut-cable lists are cached per configuration, arrays assigned as ``array.array`` in
    one go (building a fresh CableState and its sub-messages took about 20 us, the numpy
    calls and the SVD of the mid pose about 60 us more)."""

    def __init__(self, model: Model, msg: CableState | None = None) -> None:
        self.n_cables = model.n_cables
        self.boxes = BoxSummarizer(model)
        self.msg = CableState() if msg is None else msg
        self.msg.header.frame_id = FRAME
        self._zeros12 = np.zeros(12, dtype=np.float64)
        self._labels: dict[tuple[int, ...], array.array[int]] = {}
        self._cdr_labels: dict[tuple[int, ...], bytes] = {}

    def _taut_array(self, taut: tuple[int, ...]) -> array.array[int]:
        got = self._labels.get(taut)
        if got is None:
            got = self._labels[taut] = array.array("B", taut)
        return got

    def build(self, report: SegmentReport) -> tuple[CableState, MidPose | None]:
        """The message of ``report`` (the builder's own) and the mid pose of its box (None
        without a certified box); the fields from :func:`cdpr_monitor.analysis.state_of_report`."""
        f = state_of_report(report, self.n_cables)
        msg = self.msg
        st = msg.header.stamp
        st.sec, st.nanosec = _stamp_ns(f.t_start)
        msg.sequence = f.sequence
        msg.t_start = f.t_start
        msg.t_end = f.t_end
        msg.status = f.status
        msg.reason = f.reason
        msg.configuration, msg.taut_cables = f.configuration, self._taut_array(f.taut)
        msg.subdivisions = f.subdivisions
        msg.bounds_t_start, msg.bounds_t_end = f.bounds_t_start, f.bounds_t_end
        v = report.verdict
        pose = msg.pose
        p, o, h = pose.position, pose.orientation, msg.position_half_width
        mid = None
        if v is not None and v.box is not None:
            box = self.boxes.summary(v.box)
            mid = box.mid
            p.x, p.y, p.z = mid.position
            o.x, o.y, o.z, o.w = mid.quaternion
            h.x, h.y, h.z = box.position_half_width
            msg.attachment_box_half_width[:] = box.half_width
        else:
            p.x = p.y = p.z = o.x = o.y = o.z = 0.0
            o.w = 1.0
            h.x = h.y = h.z = 0.0
            msg.attachment_box_half_width[:] = self._zeros12
        msg.tension_lower = array.array("d", f.tension_lo.tolist()) if f.tension_lo.size else _EMPTY_D
        msg.tension_upper = array.array("d", f.tension_hi.tolist()) if f.tension_hi.size else _EMPTY_D
        msg.slack_margin_lower = array.array("d", f.margin_lo.tolist()) if f.margin_lo.size else _EMPTY_D
        msg.slack_margin_upper = array.array("d", f.margin_hi.tolist()) if f.margin_hi.size else _EMPTY_D
        msg.near_taut_cables = array.array("B", f.near_taut) if f.near_taut else _EMPTY_B
        msg.near_taut_tolerance = f.near_taut_tolerance
        return msg, mid

    def serialize(self, report: SegmentReport) -> tuple[bytes, MidPose | None]:
        """The serialized CableState of ``report`` (the bytes ``serialize_message`` gives of
        :meth:`build`'s message, written directly) and the mid pose of its box (or None)."""
        f = state_of_report(report, self.n_cables)
        v = report.verdict
        taut = self._cdr_label(f.taut, f.configuration)
        out = _cdr_header(*_stamp_ns(f.t_start), _FRAME_CDR)
        _align(out, 8)
        out += _SEQ_TIMES_STATUS.pack(f.sequence, f.t_start, f.t_end, f.bounds_t_start, f.bounds_t_end, f.status)
        _align(out, 4)
        out += _cdr_string(f.reason)
        _align(out, 4)
        out += taut  # uint8[] taut_cables and the configuration string
        mid = None
        if v is not None and v.box is not None:
            box = self.boxes.summary(v.box)
            mid = box.mid
            fields = (*mid.position, *mid.quaternion, *box.position_half_width, *box.half_width.tolist())
        else:
            fields = _NO_BOX
        _align(out, 8)
        out += _POSE_BOXES.pack(*fields)
        _cdr_doubles(out, f.tension_lo.tolist())
        _cdr_doubles(out, f.tension_hi.tolist())
        _cdr_doubles(out, f.margin_lo.tolist())
        _cdr_doubles(out, f.margin_hi.tolist())
        _align(out, 4)
        out += _U32.pack(f.subdivisions)
        _cdr_bytes(out, bytes(f.near_taut))
        _align(out, 8)
        out += _F64.pack(f.near_taut_tolerance)
        return bytes(out), mid

    def _cdr_label(self, taut: tuple[int, ...], text: str) -> bytes:
        """The serialized ``taut_cables`` (one-based ``taut``) + ``configuration`` (``text``):
        uint8[], then a string aligned to 4; cached per configuration."""
        got = self._cdr_labels.get(taut)
        if got is None:
            part = bytearray(_U32.pack(len(taut)) + bytes(taut))
            part += b"\x00" * (-len(part) % 4)  # the string after it is aligned to 4 (part starts aligned)
            part += _cdr_string(text)
            got = self._cdr_labels[taut] = bytes(part)
        return got


# --------------------------------------------------------------------------- CDR out
#
# The certifier publishes its CableState and PoseStamped of every segment as serialized bytes
# (``Publisher.publish(bytes)``): rclpy's conversion of a message object to C and its
# serialization cost about 55 us more per CableState at 1 kHz than publishing the bytes
# (measured with cold caches, one message per ms).  Layout: XCDR1 little endian as rmw_fastrtps
# writes it (encapsulation 00 01 00 00), each primitive aligned to its size relative to byte 4,
# strings as uint32 length (NUL included), bytes, NUL; sequences as uint32 count then the
# elements (an empty one without alignment after its count); padding bytes are zeros here
# (rmw_fastrtps leaves them unset).  ``serialize_message`` is no reference for the length: its
# buffers carry trailing bytes where a message holds empty sequences (docs/nodes.md, "Pitfall").
# test/test_cable_state_build.py checks every field with rclpy's deserializer and the exact size
# with rosbags' (which refuses a wrong length), and the bytes a DDS round trip of the message
# object delivers.

_CDR_HEAD = b"\x00\x01\x00\x00"
_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_SEQ_TIMES_STATUS = struct.Struct("<Q4dB")
_POSE_BOXES = struct.Struct("<22d")  # Pose (7), Vector3 (3), float64[12]
_F64 = struct.Struct("<d")
_POSE7 = struct.Struct("<7d")


def _cdr_string(text: str) -> bytes:
    """A CDR string without its alignment: uint32 length (with the NUL), bytes, NUL."""
    data = text.encode()
    return _U32.pack(len(data) + 1) + data + b"\x00"


def _cdr_header(sec: int, nanosec: int, frame: bytes) -> bytearray:
    """Encapsulation and std_msgs/Header (``frame`` = :func:`_cdr_string` of the frame id)."""
    out = bytearray(_CDR_HEAD)
    out += _STAMP.pack(sec, nanosec)
    out += frame
    return out


def _align(out: bytearray, n: int) -> None:
    pad = -(len(out) - 4) % n
    if pad:
        out += b"\x00" * pad


_FRAME_CDR = _cdr_string(FRAME)


def _stamp_ns(t: float) -> tuple[int, int]:
    ns = max(0, math.floor(t * 1e9 + 0.5))  # as stamp()
    return ns // 1_000_000_000, ns % 1_000_000_000


def pose_stamped_cdr(t: float, mid: MidPose) -> bytes:
    """Serialized geometry_msgs/PoseStamped of the mid pose at time ``t`` (s; frame "world")."""
    out = _cdr_header(*_stamp_ns(t), _FRAME_CDR)
    _align(out, 8)
    out += _POSE7.pack(*mid.position, *mid.quaternion)
    return bytes(out)


def _cdr_doubles(out: bytearray, values: list[float]) -> None:
    _align(out, 4)
    out += _U32.pack(len(values))
    if values:  # an empty sequence has no alignment after its count (as on the wire)
        _align(out, 8)
        out += struct.pack(f"<{len(values)}d", *values)


def _cdr_bytes(out: bytearray, values: bytes) -> None:
    _align(out, 4)
    out += _U32.pack(len(values))
    out += values


_SEQ_3D = struct.Struct("<Q3d")
_TICK = struct.Struct("<I?")
_2D = struct.Struct("<2d")


def _no_bounds_cdr(offset: int) -> bytes:
    """The bound fields of an exact WinchState (two empty arrays, two 0.0) serialized after
    ``offset`` bytes of message (relative alignment)."""
    out = bytearray(offset)
    _cdr_doubles(out, [])
    _cdr_doubles(out, [])
    _align(out, 8)
    out += _2D.pack(0.0, 0.0)
    return bytes(out[offset:])


_NO_BOUNDS = [_no_bounds_cdr(k) for k in range(8)]


class WinchCdr:
    """The serialized WinchState, rosgraph_msgs/Clock and sensor_msgs/JointState that winch_sim
    publishes per segment, written directly (see "CDR out"; rclpy's conversion of the three
    message objects was most of winch_sim's cost per segment).  ``joint_names``: the JointState
    names (constant)."""

    def __init__(self, inner_per_outer: int, joint_names: Sequence[str]) -> None:
        self.inner_per_outer = int(inner_per_outer)
        names = bytearray(_U32.pack(len(joint_names)))
        for name in joint_names:
            names += b"\x00" * (-len(names) % 4)  # each string aligned to 4 (relative to its start)
            names += _cdr_string(name)
        self._names = bytes(names)

    def messages(self, seg: WinchSegment, outer: tuple[int, bool] | None = None,
                 last: bool = False) -> tuple[bytes, bytes, bytes]:
        """(WinchState, Clock, JointState) of ``seg``: what :func:`winch_state_msg` gives,
        the clock at the segment start, and the joints (lengths, actuator velocities) stamped so.
        ``outer``: the WinchState's ``(outer_tick, outer_update)`` where they do not follow from
        the sequence and ``inner_per_outer`` (joint_input); ``last``: its ``last_segment`` (the
        end of the run)."""
        sec, nanosec = _stamp_ns(seg.start)
        length, velocity = seg.length.tolist(), seg.velocity.tolist()
        out = _cdr_header(sec, nanosec, _FRAME_CDR)
        _align(out, 8)
        out += _SEQ_3D.pack(int(seg.sequence), float(seg.start), float(seg.duration), float(seg.time_constant))
        _cdr_doubles(out, length)
        _cdr_doubles(out, velocity)
        _cdr_doubles(out, seg.commanded.tolist())
        _align(out, 4)
        k = int(seg.sequence)
        out += _TICK.pack(*(outer or (k // self.inner_per_outer, k % self.inner_per_outer == 0)))
        if seg.bounded:
            le, ve, rng = seg.length_error, seg.velocity_error, seg.time_constant_range
            _cdr_doubles(out, [] if le is None else le.tolist())
            _cdr_doubles(out, [] if ve is None else ve.tolist())
            _align(out, 8)
            out += _2D.pack(*((0.0, 0.0) if rng is None else rng))
        else:
            out += _NO_BOUNDS[len(out) % 8]
        out += b"\x01" if last else b"\x00"  # bool last_segment
        clock = _CDR_HEAD + _STAMP.pack(sec, nanosec)
        return bytes(out), clock, self._joints(sec, nanosec, length, velocity)

    def _joints(self, sec: int, nanosec: int, position: list[float], velocity: list[float]) -> bytes:
        joints = _cdr_header(sec, nanosec, _FRAME_CDR)
        _align(joints, 4)
        joints += self._names
        _cdr_doubles(joints, position)
        _cdr_doubles(joints, velocity)
        _cdr_doubles(joints, [])  # effort
        return bytes(joints)

    def joint_state(self, t: float, position: Sequence[float], velocity: Sequence[float]) -> tuple[bytes, bytes]:
        """(JointState, Clock) at time ``t`` (s) with these positions and velocities (the
        ``joint_names`` order): what winch_sim publishes with ``output standard``."""
        sec, nanosec = _stamp_ns(t)
        return (self._joints(sec, nanosec, list(position), list(velocity)),
                _CDR_HEAD + _STAMP.pack(sec, nanosec))


_EMPTY_D: array.array[float] = array.array("d")
_EMPTY_B: array.array[int] = array.array("B")
_NO_BOX = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0) + (0.0,) * 15  # identity pose, zero half-widths


def cable_state_msg(report: SegmentReport, model: Model) -> CableState:
    """The CableState of a segment report (a new message; see :class:`CableStateBuilder`)."""
    return CableStateBuilder(model).build(report)[0]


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


_FLOAT64 = np.dtype(np.float64)


def segment_from_cdr(data: bytes | bytearray | memoryview) -> WinchSegment | None:
    """The segment of a serialized WinchState (:func:`winch_state_from_cdr` without its
    ``last_segment``), or None where the direct reader does not apply."""
    got = winch_state_from_cdr(data)
    return None if got is None else got[0]


def winch_state_from_cdr(data: bytes | bytearray | memoryview) -> tuple[WinchSegment, bool] | None:
    """The segment and ``last_segment`` (end of the run) of a serialized (CDR, XCDR1) WinchState
    read directly with ``struct`` and ``numpy.frombuffer``, or None where this reader does not
    apply (another encapsulation, an empty array, sizes that do not add up): then deserialize it
    with rclpy.

    What :func:`segment_from_msg` of ``deserialize_message(data, WinchState)`` gives, at a
    fraction of the cost (measured: rclpy's deserialization and the message's construction were
    the certifier's largest cost after the tracker and the publications).  Layout after the 4
    encapsulation bytes, alignments relative to byte 4: Header (int32, uint32, string), uint64
    sequence, 3 float64, 3 x (uint32 count, float64[count] aligned to 8), uint32, bool, the
    bound fields (2 x float64[], 2 float64), bool last_segment (absent from the WinchStates of
    publishers built before it was added: False)."""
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
        view = np.frombuffer(data, dtype=dtype, count=count, offset=4 + off)
        arrays.append(view if dtype == _FLOAT64 else view.astype(np.float64))  # WinchSegment copies it
        off += 8 * count
    off += -off % 4
    if off + 5 > size:  # uint32 outer_tick, bool outer_update
        return None
    off += 5
    errors: list[Any] = []
    for _ in range(2):  # length_error, velocity_error (possibly empty)
        off += -off % 4
        if off + 4 > size:
            return None
        (count,) = struct.unpack_from(endian + "I", data, 4 + off)
        off += 4
        if count:
            off += -off % 8
            if off + 8 * count > size:
                return None
            errors.append(np.frombuffer(data, dtype=dtype, count=count, offset=4 + off).astype(np.float64))
            off += 8 * count
        else:
            errors.append(_EMPTY_D)
    off += -off % 8
    if off + 16 > size:
        return None
    t_min, t_max = struct.unpack_from(endian + "2d", data, 4 + off)
    off += 16
    last = off < size and data[4 + off] != 0
    bounds = bounds_from_fields(errors[0], errors[1], t_min, t_max) if (
        len(errors[0]) or len(errors[1]) or t_min != 0.0 or t_max != 0.0) else {}
    return WinchSegment(sequence=int(seq), start=float(start), duration=float(duration), time_constant=float(t_a),
                        length=arrays[0], velocity=arrays[1], commanded=arrays[2], **bounds), bool(last)


def winch_state_last_segment(data: bytes | bytearray | memoryview) -> bool:
    """``last_segment`` of a serialized (CDR, XCDR1) WinchState without building its segment
    (the recorder reads it from each one it records): False where it is absent or the layout
    does not add up (see :func:`winch_state_from_cdr`)."""
    if len(data) < 16 or data[0] != 0 or data[1] > 1:
        return False
    endian = "<" if data[1] & 1 else ">"
    size = len(data) - 4
    (n,) = struct.unpack_from(endian + "I", data, 12)
    off = 12 + n
    off += -off % 8
    off += 32  # uint64 sequence, 3 float64
    for k in range(5):  # length, actuator_velocity, commanded_velocity; (tick) length_error, velocity_error
        if k == 3:
            off += -off % 4
            off += 5  # uint32 outer_tick, bool outer_update
        off += -off % 4
        if off + 4 > size:
            return False
        (count,) = struct.unpack_from(endian + "I", data, 4 + off)
        off += 4
        if count:
            off += -off % 8
            off += 8 * count
    off += -off % 8
    off += 16  # actuator_time_constant_min, _max
    return off < size and bool(data[4 + off])


def gap_state_msg(sequence: int, t_start: float, t_end: float, reason: str) -> CableState:
    """CableState with status GAP: nothing is certified for this segment.

    The interval is ordered: a segment of negative or NaN duration (refused data) gives
    ``t_end = t_start`` (an empty span at its stated start), never ``t_end < t_start``."""
    if math.isfinite(t_start) and not t_end >= t_start:
        t_end = t_start
    msg = CableState()
    msg.header.stamp = stamp(t_start if math.isfinite(t_start) else 0.0)
    msg.header.frame_id = FRAME
    msg.sequence = int(sequence)
    msg.t_start = float(t_start)
    msg.t_end = float(t_end)
    msg.status = int(Status.GAP)
    msg.reason = reason
    return msg


def withdrawal_msg(rep: SegmentReport | None, sequence: int, revealed_by: int, reason: str,
                   n_cables: int) -> Withdrawal:
    """The Withdrawal of the verdict on segment ``sequence`` (its report ``rep``, with the
    configuration changes published with it; None if the report is not known: then only the
    sequence is named), revealed by segment ``revealed_by``."""
    msg = Withdrawal()
    msg.header.frame_id = FRAME
    msg.sequences = [int(sequence)]
    msg.revealed_by = int(revealed_by)
    msg.reason = reason
    if rep is not None:
        t0, t1 = float(rep.t_start), float(rep.t_end)
        msg.t_start, msg.t_end = t0, t1
        msg.statuses = [int(rep.status)]
        msg.changes = [change_msg(ev, n_cables) for ev in rep.events]
        msg.header.stamp = stamp(t0 if math.isfinite(t0) else 0.0)
    return msg


#: what rclpy's graph look-ups give for the node of an endpoint whose participant is not known
#: (not discovered yet, or a DDS writer that is no ROS node)
UNKNOWN_NODE_NAMES = frozenset({"_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_"})


def endpoint_node_name(info: object) -> str:
    """The fully qualified node name (``/ns/name``) of a ``TopicEndpointInfo``, '' if the graph
    does not know the node (see :data:`UNKNOWN_NODE_NAMES`)."""
    name, ns = str(getattr(info, "node_name", "")), str(getattr(info, "node_namespace", ""))
    if not name or name in UNKNOWN_NODE_NAMES or ns in UNKNOWN_NODE_NAMES:
        return ""
    return f"{ns.rstrip('/')}/{name}"
