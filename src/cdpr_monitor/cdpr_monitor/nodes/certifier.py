"""certifier: certifies, segment by segment, which cables of the robot are taut.

Subscribes to ``winch_state`` (cdpr_msgs/WinchState, RELIABLE + KEEP_ALL).  The subscription's
callback (executor thread) only moves each message, still serialized, out of DDS into the
certifier's own queue (at most ``max_queue``; what does not fit is reported, never silently
lost); a worker thread takes them in order, checks each against the stream
(:mod:`cdpr_monitor.stream`: validity, plausibility for the robot, sequence, time, length and
velocity continuity, restarts) and runs the configuration tracker of :mod:`cdpr_monitor.tracker`
on those that pass.  Publishes ``cable_state`` (one CableState per received or missing segment),
``configuration_change``, ``withdrawal`` (both RELIABLE + TRANSIENT_LOCAL) and ``slack_alarm``
(RELIABLE + TRANSIENT_LOCAL: one alarm per cable that became slack or taut at a change, with the
change's enclosure), ``platform_pose``, ``cable_markers`` and ``/diagnostics``; the first
publication after start waits (at most ``start_hold``) until the subscriptions the graph shows
are matched.

A segment that fails a stream rule is reported (log, DATA_FAULT alarm, CableState with status
GAP, diagnostics) and nothing is certified across it: the next accepted segment starts with
``tracker.taut = None``, so the tracker re-acquires the configuration (it certifies every 6- and
5-cable configuration at the segment start and accepts it only if exactly one is feasible; until
then the segments get status FAILED).  A segment that does not continue the previous one also
withdraws the verdict published on that one and the changes published with it (a
``cdpr_msgs/Withdrawal`` and a DATA_FAULT ERROR alarm): one of the two is wrong, and the verdict
was published before the next segment could check it (latency).  A stream that stops raises a stall alarm after
``stall_timeout``; a second publisher on ``winch_state`` is named in an alarm and diagnostics.

A run ends with a segment whose ``last_segment`` is true: the certifier reports "run complete"
(log, ``/diagnostics`` at once), raises no stall alarm for the silence that follows, and takes
the next segment as the first of a new run, certified as by a certifier started afresh
(``initial_configuration`` at its segment 0), not as a restart.
"""

from __future__ import annotations

import argparse
import math
import sys
import threading
import time
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rclpy.type_support import check_is_valid_msg_type
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm, WinchState, Withdrawal

from .. import params, runner
from ..certify import Status, certify_configuration
from ..interval import format_time
from ..kinematics import attachment_points_world
from ..records import change_of_event
from ..settings import CERTIFIER
from ..stream import (
    MISSING,
    Decision,
    Fault,
    Plausibility,
    StreamMonitor,
    StreamSettings,
    WithdrawnVerdict,
    apply,
    missing_gaps,
)
from ..tracker import Cause, DeclaredStart, SegmentReport
from ..tracker import ConfigurationChange as Change
from ..winch import WinchSegment
from . import common
from .forecast_alarms import ForecastAlarms
from .parameters import parameters_of

GREEN = ColorRGBA(r=0.1, g=0.8, b=0.1, a=1.0)
GREY = ColorRGBA(r=0.5, g=0.5, b=0.5, a=0.6)
ORANGE = ColorRGBA(r=1.0, g=0.55, b=0.0, a=1.0)
PLATFORM = ColorRGBA(r=0.2, g=0.4, b=0.9, a=0.5)
#: s wall: period of the stall and publisher checks, and the worker's idle wake-up
WATCH_PERIOD = 0.25
UNNAMED_WAITS = 20  # watch periods (5 s) the two-publishers alarm waits for the graph to name a publisher
UNNAMED_PUBLISHER = "(unnamed)"  # a winch_state publisher whose node the graph does not know
#: s wall: the intake thread takes what waits in DDS when the worker has not for this long
INTAKE_PERIOD = 0.02
#: s: the interpreter's thread switch interval in a process with a certifier (Python's default is
#: 5 ms).  The subscription callback needs the GIL for every WinchState while the worker thread
#: certifies: with 5 ms it got it about once per 5 ms, fewer than the 1000 WinchStates/s of a
#: 1 kHz winch, and the messages waited in DDS (measured: end-to-end p50 3 s at 1 kHz).
SWITCH_INTERVAL = 1e-4


#: the case files, then the parameters declared in :data:`cdpr_monitor.settings.CERTIFIER`
PARAMETERS: common.ParameterTable = {
    **common.case_file_parameters("robot", "trajectory", "tracker"),
    **parameters_of(CERTIFIER),
}


def _kernel_dispatchers() -> list[Any]:
    try:
        import numba

        from .. import fastcert
    except ImportError:
        return []
    return [v for v in vars(fastcert).values() if isinstance(v, numba.core.registry.CPUDispatcher)]


def kernel_cached() -> bool | None:
    """Whether numba's on-disk cache holds an up-to-date compiled kernel entry point (its index
    exists and was written for the current fastcert.py); None: no numba, or its cache cannot be
    inspected (numba's private API)."""
    try:
        from .. import fastcert

        return bool(getattr(fastcert._kernel, "_cache")._cache_file._load_index())  # noqa: B009 (private)
    except Exception:
        return None


