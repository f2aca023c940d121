"""certifier: certifies, segment by segment, which cables of the robot are taut.

Subscribes to ``winch_state`` (cdpr_msgs/WinchState, RELIABLE + KEEP_ALL) and runs the
configuration tracker of :mod:`cdpr_monitor.tracker` on every segment, in order, in a worker
thread (the callbacks only queue messages, so diagnostics keep flowing and the queueing lag is
measured).  Publishes ``cable_state`` (one CableState per received segment), ``configuration_change``
(RELIABLE + TRANSIENT_LOCAL), ``slack_alarm``, ``platform_pose``, ``cable_markers`` and
``/diagnostics``.

Bad input (non-finite values, non-positive lengths / durations / time constant, wrong cable
count) and missing, duplicated or reordered segments are reported (log, DATA_FAULT alarm,
CableState with status GAP, diagnostics) and nothing is certified across them: the next good
segment starts with ``tracker.taut = None``, so the tracker re-acquires the configuration (it
certifies every 6- and 5-cable configuration at the segment start and accepts it only if exactly
one is feasible; until then the segments get status FAILED).
"""

from __future__ import annotations

import argparse
import math
import queue
import sys
import threading
import time
from collections.abc import Sequence

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm, WinchState

from .. import params, runner
from ..certify import Status
from ..kinematics import attachment_points_world
from ..tracker import Cause, SegmentReport
from . import common

GREEN = ColorRGBA(r=0.1, g=0.8, b=0.1, a=1.0)
GREY = ColorRGBA(r=0.5, g=0.5, b=0.5, a=0.6)
ORANGE = ColorRGBA(r=1.0, g=0.55, b=0.0, a=1.0)
PLATFORM = ColorRGBA(r=0.2, g=0.4, b=0.9, a=0.5)


def _descriptor(kind: int, description: str, read_only: bool = True, **ranges: object) -> ParameterDescriptor:
    return ParameterDescriptor(type=kind, description=description, read_only=read_only, **ranges)


PARAMETERS: dict[str, tuple[object, ParameterDescriptor]] = {
    "case_file": ("", _descriptor(ParameterType.PARAMETER_STRING,
                                  "case file (YAML); '' = params/paper_case.yaml")),
    "robot_file": ("", _descriptor(ParameterType.PARAMETER_STRING, "robot file replacing the case's")),
    "trajectory_file": ("", _descriptor(ParameterType.PARAMETER_STRING,
                                        "trajectory + initial state file replacing the case's")),
    "tracker_file": ("", _descriptor(ParameterType.PARAMETER_STRING, "tracker settings replacing the case's")),
    "initial_configuration": ("", _descriptor(
        ParameterType.PARAMETER_STRING,
        "taut cables at segment 0, e.g. '345678'; '' = the case's initial state; "
        "'acquire' = certify it from the first segment")),
    "time_tolerance": (1e-9, _descriptor(
        ParameterType.PARAMETER_DOUBLE, "allowed mismatch between a segment's start and the previous end, s",
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.0, step=0.0)])),
    "diagnostics_period": (1.0, _descriptor(
        ParameterType.PARAMETER_DOUBLE, "period of /diagnostics, s (wall)",
        floating_point_range=[FloatingPointRange(from_value=0.01, to_value=60.0, step=0.0)])),
    "lag_warning": (1.0, _descriptor(
        ParameterType.PARAMETER_DOUBLE, "wall-clock lag behind the winch above which diagnostics WARN, s",
        read_only=False, floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.0e6, step=0.0)])),
    "markers_every": (20, _descriptor(
        ParameterType.PARAMETER_INTEGER,
        "publish cable_markers every n-th segment (20: 50 Hz at 1 kHz, plenty for RViz / Foxglove; "
        "1 = every segment, which costs about a quarter of a millisecond per segment)",
        read_only=False,
        integer_range=[IntegerRange(from_value=1, to_value=1_000_000, step=1)])),
    "pose_every": (1, _descriptor(
        ParameterType.PARAMETER_INTEGER,
        "publish platform_pose every n-th certified segment (1 = every one)",
        read_only=False,
        integer_range=[IntegerRange(from_value=1, to_value=1_000_000, step=1)])),
    "poll_period": (0.002, _descriptor(
        ParameterType.PARAMETER_DOUBLE,
        "the worker thread takes the WinchStates waiting on winch_state every this many s and "
        "certifies them in a batch (the subscription belongs to the hidden node _<name>_inbox, "
        "which nobody spins; a wake-up per period, not two per segment); "
        "0 = a callback per WinchState that queues it for the worker",
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.0, step=0.0)])),
    "change_history": (100, _descriptor(
        ParameterType.PARAMETER_INTEGER, "configuration changes kept for late subscribers (TRANSIENT_LOCAL depth)",
        integer_range=[IntegerRange(from_value=1, to_value=100_000, step=1)])),
    "max_gap_states": (100, _descriptor(
        ParameterType.PARAMETER_INTEGER, "at most this many GAP CableStates per gap (one per missing segment)",
        integer_range=[IntegerRange(from_value=1, to_value=1_000_000, step=1)])),
}


