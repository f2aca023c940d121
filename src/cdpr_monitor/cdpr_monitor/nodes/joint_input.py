"""joint_input: the standard topics of a ros2_control cable robot as certifiable winch segments.

Subscribes to ``joint_states`` (``sensor_msgs/JointState``, a joint state broadcaster's) and to
``velocity_controller/commands`` (``std_msgs/Float64MultiArray``, a velocity controller's
``commands``; remap it to your controller's) and publishes ``winch_state``
(``cdpr_msgs/WinchState`` with measurement bounds: one segment from each sample to the next), so
that the certifier, the recorder and bags work unchanged.  The conversion is
:mod:`cdpr_monitor.joint_input` (ROS-free): joints mapped to cables by name, length = offset +
scale * position, encoder quantisation and calibration errors, the command in force over a
segment = the last one received before its first sample.

Start: it converts from the first JointState received once ``wait_for_certifiers`` certifiers
said ready on ``ready`` (earlier samples are counted and dropped: the certifier would miss
them), then says ready itself (role ``joint_input``), which ``winch_sim`` with ``output
standard`` waits for.  Bad input (a missing joint, NaN, a stamp that goes back, a command of the
wrong size) is logged, counted in ``/diagnostics`` and leaves a gap in the sequence numbers
that the certifier reports; the node keeps running.
"""

from __future__ import annotations

import argparse
import bisect
import sys
import time
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from cdpr_msgs.msg import WinchState

from .. import joint_input as ji
from ..node_params import JointInputParams
from . import common
from .parameters import parameters_of, read_parameters, updated

#: the case files, then the parameters declared in :data:`cdpr_monitor.settings.JOINT_INPUT`
#: (:class:`~cdpr_monitor.node_params.JointInputParams`)
PARAMETERS: common.ParameterTable = parameters_of(JointInputParams.SETTINGS)

WAIT_CHECK_PERIOD = 0.05  # s wall: start conditions checked this often while waiting
WAIT_LOG_PERIOD = 5.0  # s wall: what it waits for is logged this often
_ERROR_KINDS = (ji.SAMPLE, ji.COMMAND, ji.NO_COMMAND, ji.INCONSISTENT, ji.NO_VELOCITY, ji.DURATION)


def settings_of(p: JointInputParams, n_cables: int, t_a: float, inner_period: float = 0.0,
                max_speed: float = float("inf")) -> ji.JointInputSettings:
    """The converter settings of the node's parameters (raises ParameterError naming the
    parameter); ``t_a`` (s) is the actuator time constant when ``actuator_time_constant`` is 0,
    ``inner_period`` (s) the sample period when ``sample_period`` is 0, ``max_speed`` (m/s) the
    robot file's ``max_cable_speed``."""
    joints = list(p.joints) or [f"winch_{i + 1}" for i in range(n_cables)]
    t_lo, t_hi = p.time_constant_min, p.time_constant_max
    try:
        return ji.JointInputSettings.create(
            joints, p.actuator_time_constant or t_a, command_joints=list(p.command_joints),
            length_scale=list(p.length_scale), length_offset=list(p.length_offset),
            counts_per_revolution=list(p.counts_per_revolution),
            calibration_error=list(p.calibration_error), velocity_error=list(p.velocity_error),
            time_constant_range=None if t_lo == t_hi == 0.0 else (t_lo, t_hi),
            velocity_source=p.velocity_source, bounds=p.bounds,
            max_duration=p.max_segment_duration or None,
            sample_period=p.sample_period or inner_period,
            max_speed=max_speed)
    except ji.JointInputError as err:
        raise common.ParameterError(f"parameter '{err.setting}': {err.reason}", parameter=err.setting,
                                    reason=err.reason) from None