def warm_kernel(case: Any = None, logger: Any = None) -> tuple[float, int]:
    """Load the compiled certifier kernel, compiling what numba's cache does not hold, by
    certifying the first segment of ``case`` (``None``: the paper case); ``scripts/setup.sh``
    calls it so that the nodes' first start only loads.  Logs (``logger``) before and after;
    returns (wall seconds, functions compiled)."""
    if case is None:
        case = params.load_case()
    cached = kernel_cached()
    if logger is not None and cached is False:
        logger.warning("compiling the certifier kernel (not in numba's cache: first start after a change "
                       "of fastcert.py; scripts/setup.sh compiles it): this takes 1-2 minutes")
    t0 = time.monotonic()
    warm = runner.build(case)
    seg = warm.controller.next_segment()
    warm.tracker.process(seg)
    # the fewer-than-six-cable kernel (II-E, a 5-cable configuration), through the tracker's
    # own call: else the first 5-cable configuration of a live run compiles it (about 15-40 s)
    taut = warm.tracker.taut
    if taut is not None and len(taut) >= 6:
        certify_configuration(warm.model, warm.tracker.data, tuple(sorted(taut))[:5], seg, 0.0, seg.duration,
                              warm.tracker.guess)
    wall = time.monotonic() - t0
    compiled = sum(sum(d.stats.cache_misses.values()) for d in _kernel_dispatchers())
    if logger is not None:
        how = f"compiled ({compiled} functions not in numba's cache)" if compiled else "loaded"
        logger.info(f"certifier kernel {how} in {wall:.1f} s")
    return wall, compiled