class Certifier(Node):
    """Certified cable-configuration monitor of a stream of winch segments."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__("certifier", **kwargs)  # type: ignore[arg-type]
        self.add_on_set_parameters_callback(self._on_set_parameters)
        for name, (default, descriptor) in PARAMETERS.items():
            self.declare_parameter(name, default, descriptor)
        common.reject_unknown_parameters(self)
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        case = common.load_case(p["case_file"], p["robot_file"], "", p["trajectory_file"], p["tracker_file"])
        setup = runner.build(case)
        self.model = setup.model
        self.tracker = setup.tracker
        # load (or compile) the certifier kernel now, not on the first live segment
        warm = runner.build(case)
        warm.tracker.process(warm.controller.next_segment())
        self.n_cables = self.model.n_cables
        initial = str(p["initial_configuration"]).strip()
        if initial == "acquire":
            self.tracker.taut = None
        elif initial:
            self.tracker.taut = params.parse_configuration(initial, self.n_cables)
        self.robot_name = case.robot.name
        self.tolerance = float(p["time_tolerance"])
        self.lag_warning = float(p["lag_warning"])
        self.markers_every = int(p["markers_every"])
        self.pose_every = int(p["pose_every"])
        self.max_gap_states = int(p["max_gap_states"])
        self.poll_period = float(p["poll_period"])

        qos = common.stream_qos()
        self.state_pub = self.create_publisher(CableState, common.TOPIC_CABLE_STATE, qos)
        self.change_pub = self.create_publisher(
            ConfigurationChange, common.TOPIC_CHANGE, common.latched_qos(int(p["change_history"]))
        )
        self.alarm_pub = self.create_publisher(SlackAlarm, common.TOPIC_ALARM, qos)
        self.pose_pub = self.create_publisher(PoseStamped, common.TOPIC_POSE, qos)
        self.marker_pub = self.create_publisher(MarkerArray, common.TOPIC_MARKERS, qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, common.TOPIC_DIAGNOSTICS, qos)
        # polling: the worker takes from a subscription that no executor spins
        self._inbox: Node | None = None
        if self.poll_period > 0:
            self._inbox = Node(f"_{self.get_name()}_inbox", context=self.context, namespace=self.get_namespace(),
                               start_parameter_services=False, enable_rosout=False)
        topic = common.TOPIC_WINCH_STATE if self._inbox is None else self.resolve_topic_name(common.TOPIC_WINCH_STATE)
        self.winch_sub = (self._inbox or self).create_subscription(
            WinchState, topic, self._on_winch_state, common.input_qos())
        self._pose = PoseStamped()
        self._pose.header.frame_id = common.FRAME
        self._markers = self._marker_template()
        self.diag_timer = self.create_timer(float(p["diagnostics_period"]), self._on_diagnostics_timer)

        # state of the stream (worker thread only)
        self._expected: int | None = None  # next sequence expected
        self._last_end: float | None = None
        self._reacquire = False
        self._last_status: int | None = None
        self._last_taut: tuple[int, ...] | None = self.tracker.taut
        self._last_pose: tuple[np.ndarray, np.ndarray] | None = None
        # figures (read by the diagnostics timer)
        self.counts: dict[str, int] = {}
        self.received = 0
        self.processed = 0
        self.last_received_seq = -1
        self.last_sequence = -1
        self.last_t_end = 0.0
        self.gaps = 0
        self.faults = 0
        self.events = 0
        self.busy = False
        self.last_fault = ""
        self.latency_last = 0.0  # s wall: reception to publication of the segment's CableState
        self.latency_max = 0.0
        self.latency_sum = 0.0
        self.processing_max = 0.0
        self.processing_sum = 0.0
        self._rx_times: dict[int, float] = {}
        self._queue: queue.Queue[tuple[WinchState, float] | None] = queue.Queue()
        self._stop = threading.Event()
        self._batch_left = 0  # segments taken, not yet certified (polling)
        self._worker = threading.Thread(target=self._work if self._inbox is None else self._work_polling,
                                        name="certifier-worker", daemon=True)
        self._worker.start()
        label = common.label(self.tracker.taut, self.n_cables) if self.tracker.taut else "to acquire"
        self.get_logger().info(f"robot {self.robot_name} ({self.n_cables} cables), initial configuration {label}")

    # -- parameters -------------------------------------------------------------------------
    def _on_set_parameters(self, changed: list[Parameter]) -> SetParametersResult:
        for q in changed:
            if q.name == "initial_configuration" and q.value not in ("", "acquire"):
                try:
                    n = self.model.n_cables if hasattr(self, "model") else None
                    if n is not None:
                        params.parse_configuration(str(q.value), n)
                except params.ParamsError as err:
                    return SetParametersResult(successful=False, reason=str(err))
        if hasattr(self, "model"):
            for q in changed:
                if q.name == "lag_warning":
                    self.lag_warning = float(q.value)
                elif q.name == "markers_every":
                    self.markers_every = int(q.value)
                elif q.name == "pose_every":
                    self.pose_every = int(q.value)
        return SetParametersResult(successful=True)

    # -- callbacks ------------------------------------------------------------------------------
    def _on_winch_state(self, msg: WinchState) -> None:
        self.received += 1
        self.last_received_seq = max(self.last_received_seq, int(msg.sequence))
        self._queue.put((msg, time.time()))

    def _on_diagnostics_timer(self) -> None:
        self.diag_pub.publish(self.diagnostics())
        self._count(common.TOPIC_DIAGNOSTICS)

    # -- worker -----------------------------------------------------------------------------------
    def _work(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            self.busy = True
            try:
                self._handle(*item)
            except Exception as err:  # never let the worker die: report and go on
                self.get_logger().error(f"internal error on segment {item[0].sequence}: {err!r}")
                self._fault(item[0], f"internal error: {err!r}", as_gap=True)
            finally:
                self.busy = False

    def _work_polling(self) -> None:
        """Every poll_period: take what the subscription holds, certify it in order."""
        sub = self.winch_sub
        period = self.poll_period
        while not self._stop.wait(period):
            batch: list[tuple[WinchState, float]] = []
            try:
                with sub.handle:
                    take = sub.handle.take_message
                    while (got := take(WinchState, False)) is not None:
                        msg, info = got
                        # reception = DDS reception time (system clock): the wait in the reader counts as lag
                        batch.append((msg, 1e-9 * info["received_timestamp"]))
            except Exception as err:  # destroyed / shut down
                if self._stop.is_set() or not self.context.ok():
                    return
                self.get_logger().error(f"taking winch_state failed: {err!r}")
                continue
            if not batch:
                continue
            self.busy = True
            self._batch_left = len(batch)
            try:
                for msg, _ in batch:
                    self.received += 1
                    self.last_received_seq = max(self.last_received_seq, int(msg.sequence))
                for msg, t_rx in batch:
                    self._batch_left -= 1
                    try:
                        self._handle(msg, t_rx)
                    except Exception as err:  # never let the worker die: report and go on
                        self.get_logger().error(f"internal error on segment {msg.sequence}: {err!r}")
                        self._fault(msg, f"internal error: {err!r}", as_gap=True)
            finally:
                self._batch_left = 0
                self.busy = False

    def _handle(self, msg: WinchState, t_rx: float) -> None:
        """Certify one segment; ``t_rx``: its reception, ``time.time()`` s."""
        seq = int(msg.sequence)
        why = common.check_winch_state(msg, self.n_cables)
        if why:
            self._fault(msg, f"segment {seq}: bad data: {why}", as_gap=True)
            self._expected = max(self._expected or 0, seq + 1)
            self._last_end = None
            return
        if self._expected is None:
            self._expected = 0
            self._last_end = 0.0
            if seq != 0 or msg.segment_start != 0.0:
                self._reacquire = True
                self.gaps += 1
                self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.WARN, msg.segment_start, [],
                            f"stream starts at segment {seq} (t = {msg.segment_start:.9g} s): re-acquiring")
                self._expected = seq
                self._last_end = msg.segment_start
        if seq < self._expected:
            self._fault(msg, f"segment {seq}: duplicate or out of order (expected {self._expected}); ignored",
                        as_gap=False)
            return
        if seq > self._expected:
            self._missing(self._expected, seq, msg.segment_start)
        elif self._last_end is not None and abs(msg.segment_start - self._last_end) > self.tolerance:
            self._fault(msg, f"segment {seq}: starts at {msg.segment_start:.12g} s, previous segment ended "
                        f"at {self._last_end:.12g} s", as_gap=False)
            self._reacquire = True
        elif self._last_end is None:
            self._reacquire = True
        seg = common.segment_from_msg(msg)
        if self._reacquire:
            self.tracker.taut = None
            self._reacquire = False
        t0 = time.monotonic()
        try:
            rep = self.tracker.process(seg)
        except Exception as err:
            self.get_logger().error(f"tracker failed on segment {seq}: {err!r}")
            self.tracker.taut = None
            rep = SegmentReport(seq, seg.start, seg.end, Status.FAILED, None, None, (), 0, f"internal error: {err!r}")
        t1 = time.monotonic()
        self._expected = seq + 1
        self._last_end = seg.end
        self._publish_report(rep)
        t_pub = time.time()
        self.processed += 1
        self.last_sequence = seq
        self.last_t_end = seg.end
        self.latency_last = max(0.0, t_pub - t_rx)
        self.latency_max = max(self.latency_max, self.latency_last)
        self.latency_sum += self.latency_last
        self.processing_max = max(self.processing_max, t1 - t0)
        self.processing_sum += t1 - t0

    def _missing(self, first: int, seq: int, t_next: float) -> None:
        """Segments first..seq-1 never arrived."""
        t_prev = self._last_end if self._last_end is not None else math.nan
        why = f"segments {first}..{seq - 1} missing (between t = {t_prev:.9g} s and {t_next:.9g} s)"
        self.get_logger().warning(why)
        self.gaps += 1
        self.faults += 1
        self.last_fault = why
        self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR, t_next, [], why + ": re-acquiring")
        for k in range(first, min(seq, first + self.max_gap_states)):
            self._publish_state(common.gap_state_msg(k, t_prev, t_next, why))
        self._reacquire = True
        self._status_changed(Status.GAP)

    def _fault(self, msg: WinchState, why: str, as_gap: bool) -> None:
        """Bad segment: log, alarm, GAP state; with as_gap nothing is certified across it."""
        self.get_logger().error(why)
        self.faults += 1
        self.last_fault = why
        t = msg.segment_start
        self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR, t if math.isfinite(t) else 0.0, [], why)
        self._publish_state(common.gap_state_msg(int(msg.sequence), t, t + msg.segment_duration, why))
        if as_gap:
            self.gaps += 1
            self._reacquire = True
            self._status_changed(Status.GAP)

    # -- publication -------------------------------------------------------------------------------
    def _publish_report(self, rep: SegmentReport) -> None:
        n = self.n_cables
        for ev in rep.events:
            self.change_pub.publish(common.change_msg(ev, n))
            self._count(common.TOPIC_CHANGE)
            self.events += 1
            self.get_logger().info(
                f"configuration change in [{ev.t_lower:.12g}, {ev.t_upper:.12g}] s: "
                f"{common.label(ev.before, n)} -> {common.label(ev.after, n) or '?'}"
            )
            if ev.cause == Cause.TENSION_REACHED_ZERO and ev.cable >= 0:
                self._alarm(SlackAlarm.UNEXPECTED_SLACK, SlackAlarm.WARN, ev.t_lower, [ev.cable + 1],
                            f"cable {ev.cable + 1} became slack (tension reached zero) in "
                            f"[{ev.t_lower:.12g}, {ev.t_upper:.12g}] s")
        mid = common.mid_pose(self.model, rep)
        state = common.cable_state_msg(rep, self.model, mid)
        self._publish_state(state)
        self._check_alarms(rep)
        if mid is not None:
            self._last_pose = mid
            if rep.sequence % self.pose_every == 0:
                pose = self._pose
                pose.header.stamp = common.stamp(rep.t_end)
                pose.pose = state.pose
                self.pose_pub.publish(pose)
                self._count(common.TOPIC_POSE)
        if rep.sequence % self.markers_every == 0 and self._last_pose is not None:
            self.marker_pub.publish(self.markers(rep, *self._last_pose, certified=mid is not None))
            self._count(common.TOPIC_MARKERS)

    def _check_alarms(self, rep: SegmentReport) -> None:
        n_taut = len(rep.taut) if rep.taut is not None else None
        before = len(self._last_taut) if self._last_taut is not None else None
        if n_taut is not None and n_taut < 6 and (before is None or before >= 6):
            self._alarm(SlackAlarm.CONTROL_LOST, SlackAlarm.ERROR, rep.t_end, common.one_based(rep.taut),
                        f"only {n_taut} cables taut (configuration {common.label(rep.taut, self.n_cables)}): "
                        "the pose is not fully controlled")
        self._last_taut = rep.taut
        self._status_changed(rep.status, rep)

    def _status_changed(self, status: int, rep: SegmentReport | None = None) -> None:
        previous, self._last_status = self._last_status, int(status)
        if rep is None or int(status) == previous:
            return
        if status == Status.FEASIBLE:
            if previous is not None:
                self._alarm(SlackAlarm.VERDICT_UNCERTAIN, SlackAlarm.INFO, rep.t_start, common.one_based(rep.taut),
                            f"certified again: configuration {common.label(rep.taut, self.n_cables)}")
            return
        if status == Status.NEAR_TAUT:  # a definite certified verdict (at rest): information only
            self._alarm(SlackAlarm.VERDICT_UNCERTAIN, SlackAlarm.INFO, rep.t_start, common.one_based(rep.taut),
                        f"segment {rep.sequence}: NEAR_TAUT: configuration {common.label(rep.taut, self.n_cables)} "
                        f"pose and tensions certified; {rep.reason}")
            return
        severity = SlackAlarm.WARN if status == Status.UNCERTAIN else SlackAlarm.ERROR
        what = "configuration lost" if rep.taut is None else "verdict not certified"
        self._alarm(SlackAlarm.VERDICT_UNCERTAIN, severity, rep.t_start, common.one_based(rep.taut),
                    f"segment {rep.sequence}: {what}: {Status(status).name}: {rep.reason}")

    def _alarm(self, kind: int, severity: int, t: float, cables: list[int], message: str) -> None:
        msg = SlackAlarm()
        msg.header.stamp = common.stamp(t)
        msg.header.frame_id = common.FRAME
        msg.t = float(t)
        msg.cables = cables
        msg.kind = kind
        msg.severity = severity
        msg.message = message
        self.alarm_pub.publish(msg)
        self._count(common.TOPIC_ALARM)

    def _publish_state(self, msg: CableState) -> None:
        self.state_pub.publish(msg)
        self._count(common.TOPIC_CABLE_STATE)

    def _count(self, topic: str) -> None:
        self.counts[topic] = self.counts.get(topic, 0) + 1

    # -- messages ----------------------------------------------------------------------------------
    def _marker_template(self) -> MarkerArray:
        """The MarkerArray published on cable_markers, built once; :meth:`markers` updates it."""
        out = MarkerArray()
        for i in range(self.n_cables):
            m = Marker()
            m.header.frame_id = common.FRAME
            m.ns = "cables"
            m.id = i
            m.type = Marker.LINE_LIST
            m.action = Marker.ADD
            m.pose.orientation.w = 1.0
            m.scale.x = 0.02
            a = self.model.exit_points[i]
            m.points = [Point(x=float(a[0]), y=float(a[1]), z=float(a[2])), Point()]
            out.markers.append(m)
        pts = self.model.attachment_points
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        self._platform_centre = 0.5 * (lo + hi)
        m = Marker()
        m.header.frame_id = common.FRAME
        m.ns = "platform"
        m.id = 0
        m.type = Marker.CUBE
        m.action = Marker.ADD
        m.scale.x, m.scale.y, m.scale.z = (float(max(v, 0.02)) for v in hi - lo)
        out.markers.append(m)
        return out

    def markers(self, rep: SegmentReport, position: np.ndarray, rotation: np.ndarray,
                certified: bool) -> MarkerArray:
        """Cables (exit point -> attachment point; taut green, slack grey, uncertain orange) and
        the platform (box of its attachment points) at the mid pose.

        The same MarkerArray object every call (updated in place: publishing serializes it)."""
        out = self._markers
        stamp = common.stamp(rep.t_end)
        b = attachment_points_world(self.model, position, rotation).tolist()
        taut = set(rep.taut) if rep.taut is not None else set()
        sure = certified and rep.status == Status.FEASIBLE
        cables = out.markers
        for i in range(self.n_cables):
            m = cables[i]
            m.header.stamp = stamp
            m.color = (GREEN if i in taut else GREY) if sure else ORANGE
            p = m.points[1]
            p.x, p.y, p.z = b[i]
        m = cables[self.n_cables]
        m.header.stamp = stamp
        m.pose = common.pose_msg(position + rotation @ self._platform_centre, rotation)
        m.color = PLATFORM if sure else ORANGE
        return out

    def diagnostics(self) -> DiagnosticArray:
        behind = max(0, self.last_received_seq - self.last_sequence)
        queued = self._queue.qsize() + self._batch_left + (1 if self.busy else 0)
        taut = self.tracker.taut
        status = self._last_status
        mean = self.latency_sum / self.processed if self.processed else 0.0
        level = DiagnosticStatus.OK
        message = "certified"
        if status is None:
            message = "waiting for winch_state"
        elif status not in (Status.FEASIBLE, Status.NEAR_TAUT):
            level = DiagnosticStatus.WARN if status == Status.UNCERTAIN else DiagnosticStatus.ERROR
            detail = self.last_fault if status == Status.GAP else "verdict not certified"
            message = f"{Status(status).name}: {detail}"
        elif taut is not None and len(taut) < 6:
            level = DiagnosticStatus.ERROR
            message = "fewer than 6 cables taut"
        elif status == Status.NEAR_TAUT:  # certified pose and tensions (at rest)
            message = "certified, some slack cables within near_taut_tolerance of taut (NEAR_TAUT)"
        if level == DiagnosticStatus.OK and (self.latency_last > self.lag_warning):
            level = DiagnosticStatus.WARN
            message = f"lagging {self.latency_last:.3f} s behind the winch"
        st = DiagnosticStatus(level=level, name="cdpr_monitor: certifier", message=message,
                              hardware_id=self.robot_name)
        values = {
            "configuration": common.label(taut, self.n_cables) if taut else "unknown",
            "status": Status(status).name if status is not None else "NONE",
            "segments_received": self.received,
            "segments_processed": self.processed,
            "last_sequence": self.last_sequence,
            "last_t_end_s": f"{self.last_t_end:.9f}",
            "segments_behind": behind,
            "segments_queued": queued,
            "lag_wall_last_s": f"{self.latency_last:.6f}",
            "lag_wall_mean_s": f"{mean:.6f}",
            "lag_wall_max_s": f"{self.latency_max:.6f}",
            "processing_mean_s": f"{self.processing_sum / self.processed if self.processed else 0.0:.6f}",
            "processing_max_s": f"{self.processing_max:.6f}",
            "configuration_changes": self.events,
            "gaps": self.gaps,
            "faults": self.faults,
            "last_fault": self.last_fault,
        }
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        out = DiagnosticArray()
        out.header.stamp = self.get_clock().now().to_msg()
        out.status = [st]
        return out

    # -- state for callers ---------------------------------------------------------------------------
    @property
    def idle(self) -> bool:
        return self._queue.empty() and not self.busy

    def destroy_node(self) -> None:
        self._stop.set()
        self._queue.put(None)
        self._worker.join(timeout=30.0)
        if self._inbox is not None:
            self._inbox.destroy_node()
        super().destroy_node()


def main(args: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="certifier", description=__doc__.split("\n\n")[0])
    common.add_executor_argument(parser)
    common.add_case_arguments_help(parser)
    opts, ros_args = parser.parse_known_args(list(sys.argv[1:] if args is None else args))
    rclpy.init(args=["certifier", *ros_args])
    try:
        node = Certifier()
        try:
            common.run_node(node, opts.executor)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
