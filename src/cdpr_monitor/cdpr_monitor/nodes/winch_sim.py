"""winch_sim: simulated winches of a CDPR driven by the paper's two-loop controller.

Publishes every inner-loop segment (exact segment data) as ``cdpr_msgs/WinchState`` on
``winch_state`` and the cable lengths as ``sensor_msgs/JointState`` on ``joint_states``; with
``publish_clock`` it also drives ``/clock`` (the segment start times) so that the suite can run
on simulated time.  With ``output standard`` it publishes instead what a ros2_control cable
robot publishes (``joint_input`` turns it into WinchStates): ``joint_states`` with the winch
joints' positions (rad, whole encoder counts of ``counts_per_revolution``) and velocities
(rad/s) at each segment start, and the velocity controller's commands (rad/s,
``std_msgs/Float64MultiArray`` on ``velocity_controller/commands``) at each outer-loop update,
published before the sample of the update that applies them; after the last segment, one more
sample (its end state) completes it.

Pacing (``rate``, the real-time factor): ``rate > 0`` publishes segment k at wall time
``t_k / rate`` after the start (late ticks catch up: segments are never dropped), from a thread
of its own that sleeps until each segment is due (a 1 kHz rclpy timer cost about three times the
CPU per tick: docs/performance.md); the executor's callbacks (acknowledgements, plans, parameter
changes) and that thread take turns on one lock;
``rate == 0`` runs as fast as the certifier keeps up: segment k is published only once the
certifier's CableState of segment ``k - max_in_flight`` arrived on ``cable_state`` (flow
control).  ``max_in_flight > 0`` also bounds the lead in real-time mode (the simulation then
slows down rather than running away from a slow certifier).

Acknowledgements: winch_sim subscribes to ``cable_state`` only while it needs them: from the
start with flow control or a window (``max_in_flight > 0``), else from :data:`ACK_LEAD` s of
wall time before the end of the run (to know when the run is acknowledged), or once a parameter
change makes it need them.  That late subscription is TRANSIENT_LOCAL when every ``cable_state``
publisher offers it (the certifier does: the CableStates published before it matched still
arrive), VOLATILE otherwise.  A subscription at 1 kHz cost winch_sim about a fifth of its CPU
per segment (docs/performance.md).

The end of the run: the last segment's WinchState has ``last_segment`` true; once every segment
is acknowledged (when certifiers were waited for) the node exits (``exit_when_done``, as ``ros2
bag play`` does at the end of its bag), or, with ``exit_when_done`` false, stays up idle with its
stream publishers withdrawn, so that a next run by another publisher is no second publisher.
By default it waits for a ready recorder too (``wait_for_recorder``), so that the bag is complete
whatever the start order.

The desired trajectory: the trajectory file's (``trajectory_source file``, the default), or the
plans a planner publishes as ``trajectory_msgs/MultiDOFJointTrajectory`` on
``planned_trajectory`` (``trajectory_source topic``: :mod:`.plan_follower`, replies on
``plan_status``); in topic mode ``duration`` 0 means a run without a set end (until stopped).
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.msg import (
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from cdpr_msgs.msg import CableState, WinchState

from .. import joint_input, runner
from ..node_params import JointInputParams, WinchSimParams
from ..winch import WinchSegment
from . import common
from .parameters import parameters_of, read_parameters, updated
from .plan_follower import PlanFollower

FLOW_PERIOD = 0.05  # s wall: once started, the timer that withdraws, raises the pacer's errors and, in
# flow-control mode, is the safety net (acknowledgements drive it)
PACER_WAIT = 0.01  # s wall: the pacer re-checks at least this often (a rate change, a window, a stop)
ACK_LEAD = 1.0  # s wall: without flow control or window, cable_state is subscribed this long before the end


#: the case files, then the parameters declared in :data:`cdpr_monitor.settings.WINCH_SIM`
#: (:class:`~cdpr_monitor.node_params.WinchSimParams`)
PARAMETERS: common.ParameterTable = parameters_of(WinchSimParams.SETTINGS)

MAX_PER_CALLBACK = 100  # segments published per callback at most (a winch that fell behind returns
# to the executor in between, so that a signal or an acknowledgement is handled)
WAIT_CHECK_PERIOD = 0.05  # s wall: start conditions checked this often while waiting
WAIT_LOG_PERIOD = 5.0  # s wall: what it waits for is logged this often


OPEN_ENDED = 2**62  # segments of a run without a set end (trajectory_source topic, duration 0)
WAITING_FOR_RECORDER = "a ready recorder"  # what waiting_for() names for wait_for_recorder


def _flow_control_problem(rate: float, max_in_flight: int, standard: bool = False) -> str:
    """Why ``rate`` and ``max_in_flight`` cannot run together ('' when they can): with
    ``output standard`` a segment is acknowledged only after the next sample, hence 2."""
    need = 2 if standard else 1
    if rate == 0.0 and max_in_flight < need:
        return f"rate 0 (flow control) needs max_in_flight >= {need}" + (" with output standard" if standard else "")
    return ""


@common.released_if_construction_fails
class WinchSim(Node):
    """Runs the controller and winch model of a case and publishes its segments."""

    def __init__(self, **kwargs: object) -> None:
        shared = kwargs.pop("shared_parameters", ())
        super().__init__("winch_sim", **kwargs)  # type: ignore[arg-type]
        self.params = p = read_parameters(self, WinchSimParams, shared)  # type: ignore[arg-type]
        self.standard = p.output == "standard"
        why = _flow_control_problem(p.rate, p.max_in_flight, self.standard)
        if why:
            raise common.ParameterError(why)
        self._load_case(p)
        self._create_endpoints(p)
        self._init_figures()
        # the pacer thread (started with the run) and the executor's callbacks take turns on it
        self._lock = threading.Condition()
        self._pacer: threading.Thread | None = None
        self._stopping = False
        self._pacer_error: BaseException | None = None
        self.wait_for_recorder = p.wait_for_recorder  # until recorder_timeout gives up waiting
        self._others_ready_at: float | None = None  # when all but the recorder were there
        self.withdrawn = False  # stream publishers destroyed after the run (exit_when_done false)
        self.plans: PlanFollower | None = None
        if p.trajectory_source == "topic":
            self.plans = PlanFollower(
                self, self.controller, self.setup.model, self.case.robot, self.setup.trajectory.pose(0.0),
                lambda: self.published, None if self.total == OPEN_ENDED else self.controller.segment_start(self.total),
                p.plan_joint, p.plan_position_tolerance, p.plan_orientation_tolerance, lock=self._lock)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.get_logger().info(
            f"case {self.case.name}: {self.n_cables} cables, "
            f"{'no set number of' if self.total == OPEN_ENDED else self.total} segments of "
            f"{self.controller.inner_period} s, rate {p.rate or 'flow control'}, "
            f"window {p.max_in_flight or 'unlimited'}"
            + (f"; output standard: joints {', '.join(self.joint_names)}" if self.standard else "")
            + (f"; trajectory from plans on {self.plans.sub.topic_name}" if self.plans is not None else "")
        )

    def _load_case(self, p: WinchSimParams) -> None:
        """The case with the controller overrides, its controller and model, the number of
        segments to run and, with output standard, the joints."""
        case = common.load_case(p.case_file, p.robot_file, p.controller_file, p.trajectory_file)
        self.case = common.override_controller(case, p.gain, p.actuator_time_constant, p.inner_period,
                                               p.outer_period)
        self.setup = runner.build(self.case)
        self.controller = self.setup.controller
        self.n_cables = self.setup.model.n_cables
        from_topic = p.trajectory_source == "topic"
        duration = p.duration or (0.0 if from_topic else float(self.case.trajectory.duration))
        self.total = round(duration / self.controller.inner_period) if duration else OPEN_ENDED
        self.joints: joint_input.JointInputSettings | None = None
        if self.standard:
            from .joint_input import settings_of

            # the encoder model of joint_input's parameters of the same names; exact otherwise
            self.joints = settings_of(JointInputParams(joints=p.joints, length_scale=p.length_scale,
                                                       length_offset=p.length_offset,
                                                       counts_per_revolution=p.counts_per_revolution,
                                                       actuator_time_constant=p.actuator_time_constant),
                                      self.n_cables, self.controller.time_constant)
            if self.joints.n_cables != self.n_cables:
                raise common.ParameterError(f"parameter 'joints': {self.joints.n_cables} joints, the robot has "
                                            f"{self.n_cables} cables")
            self.joint_names = list(self.joints.joints)
        else:
            self.joint_names = [f"cable_{i + 1}" for i in range(self.n_cables)]
        self._cdr = common.WinchCdr(self.controller.inner_per_outer, self.joint_names)

    def _create_endpoints(self, p: WinchSimParams) -> None:
        qos = common.stream_qos()
        # output standard: no winch_state publisher (joint_input is the one the certifier hears)
        self.winch_pub = None if self.standard else self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, qos)
        self.command_pub = self.create_publisher(Float64MultiArray, common.TOPIC_COMMANDS, qos) \
            if self.standard else None
        self.joint_pub = self.create_publisher(JointState, common.TOPIC_JOINT_STATES, qos)
        self.clock_pub = self.create_publisher(Clock, common.TOPIC_CLOCK, qos) if p.publish_clock else None
        self.ack_sub: Any = None  # cable_state, while needed (_subscribe_acks)
        if self._acks_needed():
            self._subscribe_acks()
        self.ready_nodes: dict[str, dict[str, str]] = {}  # name -> key-values of its last ready message
        self.ready_sub = self.create_subscription(DiagnosticStatus, common.TOPIC_READY, self._on_ready,
                                                  common.ready_qos())
        self.timer = common.wall_timer(self, WAIT_CHECK_PERIOD, self._on_tick)

    def _init_figures(self) -> None:
        self._waiting_since = time.monotonic()
        self._wait_logged = self._waiting_since
        self.published = 0  # segments published
        self.acked = -1  # highest sequence acknowledged by the certifier
        self.acks = 0
        self.counts: dict[str, int] = {}
        self._matched_at: float | None = None
        self._wall_start: float | None = None
        self.wall_end: float | None = None
        self.finished = False  # every segment published

    # -- parameters ---------------------------------------------------------------------
    def _validate_parameters(self, changed: list[Parameter]) -> SetParametersResult:
        """Refuse a live change that leaves flow control without a window (ranges and
        read-only parameters are checked by rclpy)."""
        values = {q.name: q.value for q in changed}
        rate = float(values.get("rate", self.params.rate))
        window = int(values.get("max_in_flight", self.params.max_in_flight))
        why = _flow_control_problem(rate, window, self.standard)
        return SetParametersResult(successful=not why, reason=why)

    def _apply_parameters(self, changed: list[Parameter]) -> None:
        """Apply the live parameters once set: the schedule stays continuous across a rate change."""
        with self._lock:
            self.params = updated(self.params, changed)
            if any(q.name == "rate" for q in changed) and self._wall_start is not None:
                self._rebase()
            if self._acks_needed():
                self._subscribe_acks()
            self._lock.notify()

    def _rebase(self) -> None:
        """Keep the schedule continuous when the rate changes: segment `published` is due now."""
        if self.params.rate > 0 and self._wall_start is not None:
            self._wall_start = time.monotonic() - self.controller.segment_start(self.published) / self.params.rate

    # -- acknowledgements ---------------------------------------------------------------------
    def _acks_needed(self) -> bool:
        """Whether publishing waits for acknowledgements now (flow control, a window)."""
        return self.params.rate == 0.0 or self.params.max_in_flight > 0

    def _end_near(self) -> bool:
        """Whether the run's end is at most :data:`ACK_LEAD` s of wall time away (or passed)."""
        if self.total == OPEN_ENDED or self._wall_start is None or self.params.rate <= 0.0:
            return False
        left = self.controller.segment_start(self.total) - self.controller.segment_start(self.published)
        return left / self.params.rate <= ACK_LEAD

    def _subscribe_acks(self) -> None:
        """Subscribe to ``cable_state`` (raw: only the sequence is read, common.header_sequence):
        TRANSIENT_LOCAL, KEEP_LAST(1) if every publisher the graph shows offers TRANSIENT_LOCAL
        (at least one), else the stream's QoS (VOLATILE)."""
        if self.ack_sub is not None:
            return
        infos = self.get_publishers_info_by_topic(self.resolve_topic_name(common.TOPIC_CABLE_STATE))
        latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        qos = common.latched_qos(1) if latched else common.stream_qos()
        self.ack_sub = self.create_subscription(CableState, common.TOPIC_CABLE_STATE, self._on_cable_state, qos,
                                                raw=True)

    # -- callbacks ------------------------------------------------------------------------
    def _on_cable_state(self, data: bytes) -> None:
        seq = common.header_sequence(data)
        with self._lock:
            self.acks += 1
            if seq > self.acked:
                self.acked = seq
            if self.params.rate == 0.0:
                self._publish_due()
            elif self.params.max_in_flight > 0:
                self._lock.notify()  # a pacer waiting for the window

    def _on_ready(self, msg: DiagnosticStatus) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        role = values.get("role", "")
        if role in (common.ROLE_CERTIFIER, common.ROLE_RECORDER, common.ROLE_JOINT_INPUT):
            if msg.name not in self.ready_nodes and self._wall_start is None:
                self.get_logger().info(f"{role} {msg.name} is ready")
            self.ready_nodes[msg.name] = values

    def _on_tick(self) -> None:
        if self._pacer_error is not None:  # raised where a timer's exception goes: out of spin
            raise self._pacer_error
        with self._lock:
            if self._wall_start is None:
                if not self._ready():
                    return
                self._pacer = threading.Thread(target=self._pace, name="winch_sim-pacer", daemon=True)
                self._pacer.start()
            if self.ack_sub is None and self._end_near():  # (flow control, a window: subscribed when set)
                self._subscribe_acks()
            if self.params.rate == 0.0:
                self._publish_due()
            if self.finished and not self.params.exit_when_done and not self.withdrawn and self.run_over:
                self._withdraw()

    def _pace(self) -> None:
        """The pacer thread: publish each segment when it is due (``_publish_due``), sleeping
        (the lock released) until the next is due, at most :data:`PACER_WAIT`; in flow-control
        mode (rate 0) the acknowledgements publish and this only waits."""
        try:
            with self._lock:
                while not self.finished and not self._stopping:
                    if self.params.rate > 0.0:
                        self._publish_due()
                    if self.finished or self._stopping:
                        return
                    self._lock.wait(self._until_due())
        except Exception as err:  # a context shut down under it ends the run quietly
            if self.context.ok() and not self._stopping:
                self._pacer_error = err

    def _until_due(self) -> float:
        """Wall s until the next segment is due (0: now, e.g. behind schedule), at most
        :data:`PACER_WAIT`; :data:`FLOW_PERIOD` while flow control or the window holds it (an
        acknowledgement or a parameter change wakes the pacer at once)."""
        rate, k = self.params.rate, self.published
        start = self._wall_start
        if rate <= 0.0 or start is None or (0 < self.params.max_in_flight < k - self.acked):
            return FLOW_PERIOD
        return min(PACER_WAIT, max(0.0, start + self.controller.segment_start(k) / rate - time.monotonic()))

    def destroy_node(self) -> None:
        """Stop the pacer thread (after the segment it is publishing), then destroy the node."""
        with self._lock:
            self._stopping = True
            self._lock.notify()
        if self._pacer is not None and self._pacer is not threading.current_thread():
            self._pacer.join(timeout=5.0)
        super().destroy_node()

    def _withdraw(self) -> None:
        """The run is over and the node stays up: its readers' acknowledgements flushed, the
        stream publishers leave the graph (a next run by another publisher is no second one)."""
        common.flush_publishers(self)
        for pub in (self.winch_pub, self.command_pub, self.joint_pub, self.clock_pub):
            if pub is not None:
                self.destroy_publisher(pub)
        self.withdrawn = True
        self.get_logger().info("run over: stream publishers withdrawn (exit_when_done false: staying up)")

    # -- pacing ---------------------------------------------------------------------------
    def _ready(self) -> bool:
        now = time.monotonic()
        if self._matched_at is None:
            missing = self.waiting_for()
            if missing == WAITING_FOR_RECORDER and self.params.recorder_timeout > 0.0:
                if self._others_ready_at is None:
                    self._others_ready_at = now
                if now - self._others_ready_at >= self.params.recorder_timeout:
                    self.get_logger().warning(
                        f"no ready recorder after {self.params.recorder_timeout:g} s (recorder_timeout): starting "
                        "without "
                        "one; nothing records this run from segment 0 (a recorder started later says it joined late)")
                    self.wait_for_recorder = False
                    missing = self.waiting_for()
            elif missing != WAITING_FOR_RECORDER:
                self._others_ready_at = None
            if missing:
                if now - self._wait_logged >= WAIT_LOG_PERIOD:
                    self._wait_logged = now
                    hint = (" (start one: cdpr-run recorder / ros2 run cdpr_monitor recorder; "
                            "-p wait_for_recorder:=false runs without)" if WAITING_FOR_RECORDER in missing else "")
                    self.get_logger().info(f"waiting {now - self._waiting_since:.0f} s for {missing}{hint}")
                return False
            self._matched_at = now
        if now - self._matched_at < self.params.start_delay:
            return False
        self._wall_start = now
        # a new timer (the EventsExecutor does not see a changed timer_period_ns): the pacer
        # thread publishes (_on_tick starts it)
        self.timer.cancel()
        self.timer = common.wall_timer(self, FLOW_PERIOD, self._on_tick)
        if self.clock_pub is not None:
            clocks = self.count_publishers(common.TOPIC_CLOCK)
            if clocks > 1:
                self.get_logger().warning(
                    f"/clock has {clocks - 1} other publisher(s): with robots in several namespaces, "
                    "set publish_clock false in all but one")
        self.get_logger().info("starting")
        return True

    def waiting_for(self) -> str:
        """What the start still waits for ('' = nothing).

        A certifier counts once its ready message says its winch_state subscription is matched
        (and, with flow control, this node's cable_state subscription is matched with as many
        publishers as there are certifiers); the recorder once its winch_state subscription is
        matched and its cable_state one with every counted certifier; with ``output standard``
        (and certifiers to wait for) also a joint_input whose joint_states and commands
        subscriptions are matched.  Only nodes that still
        publish on ``ready`` count (a node that died is gone from the graph)."""
        alive = {_full_name(i) for i in self.get_publishers_info_by_topic(self.ready_sub.topic_name)}
        ready = {name: v for name, v in self.ready_nodes.items() if name in alive}

        def matched(values: dict[str, str], key: str, n: int) -> bool:
            # no such key: that node does not subscribe to the topic (a recorder told other topics)
            return int(values.get(f"{key}_publishers", n)) >= n

        certifiers = [n for n, v in ready.items()
                      if v["role"] == common.ROLE_CERTIFIER and matched(v, "winch_state", 1)]
        wanted = self.params.wait_for_certifiers
        acks = 0 if self.ack_sub is None else self.ack_sub.get_publisher_count()
        if self.params.rate == 0.0 and acks < min(len(certifiers), wanted):
            certifiers = []
        counted = min(len(certifiers), max(self.params.wait_for_certifiers, 1))
        recorders = [n for n, v in ready.items() if v["role"] == common.ROLE_RECORDER
                     and matched(v, "winch_state", 1) and matched(v, "cable_state", counted)]
        out = []
        if len(certifiers) < self.params.wait_for_certifiers:
            out.append(f"{self.params.wait_for_certifiers} ready certifier(s) (have {len(certifiers)})")
        if self.wait_for_recorder and not recorders:
            out.append(WAITING_FOR_RECORDER)
        if self.standard and self.params.wait_for_certifiers > 0 and not any(
                v["role"] == common.ROLE_JOINT_INPUT and matched(v, "joint_states", 1) and matched(v, "commands", 1)
                for v in ready.values()):
            out.append("a ready joint_input")
        pub = self.joint_pub if self.winch_pub is None else self.winch_pub
        subs = pub.get_subscription_count()
        if subs < self.params.wait_for_subscribers:
            out.append(f"{self.params.wait_for_subscribers} matched {pub.topic_name.lstrip('/')} subscriptions "
                       f"(have {subs})")
        return ", ".join(out)

    def _publish_due(self) -> None:
        if self._wall_start is None or self.finished:
            return
        stop = self.published + MAX_PER_CALLBACK
        window, rate = self.params.max_in_flight, self.params.rate
        while self.published < self.total:
            k = self.published
            if k >= stop:  # behind schedule: catch up over several callbacks (signals, acks)
                return
            if window > 0 and k > self.acked + window:
                return
            if rate > 0.0 and time.monotonic() - self._wall_start < self.controller.segment_start(k) / rate:
                return
            self._publish(self.controller.next_segment(), last=k == self.total - 1)
            if self.plans is not None:
                self.plans.progress()
        if self.standard:  # the end sample of the last segment (joint_input completes a segment at the next sample)
            self._publish_joints(self.controller.next_segment(), command=False)
        self.finished = True
        self.wall_end = time.monotonic()
        wall = self.wall_end - self._wall_start
        sim = self.controller.segment_start(self.total)
        self.get_logger().info(
            f"published all {self.total} segments ({sim:.4f} s simulated) in {wall:.2f} s wall "
            f"(real-time factor {sim / wall if wall > 0 else float('inf'):.4f}); "
            f"last acknowledged {self.acked}"
        )

    def _publish(self, seg: WinchSegment, last: bool = False) -> None:
        if self.standard:
            self._publish_joints(seg, command=seg.sequence % self.controller.inner_per_outer == 0)
            self.published += 1
            return
        assert self.winch_pub is not None
        display = last or seg.sequence % self.params.joint_states_every == 0  # joint_states at a display's rate
        winch, clock, joints = self._cdr.messages(seg, last=last, joints=display)  # serialized (common.WinchCdr)
        if self.clock_pub is not None:
            self.clock_pub.publish(clock)
            self._count(common.TOPIC_CLOCK)
        self.winch_pub.publish(winch)
        self._count(common.TOPIC_WINCH_STATE)
        if display:
            self.joint_pub.publish(joints)
            self._count(common.TOPIC_JOINT_STATES)
        self.published += 1

    def _publish_joints(self, seg: WinchSegment, command: bool) -> None:
        """Output standard: the velocity command of an outer-loop update (before the sample
        of the update that applies it), then the sample at the segment start, and the clock."""
        assert self.joints is not None and self.command_pub is not None
        enc = joint_input.encode(self.joints, seg.length, seg.velocity, seg.commanded)
        if command:
            self.command_pub.publish(Float64MultiArray(data=enc.command.tolist()))
            self._count(common.TOPIC_COMMANDS)
        joints, clock = self._cdr.joint_state(seg.start, enc.position.tolist(), enc.velocity.tolist())
        if self.clock_pub is not None:
            self.clock_pub.publish(clock)
            self._count(common.TOPIC_CLOCK)
        self.joint_pub.publish(joints)
        self._count(common.TOPIC_JOINT_STATES)

    def _count(self, topic: str) -> None:
        self.counts[topic] = self.counts.get(topic, 0) + 1

    # -- state for callers ----------------------------------------------------------------
    @property
    def all_acknowledged(self) -> bool:
        """Every segment published and acknowledged by the certifier."""
        return self.finished and self.acked >= self.total - 1

    @property
    def run_over(self) -> bool:
        """Every segment published and, when certifiers were waited for, acknowledged."""
        return self.finished and (self.all_acknowledged or self.params.wait_for_certifiers == 0)

    @property
    def started_at(self) -> float | None:
        """time.monotonic() when publishing started (None before)."""
        return self._wall_start

    @property
    def wall_elapsed(self) -> float:
        """Wall seconds since the first segment was published (0 before)."""
        if self._wall_start is None:
            return 0.0
        return (self.wall_end if self.wall_end is not None else time.monotonic()) - self._wall_start


def _full_name(info: object) -> str:
    ns = str(getattr(info, "node_namespace", "/")).rstrip("/")
    return f"{ns}/{getattr(info, 'node_name', '')}"


def parse_args(argv: Sequence[str] | None, description: str, prog: str) -> tuple[argparse.Namespace, list[str]]:
    """argparse of our options (before rclpy.init); the rest (ROS args) goes to rclpy."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    common.add_case_arguments_help(parser)
    parser.add_argument("--exit-when-done", action="store_true",
                        help="exit once every segment is published and acknowledged (the default: parameter "
                        "exit_when_done; kept for scripts)")
    common.add_executor_argument(parser)
    argv = list(sys.argv[1:] if argv is None else argv)
    return parser.parse_known_args(argv)


def main(args: Sequence[str] | None = None) -> int:
    """``ros2 run cdpr_monitor winch_sim``; returns the exit code (2 for a bad parameter)."""
    opts, ros_args = parse_args(args, __doc__.split("\n\n")[0], "winch_sim")
    return common.run_main("winch_sim", ros_args, WinchSim, opts.executor,
                           lambda node: (opts.exit_when_done or node.params.exit_when_done) and node.run_over)


if __name__ == "__main__":
    sys.exit(main())