@common.released_if_construction_fails
class JointInput(Node):
    """JointState + velocity commands in, bounded WinchState segments out."""

    def __init__(self, **kwargs: object) -> None:
        shared = kwargs.pop("shared_parameters", ())
        super().__init__("joint_input", **kwargs)  # type: ignore[arg-type]
        self.params = p = read_parameters(self, JointInputParams, shared)  # type: ignore[arg-type]
        case = common.load_case(p.case_file, p.robot_file, p.controller_file)
        if case.robot.n_cables != (len(p.joints) or case.robot.n_cables):
            raise common.ParameterError(
                f"parameter 'joints': {len(p.joints)} joints, the robot {case.robot.name} has "
                f"{case.robot.n_cables} cables", parameter="joints", value=list(p.joints),
                reason=f"{len(p.joints)} joints for {case.robot.n_cables} cables")
        self.settings = settings_of(p, case.robot.n_cables, case.controller.actuator_time_constant,
                                    case.controller.inner_period, case.robot.max_cable_speed)
        self.converter = ji.JointStateConverter(self.settings)
        self._cdr = common.WinchCdr(1, self.settings.joints)

        qos = common.stream_qos()
        self.winch_pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, common.TOPIC_DIAGNOSTICS, qos)
        # the inputs: subscriptions of a hidden node that no executor spins, taken by a timer in
        # the order of their DDS reception times (which command came before which sample is the
        # whole association; executors order callbacks by entity, not by arrival). No global
        # arguments (a `-r __node:=x` must not rename it too): the names are resolved by this node
        self._inbox = Node(f"_{self.get_name()}_inbox", context=self.context, namespace=self.get_namespace(),
                           start_parameter_services=False, enable_rosout=False, use_global_arguments=False)
        self.command_sub = self._inbox.create_subscription(
            Float64MultiArray, self.resolve_topic_name(common.TOPIC_COMMANDS), _unused, qos)
        self.joint_sub = self._inbox.create_subscription(
            JointState, self.resolve_topic_name(common.TOPIC_JOINT_STATES), _unused, qos)
        self._held: list[tuple[int, int, Any]] = []  # taken, received after the last poll began
        self._closing = False
        self.poll_timer = common.wall_timer(self, p.poll_period, self._poll)
        self.ready_nodes: dict[str, dict[str, str]] = {}
        self.ready_sub = self.create_subscription(DiagnosticStatus, common.TOPIC_READY, self._on_ready,
                                                  common.ready_qos())
        self.ready: common.ReadyAnnouncer | None = None
        self.started = False
        self._waiting_since = self._wait_logged = time.monotonic()
        self.wait_timer = common.wall_timer(self, WAIT_CHECK_PERIOD, self._on_wait_timer)
        self.diag_timer = common.wall_timer(self, p.diagnostics_period, self._on_diagnostics_timer)
        self.add_post_set_parameters_callback(self._apply_parameters)

        # figures (diagnostics)
        self.samples_received = 0
        self.samples_before_start = 0
        self.commands_received = 0
        self.segments_published = 0
        self.faults: dict[str, int] = {}  # kind -> count
        self.last_fault = ""
        self._fault_at = 0.0  # time.monotonic() of the last fault
        self._logged: dict[str, tuple[float, int]] = {}  # kind -> (last log time, faults not logged since)
        self._last_tick = -1  # command count of the last segment published (outer_tick, outer_update)
        st = self.settings
        rng = st.time_constant_range
        self.get_logger().info(
            f"robot {case.robot.name}: joints {', '.join(st.joints)} (cables 1..{st.n_cables}); commands from "
            f"{self.command_sub.topic_name} ({', '.join(st.command_joints)}); t_a {st.time_constant} s"
            + (f" in [{rng[0]}, {rng[1]}] s" if rng else " exactly")
            + ("" if st.bounds else "; bounds off: exact segments")
            + f"; samples every {st.sample_period:g} s, segments longer than {st.max_duration:g} s refused"
            + f"; commands above {st.max_speed:g} m/s refused")

    # -- parameters -------------------------------------------------------------------------
    def _apply_parameters(self, changed: list[Parameter]) -> None:
        """Apply the live parameters once set (log_period): the new typed parameters replace the old."""
        self.params = updated(self.params, changed)

    # -- start ------------------------------------------------------------------------------
    def _on_ready(self, msg: DiagnosticStatus) -> None:
        self.ready_nodes[msg.name] = {kv.key: kv.value for kv in msg.values}

    def waiting_for(self) -> str:
        """What the start still waits for ('' = nothing): ready certifiers (still in the graph)
        whose winch_state subscription is matched."""
        alive = {f"{str(i.node_namespace).rstrip('/')}/{i.node_name}"
                 for i in self.get_publishers_info_by_topic(self.ready_sub.topic_name)}
        have = sum(1 for name, v in self.ready_nodes.items() if name in alive
                   and v.get("role") == common.ROLE_CERTIFIER and int(v.get("winch_state_publishers", 0)) >= 1)
        if have < self.params.wait_for_certifiers:
            return f"{self.params.wait_for_certifiers} ready certifier(s) (have {have})"
        return ""

    def _on_wait_timer(self) -> None:
        missing = self.waiting_for()
        now = time.monotonic()
        if missing:
            if now - self._wait_logged >= WAIT_LOG_PERIOD:
                self._wait_logged = now
                self.get_logger().info(f"waiting {now - self._waiting_since:.0f} s for {missing} "
                                       f"({self.samples_before_start} samples dropped meanwhile)")
            return
        self.wait_timer.cancel()
        self.started = True
        self.get_logger().info("starting: segment 0 begins at the next JointState")
        # last: subscriptions up and the certifier listening (winch_sim output standard waits for this)
        self.ready = common.ReadyAnnouncer(self, common.ROLE_JOINT_INPUT,
                                           {"joint_states": self.joint_sub, "commands": self.command_sub})

    # -- input ------------------------------------------------------------------------------
    def _poll(self, final: bool = False) -> None:
        """Take every waiting command and JointState and handle them in the order of their DDS
        reception times; those received after this poll began are held for the next one (a
        sample taken now may otherwise precede a command that arrived before it but is taken
        later). A command and a sample received at the same nanosecond: the command first."""
        if self._closing:
            return
        cut = time.time_ns()
        batch = self._held
        for kind, sub in ((0, self.command_sub), (1, self.joint_sub)):
            with sub.handle:
                take = sub.handle.take_message
                while (got := take(sub.msg_type, False)) is not None:
                    msg, info = got
                    batch.append((int(info["received_timestamp"]), kind, msg))
        if not batch:
            return
        batch.sort(key=lambda m: (m[0], m[1]))
        keep = len(batch) if final else bisect.bisect_right(batch, cut, key=lambda m: m[0])
        self._held = batch[keep:]
        for _, kind, msg in batch[:keep]:
            try:
                if kind == 0:
                    self._on_command(msg)
                else:
                    self._on_joint_state(msg)
            except Exception as err:  # a message nothing above foresaw: refused, the node keeps running
                what = "command" if kind == 0 else "JointState"
                self._fault(ji.Fault(ji.COMMAND if kind == 0 else ji.SAMPLE, -1,
                                     f"{what} refused: {type(err).__name__}: {err}"))

    def _on_command(self, msg: Float64MultiArray) -> None:
        self.commands_received += 1
        fault = self.converter.command(msg.data)
        if fault is not None:
            self._fault(fault)

    def _on_joint_state(self, msg: JointState) -> None:
        self.samples_received += 1
        if not self.started:
            self.samples_before_start += 1
            return
        st = msg.header.stamp
        out = self.converter.joint_state(st.sec * 1_000_000_000 + st.nanosec, msg.name, msg.position, msg.velocity)
        if out.segment is not None:
            tick = out.command_count
            winch, _, _ = self._cdr.messages(out.segment, (tick, tick != self._last_tick), joints=False)
            self._last_tick = tick
            self.winch_pub.publish(winch)
            self.segments_published += 1
        for f in out.faults:
            self._fault(f)

    def _fault(self, f: ji.Fault) -> None:
        self.faults[f.kind] = self.faults.get(f.kind, 0) + 1
        self.last_fault = f.message
        now = time.monotonic()
        self._fault_at = now
        last, quiet = self._logged.get(f.kind, (-1e300, 0))
        if now - last < self.params.log_period:
            self._logged[f.kind] = (last, quiet + 1)
            return
        more = f" ({quiet} more '{f.kind}' fault(s) since the last one logged)" if quiet else ""
        if f.kind in _ERROR_KINDS:  # (rclpy: one severity per call site)
            self.get_logger().error(f.message + more)
        else:
            self.get_logger().warning(f.message + more)
        self._logged[f.kind] = (now, 0)

    # -- diagnostics ------------------------------------------------------------------------
    def _on_diagnostics_timer(self) -> None:
        self.diag_pub.publish(self.diagnostics())

    def diagnostics(self) -> DiagnosticArray:
        """The ``/diagnostics`` message of now: level, message, counters."""
        recent = time.monotonic() - self._fault_at < 2.0 * self.diag_timer.timer_period_ns * 1e-9
        level, message = DiagnosticStatus.OK, "converting"
        if not self.started:
            level, message = DiagnosticStatus.WARN, f"waiting for {self.waiting_for() or 'the start'}"
        elif self.converter.samples == 0:
            level, message = DiagnosticStatus.WARN, f"no JointState on {self.joint_sub.topic_name} yet"
        elif not self.converter.has_command:
            level, message = DiagnosticStatus.ERROR, f"no valid command in force ({self.command_sub.topic_name})"
        if recent and level < DiagnosticStatus.ERROR:
            level, message = DiagnosticStatus.ERROR, f"bad input: {self.last_fault}"
        st = DiagnosticStatus(level=level, name=f"{self.get_fully_qualified_name()}: joint input", message=message,
                              hardware_id=f"joint_input@{self.get_namespace()}")
        origin = self.converter.origin_ns
        values: dict[str, object] = {
            "samples_received": self.samples_received,
            "samples_before_start": self.samples_before_start,
            "samples_converted": self.converter.samples,
            "samples_lost": self.converter.samples_lost,
            "commands_received": self.commands_received,
            "segments_published": self.segments_published,
            **{f"faults_{k}": self.faults.get(k, 0) for k in (ji.STAMP, ji.SAMPLE, ji.COMMAND, ji.NO_COMMAND,
                                                              ji.NO_VELOCITY, ji.INCONSISTENT, ji.DURATION)},
            "time_origin_s": "" if origin is None else f"{origin * 1e-9:.9f}",
            "sample_period_s": f"{self.settings.sample_period:g}",
            "max_segment_duration_s": f"{self.settings.max_duration:g}",
            "last_fault": self.last_fault,
        }
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        return common.diagnostic_array(self, st)


    def destroy_node(self) -> None:
        """Stop polling, then destroy this node and the input node (what it still holds is
        dropped)."""
        self._closing = True
        self.poll_timer.cancel()
        super().destroy_node()
        self._inbox.destroy_node()


def _unused(_msg: object) -> None:
    """The inbox subscriptions' callback (never called: no executor spins the inbox node)."""


def main(args: Sequence[str] | None = None) -> int:
    """``ros2 run cdpr_monitor joint_input``; returns the exit code (2 for a bad parameter)."""
    parser = argparse.ArgumentParser(prog="joint_input", description=__doc__.split("\n\n")[0])
    common.add_executor_argument(parser)
    common.add_case_arguments_help(parser)
    opts, ros_args = parser.parse_known_args(list(sys.argv[1:] if args is None else args))
    return common.run_main("joint_input", ros_args, JointInput, opts.executor)


if __name__ == "__main__":
    sys.exit(main())