class Certifier(Node):
    """Certified cable-configuration monitor of a stream of winch segments."""

    def __init__(self, **kwargs: object) -> None:
        shared = kwargs.pop("shared_parameters", ())
        super().__init__("certifier", **kwargs)  # type: ignore[arg-type]
        p = common.declare_parameters(self, PARAMETERS, shared)  # type: ignore[arg-type]
        case = common.load_case(p["case_file"], p["robot_file"], "", p["trajectory_file"], p["tracker_file"])
        setup = runner.build(case)
        self.case = case
        self.model = setup.model
        self.tracker = setup.tracker
        self.n_cables = self.model.n_cables
        self.initial_configuration = str(p["initial_configuration"]).strip()
        self._set_initial_configuration()
        # load (or compile) the certifier kernel now, not on the first live segment
        warm_kernel(case, self.get_logger())
        self.robot_name = case.robot.name
        self.stream = StreamMonitor(self.n_cables, Plausibility.of_robot(case.robot), StreamSettings(
            time_tolerance=float(p["time_tolerance"]), length_tolerance=float(p["length_tolerance"]),
            velocity_tolerance=float(p["velocity_tolerance"])))
        self.stall_timeout = float(p["stall_timeout"])
        self.max_queue = int(p["max_queue"])
        self.thread_priority = int(p["thread_priority"])
        self.worker_scheduling = "not started"  # set by the worker thread (common.real_time_priority)
        # distinct per robot: two robots of one type differ by their namespace
        self.hardware_id = f"{self.robot_name}@{self.get_namespace()}"
        self.lag_warning = float(p["lag_warning"])
        self.markers_every = int(p["markers_every"])
        self.pose_every = int(p["pose_every"])
        self.max_gap_states = int(p["max_gap_states"])
        self.add_post_set_parameters_callback(self._apply_parameters)

        qos = common.stream_qos()
        # TRANSIENT_LOCAL: a reader that the graph showed only after the first publications (a
        # listener running across a restart, discovered late) still gets them, up to the depth
        self.state_pub = self.create_publisher(CableState, common.TOPIC_CABLE_STATE,
                                               common.latched_qos(common.STREAM_DEPTH))
        self.change_pub = self.create_publisher(
            ConfigurationChange, common.TOPIC_CHANGE, common.latched_qos(int(p["change_history"]))
        )
        self.alarm_pub = self.create_publisher(
            SlackAlarm, common.TOPIC_ALARM, common.latched_qos(int(p["alarm_history"])))
        self.start_hold = float(p["start_hold"])
        self.withdrawal_pub = self.create_publisher(
            Withdrawal, common.TOPIC_WITHDRAWAL, common.latched_qos(int(p["change_history"])))
        self.pose_pub = self.create_publisher(PoseStamped, common.TOPIC_POSE, qos)
        self.marker_pub = self.create_publisher(MarkerArray, common.TOPIC_MARKERS, qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, common.TOPIC_DIAGNOSTICS, qos)
        self._states = common.CableStateBuilder(self.model)
        self._markers = self._marker_template()

        # intake (see _drain): a subscription that no executor sees, taken by the worker thread
        # between segments and by the intake thread when the worker is busy; items of _pending:
        # (serialized WinchState, DDS reception time.time(), the run of arrivals dropped just before
        # it or None); a run is [first sequence, last sequence, count]
        check_is_valid_msg_type(WinchState)  # loads its type support
        with self.handle:
            self._winch_handle = _rclpy.Subscription(
                self.handle, WinchState, common.TOPIC_WINCH_STATE, common.input_qos().get_c_qos_profile())
        self.winch_topic = self._winch_handle.get_topic_name()
        self._pending: deque[tuple[bytes, float, list[int] | None]] = deque()
        self._take_lock = threading.Lock()  # one taker at a time: arrival order is kept
        self._lock = threading.Lock()  # publication counts (two threads)
        self._dropped = 0  # arrivals refused because _pending held max_queue
        self._drop_run: list[int] | None = None  # the current run of dropped arrivals
        self._last_rx = 0.0  # time.monotonic() of the last arrival
        self._last_drain = time.monotonic()
        self._stop = threading.Event()
        self.diag_timer = common.wall_timer(self, float(p["diagnostics_period"]), self._on_diagnostics_timer)
        self.watch_timer = common.wall_timer(self, WATCH_PERIOD, self._on_watch_timer)

        # state of the stream (worker thread only; the rules are in cdpr_monitor.stream)
        self._last_status: int | None = None
        self._last_taut: tuple[int, ...] | None = self.tracker.taut
        self._declared_reported = False  # the check of the declared start was logged and alarmed
        self.declared_faults = 0  # 1 once a declared start was refused (an ERROR fault)
        self._last_pose: common.MidPose | None = None
        self._last_report: SegmentReport | None = None  # of the last segment given to the tracker
        # figures (read by the diagnostics timer)
        self.counts: dict[str, int] = {}
        self.received = 0
        self.processed = 0  # segments the worker finished with (certified, GAP or ignored)
        self.certified = 0  # of which given to the tracker
        self.gap_states = 0  # GAP CableStates published
        self.internal_errors = 0
        self.drop_reports = 0
        self.last_sequence = -1
        self.last_t_end = 0.0
        self.events = 0
        self.verdicts_withdrawn = 0
        self.changes_withdrawn = 0
        self.busy = False
        self._current_rx = 0.0  # time.time() of the reception of the segment in work
        self.last_fault = ""
        self.stalled = False
        # end of run (worker thread): the sequence and end time of the last segment of the run
        # that ended (its last_segment), None while a run goes on or before the first
        self.run_complete: tuple[int, float] | None = None
        self.runs_complete = 0
        self.winch_publishers: list[str] = []  # nodes publishing winch_state, when more than one
        self._unnamed_waits = 0  # watch periods waited for the graph to name a publisher
        self.latency_last = 0.0  # s wall: reception to publication of the segment's CableState
        self.latency_max = 0.0
        self.latency_sum = 0.0
        self.processing_max = 0.0
        self.processing_sum = 0.0
        if sys.getswitchinterval() > SWITCH_INTERVAL:
            sys.setswitchinterval(SWITCH_INTERVAL)  # process-wide (see SWITCH_INTERVAL)
        self._worker = threading.Thread(target=self._work, name="certifier-worker", daemon=True)
        self._intake = threading.Thread(target=self._intake_loop, name="certifier-intake", daemon=True)
        self._worker.start()
        self._intake.start()
        label = (f"{common.label(self.tracker.taut, self.n_cables)} declared (to be certified at the first "
                 "segment)") if self.tracker.taut else "to acquire"
        self.get_logger().info(f"robot {self.robot_name} ({self.n_cables} cables), initial configuration {label}")
        # FORECAST alarms of the plans' forecasts (heard in the executor thread, not the worker's)
        self.forecast_alarms = ForecastAlarms(self, self._publish_forecast_alarm,
                                              lambda: self.last_t_end if self.processed else None)
        # last: kernel loaded, subscription up (winch_sim waits for this: common.ReadyAnnouncer)
        self.ready = common.ReadyAnnouncer(self, common.ROLE_CERTIFIER, {"winch_state": self._winch_handle})

    def _set_initial_configuration(self) -> None:
        """The tracker's configuration at segment 0 (parameter ``initial_configuration``)."""
        initial = self.initial_configuration
        if initial == "acquire":
            self.tracker.taut = None
        elif initial:
            try:
                self.tracker.taut = params.parse_configuration(initial, self.n_cables)
            except params.ParamsError as err:
                raise common.ParameterError(f"parameter 'initial_configuration': {err}") from None

    # -- parameters -------------------------------------------------------------------------
    def _apply_parameters(self, changed: list[Parameter]) -> None:
        """Apply the live parameters once set (their ranges were checked by rclpy)."""
        for q in changed:
            if q.name == "lag_warning":
                self.lag_warning = float(q.value)
            elif q.name == "markers_every":
                self.markers_every = int(q.value)
            elif q.name == "pose_every":
                self.pose_every = int(q.value)

    # -- callbacks ------------------------------------------------------------------------------
    def _drain(self) -> int:
        """Take every WinchState waiting in DDS into ``_pending`` (any thread; returns how many).

        DDS keeps at most 5000 samples per reader whatever the QoS (Fast DDS's default
        resource limits, measured) and loses the rest silently: nothing may wait there.  Beyond
        ``max_queue`` waiting here, arrivals are dropped and reported (:meth:`_report_dropped`)."""
        with self._take_lock:
            n = 0
            pending = self._pending
            limit = self.max_queue
            with self._winch_handle:
                take = self._winch_handle.take_message
                while (got := take(WinchState, True)) is not None:
                    data, info = got
                    n += 1
                    if len(pending) >= limit:
                        seq = common.header_sequence(data)
                        run = self._drop_run
                        if run is None:
                            self._drop_run = [seq, seq, 1]
                        else:
                            run[1] = seq
                            run[2] += 1
                        self._dropped += 1
                        continue
                    before, self._drop_run = self._drop_run, None
                    pending.append((data, 1e-9 * info["received_timestamp"], before))
            self.received += n
            self._last_drain = time.monotonic()
            if n:
                self._last_rx = self._last_drain
            return n

    def _intake_loop(self) -> None:
        """While the worker is busy on a long segment, take what arrives every INTAKE_PERIOD."""
        while not self._stop.wait(INTAKE_PERIOD):
            if time.monotonic() - self._last_drain >= INTAKE_PERIOD:
                try:
                    self._drain()
                except Exception as err:  # destroyed / shut down
                    if self._stop.is_set() or not self.context.ok():
                        return
                    self.get_logger().error(f"taking winch_state failed: {err!r}")

    def _on_diagnostics_timer(self) -> None:
        try:
            self._drain()  # so that segments_behind also counts what was still in DDS
        except Exception as err:
            self.get_logger().debug(f"taking winch_state failed: {err!r}")
        self.diag_pub.publish(self.diagnostics())
        self._count(common.TOPIC_DIAGNOSTICS)

    def _on_watch_timer(self) -> None:
        """Stall alarm and publishers of winch_state (executor thread)."""
        if (self.stall_timeout > 0.0 and not self.stalled and self.received
                and time.monotonic() - self._last_rx > self.stall_timeout and not self._run_ends_here()):
            self.stalled = True
            self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.WARN, self.last_t_end, [],
                        f"stream stalled: no winch_state for {time.monotonic() - self._last_rx:.3g} s "
                        f"(stall_timeout {self.stall_timeout:g} s; last segment {self.last_sequence})")
        elif self.stalled and time.monotonic() - self._last_rx <= self.stall_timeout:
            self.stalled = False
            self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.INFO, self.last_t_end, [], "winch_state resumed")
        n = self.count_publishers(self.winch_topic)
        if n > 1 and len(self.winch_publishers) != n:
            infos = self.get_publishers_info_by_topic(self.winch_topic)
            known = sorted(name for i in infos if (name := common.endpoint_node_name(i)))
            unnamed = len(infos) - len(known)
            if unnamed and self._unnamed_waits < UNNAMED_WAITS:  # discovery names them soon, as a rule
                self._unnamed_waits += 1
                return
            self._unnamed_waits = 0
            self.winch_publishers = known + [UNNAMED_PUBLISHER] * unnamed
            listing = ", ".join(known) + (f"{' and ' if known else ''}{unnamed} of a node the graph does not "
                                          "know (not a ROS node, or not discovered yet)" if unnamed else "")
            self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR, self.last_t_end, [],
                        f"{n} publishers on {self.winch_topic}: {listing}: "
                        "one stream per certifier (interleaved segments are not certified across)")
        elif n <= 1 and self.winch_publishers:
            self.winch_publishers = []

    def _run_ends_here(self) -> bool:
        """Whether the stream's silence is the end of a run: its last segment (``last_segment``)
        was certified, or is the last one still waiting in the queue (a certifier behind)."""
        if self.run_complete is not None:
            return True
        try:
            data = self._pending[-1][0]
        except IndexError:
            return False
        got = common.winch_state_from_cdr(data)
        return got is not None and got[1]

    # -- worker -----------------------------------------------------------------------------------
    def _work(self) -> None:
        """Take from DDS, certify in order; when nothing waits, block in rcl_wait (GIL released)."""
        pending = self._pending
        context = self.context.handle
        assert context is not None
        self.worker_scheduling = common.real_time_priority(self.thread_priority)
        if self.thread_priority and not self.worker_scheduling.startswith("SCHED_FIFO"):
            self.get_logger().warning(f"worker thread: {self.worker_scheduling}")  # refused: say why
        else:
            self.get_logger().info(f"worker thread: {self.worker_scheduling}")
        wait_set = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, context)
        held = False
        while not self._stop.is_set():
            try:
                self._drain()
                if not pending:
                    with self._winch_handle, context:
                        wait_set.clear_entities()
                        wait_set.add_subscription(self._winch_handle)
                        wait_set.wait(int(WATCH_PERIOD * 1e9))
                    if not pending and not self._drain() and self._drop_run is not None:
                        # dropped, and nothing arrived after them: checked again under the lock, as
                        # the intake thread may have taken an arrival meanwhile (it carries the run)
                        # and dropped more after it (a run that must not be reported before it)
                        run = None
                        with self._take_lock:
                            if not pending:
                                run, self._drop_run = self._drop_run, None
                        if run is not None:
                            self._report_dropped(run, last=True)
                    continue
            except Exception as err:  # destroyed / shut down
                if self._stop.is_set() or not self.context.ok():
                    return
                self.get_logger().error(f"taking winch_state failed: {err!r}")
                self._stop.wait(WATCH_PERIOD)
                continue
            if not held:
                held = True
                self._hold_first_burst()
            data, t_rx, before = pending.popleft()
            self.busy = True
            self._current_rx = t_rx
            seg = None
            last = False
            try:
                got = common.winch_state_from_cdr(data)  # or, where it does not apply, through rclpy:
                if got is None:
                    msg = deserialize_message(data, WinchState)
                    got = common.segment_from_msg(msg), bool(msg.last_segment)
                seg, last = got
                if before is not None:
                    self._report_dropped(before, last=False)
                if self.run_complete is not None:
                    self._new_run(seg)
                self._handle(seg, t_rx)
            except Exception as err:  # never let the worker die: report and go on
                try:
                    self._internal_error(seg, data, err)
                except Exception as again:
                    self.get_logger().error(f"internal error while reporting {err!r}: {again!r}")
            finally:
                self.processed += 1
                self.busy = False
            if last and seg is not None:  # once counted as processed (the diagnostics published now)
                try:
                    self._end_of_run(seg)
                except Exception as err:
                    self.get_logger().error(f"internal error at the end of the run: {err!r}")

    def _hold_first_burst(self) -> None:
        """Before the first publication after start (worker thread): wait, at most ``start_hold``
        wall s, until each output publisher is matched with every subscription the ROS graph shows
        on its topic, so that subscribers already running (e.g. when this certifier restarts)
        receive the first CableStates and alarms; arrivals queue meanwhile (nothing is lost)."""
        if self.start_hold <= 0.0:
            return
        pubs = (self.state_pub, self.alarm_pub, self.change_pub, self.withdrawal_pub)
        t_end = time.monotonic() + self.start_hold
        while True:
            short = [(pub.topic_name, pub.get_subscription_count(), self.count_subscribers(pub.topic_name))
                     for pub in pubs]
            short = [x for x in short if x[1] < x[2]]
            if not short or self._stop.is_set():
                return
            if time.monotonic() >= t_end:
                self.get_logger().warning(
                    "first publication after start: " + "; ".join(
                        f"{topic} matched with {m} of its {n} subscriptions" for topic, m, n in short)
                    + f" after start_hold = {self.start_hold:g} s (incompatible QoS?): publishing anyway")
                return
            self._stop.wait(0.01)

    def _handle(self, seg: WinchSegment, t_rx: float) -> None:
        """Check one segment against the stream (:class:`StreamMonitor`), then apply the decision
        (:func:`cdpr_monitor.stream.apply`, as ``--recertify`` does): publish the withdrawal, the
        GAP states and the report; ``t_rx``: its reception, ``time.time()`` s."""
        seq = seg.sequence
        d = self.stream.accept(seg)
        for f in d.faults:
            self._report(f)
        t0 = time.monotonic()
        out = apply(d, seg, self.tracker, self._last_report, self.max_gap_states)
        t1 = time.monotonic()
        self._last_report = out.last
        if out.withdrawn is not None:
            self._withdraw(out.withdrawn)
        for g in out.gaps:
            self._publish_gap(g.sequence, g.t_start, g.t_end, g.reason)
        if out.gaps:
            self._status_changed(Status.GAP)
        rep = out.report
        if rep is None:
            return
        if out.error is not None:
            self.get_logger().error(f"tracker failed on segment {seq}: {out.error!r}")
        if not self._declared_reported and self.tracker.declared_start is not None:
            self._declared_reported = True
            self._declared_start(self.tracker.declared_start)
        self._publish_report(rep)
        t_pub = time.time()
        self.certified += 1
        self.last_sequence = seq
        self.last_t_end = seg.end
        self.latency_last = max(0.0, t_pub - t_rx)
        self.latency_max = max(self.latency_max, self.latency_last)
        self.latency_sum += self.latency_last
        self.processing_max = max(self.processing_max, t1 - t0)
        self.processing_sum += t1 - t0

    def _withdraw(self, w: WithdrawnVerdict) -> None:
        """Withdraw the verdict published on segment ``w.sequence`` and the changes published with
        it (segment ``w.revealed_by`` does not continue it): a Withdrawal and a DATA_FAULT ERROR."""
        rep, sequence, revealed_by, why = w.report, w.sequence, w.revealed_by, w.reason
        n = self.n_cables
        msg = common.withdrawal_msg(rep, sequence, revealed_by, why, n)
        self.withdrawal_pub.publish(msg)
        self._count(common.TOPIC_WITHDRAWAL)
        self.verdicts_withdrawn += 1
        self.changes_withdrawn += len(msg.changes)
        what = f"segment {sequence}'s verdict"
        t = float(rep.t_start) if rep is not None and math.isfinite(rep.t_start) else self.last_t_end
        if rep is not None:
            what += f" ({Status(rep.status).name} {common.label(rep.taut, n) if rep.taut else 'no configuration'})"
            if msg.changes:
                what += " and its " + "; ".join(
                    f"{'certified ' if c.certified else ''}change {c.configuration_before or '?'} -> "
                    f"{c.configuration_after or '?'} in [{format_time(c.t_lower)}, {format_time(c.t_upper)}] s"
                    for c in msg.changes)
        text = f"{what} withdrawn: segment {revealed_by} does not continue its data ({why})"
        self.get_logger().error(text)
        self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR, t, [], text)

    def _end_of_run(self, seg: WinchSegment) -> None:
        """The run's last segment (``last_segment``) is finished with: report the run complete
        (log, /diagnostics now), no stall alarm for the silence that follows; the next segment
        starts a new run (:meth:`_new_run`)."""
        self.run_complete = (int(seg.sequence), float(seg.end) if math.isfinite(seg.end) else 0.0)
        self.runs_complete += 1
        self.stream.end_run()
        mon = self.stream
        self.get_logger().info(
            f"run complete: last segment {seg.sequence} (t = {self.run_complete[1]:.6g} s); "
            f"{self.certified} segments certified, {self.gap_states} GAP states, {mon.missing} missing, "
            f"{mon.rejected} rejected since the start; ready for the next run")
        self.diag_pub.publish(self.diagnostics())
        self._count(common.TOPIC_DIAGNOSTICS)

    def _new_run(self, seg: WinchSegment) -> None:
        """The first segment after a complete run: a new run, certified as by a certifier
        started afresh (the case's tracker at segment 0, ``initial_configuration``)."""
        self.run_complete = None
        self.tracker = runner.build(self.case).tracker
        self._set_initial_configuration()
        self._declared_reported = False
        self._last_taut = self.tracker.taut
        self._last_status = None
        self._last_pose = None
        self.get_logger().info(f"a new run starts at segment {seg.sequence} (t = {seg.start:.6g} s)")

    def _declared_start(self, d: DeclaredStart) -> None:
        """The declared start's check, before anything of its segment is published: proved
        (log), not decided (log WARN, VERDICT_UNCERTAIN alarm WARN), or refused (log ERROR,
        DATA_FAULT alarm ERROR naming the cables, last_fault)."""
        if d.proved:
            self.get_logger().info(d.reason)
            return
        if not d.refused:
            self.get_logger().warning(d.reason)
            self._alarm(SlackAlarm.VERDICT_UNCERTAIN, SlackAlarm.WARN, d.t, common.one_based(d.taut), d.reason)
            return
        self.get_logger().error(d.reason)
        self.last_fault = d.reason
        self.declared_faults += 1
        self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR, d.t, common.one_based(d.cables), d.reason)

    def _report(self, f: Fault) -> None:
        """Log and alarm one stream fault (DATA_FAULT: ERROR, or WARN for restarts / late starts)."""
        if f.error:
            self.get_logger().error(f.message)
            self.last_fault = f.message
        else:
            self.get_logger().warning(f.message)
        self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR if f.error else SlackAlarm.WARN, f.t, [], f.message)

    def _missing(self, d: Decision) -> None:
        """GAP states for the segments that never arrived (at most max_gap_states)."""
        for g in missing_gaps(d, self.max_gap_states):
            self._publish_gap(g.sequence, g.t_start, g.t_end, g.reason)
        self._status_changed(Status.GAP)

    def _report_dropped(self, run: list[int], last: bool) -> None:
        """A run of arrivals the callback refused (queue full): DATA_FAULT now; their GAP states
        come from the sequence jump at the segment that follows them, or here if none followed
        (``last``)."""
        first, end, n = run
        why = (f"{n} segment(s) {first}..{end} dropped: the certifier's queue held max_queue = "
               f"{self.max_queue} segments (the certifier is too slow for this stream)")
        self.drop_reports += 1
        self._report(Fault(MISSING, end, self.last_t_end, why, True))
        if last:
            d = self.stream.skip(first, end + 1)
            if d.missing is not None:
                self._missing(d)

    def _internal_error(self, seg: WinchSegment | None, data: bytes, err: Exception) -> None:
        """A segment that could not be handled (e.g. not deserializable): a GAP, re-acquire."""
        self.internal_errors += 1
        try:
            seq = int(seg.sequence) if seg is not None else common.header_sequence(data)
        except Exception:
            seq = -1
        why = f"segment {seq}: internal error: {err!r}"
        self.get_logger().error(why)
        self.last_fault = why
        self.stream.break_continuity(seq if seg is None else None)
        self.tracker.taut = None
        t = float(seg.start) if seg is not None and math.isfinite(seg.start) else 0.0
        self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR, t, [], why)
        if seq >= 0:
            self._publish_gap(seq, t, t, why)
        self._status_changed(Status.GAP)

    def _publish_gap(self, seq: int, t_start: float, t_end: float, why: str) -> None:
        self._publish_state(common.gap_state_msg(seq, t_start, t_end, why))
        self.gap_states += 1

    @property
    def faults(self) -> int:
        """Faults of severity ERROR so far (stream faults, drops, internal errors, a refused
        declared start)."""
        return self.stream.faults + self.drop_reports + self.internal_errors + self.declared_faults

    @property
    def gaps(self) -> int:
        """Stretches of the stream across which nothing was certified."""
        return self.stream.gaps + self.internal_errors

    # -- publication -------------------------------------------------------------------------------
    def _publish_report(self, rep: SegmentReport) -> None:
        n = self.n_cables
        for ev in rep.events:
            self.change_pub.publish(common.change_msg(ev, n))
            self._count(common.TOPIC_CHANGE)
            self.events += 1
            self.get_logger().info(
                f"configuration change in [{format_time(ev.t_lower)}, {format_time(ev.t_upper)}] s: "
                f"{common.label(ev.before, n)} -> {common.label(ev.after, n) or '?'}"
            )
            if ev.cause == Cause.QUASI_STATIC_END:
                self._alarm(SlackAlarm.QUASI_STATIC_LOST, SlackAlarm.ERROR, ev.t_lower, common.one_based(ev.before),
                            f"the platform leaves the quasi-static regime in [{format_time(ev.t_lower)}, "
                            f"{format_time(ev.t_upper)}] s: {ev.reason}", (ev.t_lower, ev.t_upper, ev.certified))
            self._cable_alarms(ev)
        data, mid = self._states.serialize(rep)  # published as bytes (see common, "CDR out")
        self._publish_state(data)
        self._check_alarms(rep)
        if mid is not None:
            self._last_pose = mid
            if rep.sequence % self.pose_every == 0:
                self.pose_pub.publish(common.pose_stamped_cdr(rep.t_end, mid))
                self._count(common.TOPIC_POSE)
        if rep.sequence % self.markers_every == 0 and self._last_pose is not None:
            last = self._last_pose
            self.marker_pub.publish(self.markers(rep, np.array(last.position), last.rotation_matrix(),
                                                 certified=mid is not None))
            self._count(common.TOPIC_MARKERS)

    def _cable_alarms(self, ev: Change) -> None:
        """One CABLE_BECAME_SLACK alarm per cable that left the taut set at the change ``ev`` (WARN;
        ERROR when fewer than 6 stay taut or no quasi-static configuration follows) and one
        CABLE_BECAME_TAUT (INFO) per cable that joined it, each with the change's enclosure and
        certified flag (the cables of :func:`cdpr_monitor.records.change_of_event`)."""
        f = change_of_event(ev, self.n_cables)
        when = (f.t_lower, f.t_upper, f.certified)
        span = (f"in [{format_time(f.t_lower)}, {format_time(f.t_upper)}] s "
                f"({'certified' if f.certified else 'NOT certified'})")
        change = f"{f.before} -> {f.after or '?'}, cause {ev.cause.name} of cable {f.cable or '?'}"
        stay = len(f.taut_after) if f.after else len(f.taut_before) - len(f.became_slack)
        for c in f.became_slack:
            severity = SlackAlarm.ERROR if stay < 6 or ev.cause == Cause.QUASI_STATIC_END else SlackAlarm.WARN
            left = (f"{stay} cables stay taut" if f.after else
                    "no quasi-static configuration follows" if ev.cause == Cause.QUASI_STATIC_END
                    else "successor not established")
            self._alarm(SlackAlarm.CABLE_BECAME_SLACK, severity, f.t_lower, [c],
                        f"cable {c} became slack {span}: {change}; {left}", when)
        for c in f.became_taut:
            self._alarm(SlackAlarm.CABLE_BECAME_TAUT, SlackAlarm.INFO, f.t_lower, [c],
                        f"cable {c} became taut {span}: {change}", when)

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

    def _alarm(self, kind: int, severity: int, t: float, cables: list[int], message: str,
               change: tuple[float, float, bool] | None = None) -> None:
        """Publish a SlackAlarm; ``change``: the (t_lower, t_upper, certified) of the configuration
        change it is raised for (else t, t, False)."""
        msg = SlackAlarm()
        msg.header.stamp = common.stamp(t)
        msg.header.frame_id = common.FRAME
        msg.t = float(t)
        msg.t_lower, msg.t_upper, msg.certified = change if change is not None else (float(t), float(t), False)
        msg.cables = cables
        msg.kind = kind
        msg.severity = severity
        msg.message = message
        self.alarm_pub.publish(msg)
        self._count(common.TOPIC_ALARM)

    def _publish_forecast_alarm(self, msg: SlackAlarm) -> None:
        self.alarm_pub.publish(msg)
        self._count(common.TOPIC_ALARM)

    def _publish_state(self, msg: CableState | bytes) -> None:
        self.state_pub.publish(msg)
        self._count(common.TOPIC_CABLE_STATE)

    def _count(self, topic: str) -> None:
        with self._lock:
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

    def lag_now(self) -> float:
        """Wall s since the reception of the oldest segment not yet finished (0 when caught up)."""
        if self.segments_behind() == 0:
            return 0.0
        return max(0.0, time.time() - self._current_rx) if self.busy else self.latency_last

    @property
    def segments_dropped(self) -> int:
        """WinchStates refused because the queue held max_queue (reported)."""
        return self._dropped

    def segments_behind(self) -> int:
        """Received WinchStates not yet finished: in the certifier's queue plus the one in work."""
        return max(0, self.received - self.processed - self._dropped)

    def diagnostics(self) -> DiagnosticArray:
        """The ``/diagnostics`` message of now: level, configuration, lag, counters."""
        behind = self.segments_behind()
        lag = self.lag_now()
        taut = self.tracker.taut
        status = self._last_status
        mon = self.stream
        mean = self.latency_sum / self.certified if self.certified else 0.0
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
        if self.run_complete is not None and status is not None:  # the end of a run, not a stall
            message = (f"run complete (last segment {self.run_complete[0]}), ready for the next run"
                       + ("" if message == "certified" else f"; {message}"))
        if len(self.winch_publishers) > 1:
            level = DiagnosticStatus.ERROR
            names = ", ".join(self.winch_publishers)
            message = f"{len(self.winch_publishers)} publishers on winch_state: {names}; " + message
        elif mon.interleaved and level < DiagnosticStatus.ERROR:
            level = DiagnosticStatus.ERROR
            message = "interleaved winch_state stream (several publishers?); " + message
        if self.stalled and level < DiagnosticStatus.ERROR:
            level = DiagnosticStatus.WARN
            message = (f"stalled: no winch_state for {time.monotonic() - self._last_rx:.1f} s "
                       f"(last segment {self.last_sequence}); " + message)
        if level == DiagnosticStatus.OK and lag > self.lag_warning:
            level = DiagnosticStatus.WARN
            message = f"lagging {lag:.3f} s behind the winch ({behind} segments waiting)"
        st = DiagnosticStatus(level=level, name=f"{self.get_fully_qualified_name()}: certification",
                              message=message, hardware_id=self.hardware_id)
        declared = self.tracker.declared_start
        if self.tracker.start_pending:
            said = f"{common.label(taut, self.n_cables)} declared, not yet certified"
            taut = None  # nothing in its name before it is certified
        else:
            said = declared.reason if declared is not None else "none declared"
        bound = self.tracker.work_bound_last
        values = {
            "configuration": common.label(taut, self.n_cables) if taut else "unknown",
            "declared_start": said,
            "status": Status(status).name if status is not None else "NONE",
            "segments_received": self.received,
            "segments_processed": self.processed,
            "segments_certified": self.certified,
            "segments_gap_states": self.gap_states,
            "segments_missing": mon.missing,
            "segments_rejected": mon.rejected,
            "segments_duplicate": mon.duplicates,
            "segments_dropped": self._dropped,
            "last_sequence": self.last_sequence,
            "last_t_end_s": f"{self.last_t_end:.9f}",
            "segments_behind": behind,
            "segments_queued": len(self._pending),
            "lag_wall_now_s": f"{lag:.6f}",
            "lag_wall_last_s": f"{self.latency_last:.6f}",
            "lag_wall_mean_s": f"{mean:.6f}",
            "lag_wall_max_s": f"{self.latency_max:.6f}",
            "processing_mean_s": f"{self.processing_sum / self.certified if self.certified else 0.0:.6f}",
            "processing_max_s": f"{self.processing_max:.6f}",
            "configuration_changes": self.events,
            "verdicts_withdrawn": self.verdicts_withdrawn,
            "changes_withdrawn": self.changes_withdrawn,
            "gaps": self.gaps,
            "faults": self.faults,
            "restarts": mon.restarts,
            "runs": mon.runs,
            "stalled": self.stalled,
            "run_complete": self.run_complete is not None,
            "runs_complete": self.runs_complete,
            "winch_state_publishers": max(len(self.winch_publishers), self.count_publishers(self.winch_topic)),
            "interleaved": mon.interleaved,
            "last_fault": self.last_fault,
            "worker_scheduling": self.worker_scheduling,
            "work_bound_segments": self.tracker.work_bound_segments,
            "work_bound_last_sequence": bound[0] if bound is not None else -1,
            "work_bound_last_t_end_s": f"{bound[1]:.9f}" if bound is not None else "",
        }
        with self._lock:
            values.update((f"published_{t.lstrip('/')}", n) for t, n in self.counts.items())
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        return common.diagnostic_array(self, st)

    # -- state for callers ---------------------------------------------------------------------------
    @property
    def idle(self) -> bool:
        """Every received WinchState finished with (certified, GAP or ignored, or dropped)."""
        return self.segments_behind() == 0

    def destroy_node(self) -> None:
        """Stop the worker and intake threads (the queue is left), then destroy the node."""
        self._stop.set()
        self._worker.join(timeout=30.0)
        self._intake.join(timeout=5.0)
        self._winch_handle.destroy_when_not_in_use()
        super().destroy_node()


def main(args: Sequence[str] | None = None) -> int:
    """``ros2 run cdpr_monitor certifier``; returns the exit code (2 for a bad parameter or file)."""
    parser = argparse.ArgumentParser(prog="certifier", description=__doc__.split("\n\n")[0])
    common.add_executor_argument(parser)
    common.add_case_arguments_help(parser)
    opts, ros_args = parser.parse_known_args(list(sys.argv[1:] if args is None else args))
    return common.run_main("certifier", ros_args, Certifier, opts.executor)


if __name__ == "__main__":
    sys.exit(main())
