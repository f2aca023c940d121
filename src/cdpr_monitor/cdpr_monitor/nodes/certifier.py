"""certifier: certifies, segment by segment, which cables of the robot are taut.

A managed (lifecycle) node (``rclpy.lifecycle``; configure = case and kernel, activate = worker
thread and ready, see :class:`Certifier`), active at once by default (``autostart``).

Subscribes to ``winch_state`` (cdpr_msgs/WinchState, RELIABLE + KEEP_ALL) raw, on a hidden node of
its own that the worker thread spins with an executor of its own: the callback
(:class:`~.intake.Intake`) only moves each message, still serialized, out of DDS into the
certifier's queue (at most ``max_queue``; what does not fit, or arrives while the node is not
active, is reported, never silently lost), and the worker takes them in order, so that a WinchState
wakes one thread, not an executor thread that then wakes the worker (that hand-over cost the
certifier about 40-60 us of CPU per message: ``scripts/bench_subscriber.py``, ways ``handoff`` and
``worker``). While no worker runs (not active) the node's watch timer takes the arrivals (counted as
refused). The worker checks each against the stream (:mod:`cdpr_monitor.stream`: validity,
plausibility for the robot, sequence, time, length and velocity continuity, restarts) and runs the
configuration tracker of :mod:`cdpr_monitor.tracker` on those that pass. Publishes ``cable_state``
(one CableState per received or missing segment), ``configuration_change``, ``withdrawal`` (both
RELIABLE + TRANSIENT_LOCAL) and ``slack_alarm`` (RELIABLE + TRANSIENT_LOCAL: one alarm per cable
that became slack or taut at a change, with the change's enclosure), ``platform_pose``,
``cable_markers`` and ``/diagnostics``; the first publication after start waits (at most
``start_hold``) until the subscriptions the graph shows are matched.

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
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.executors import ExternalShutdownException
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import MarkerArray

from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm, WinchState, Withdrawal

from .. import fastrun, params, runner
from ..certify import Status, certify_configuration
from ..model import Model
from ..node_params import CertifierParams
from ..params import Case
from ..stream import (
    MISSING,
    Decision,
    Fault,
    Plausibility,
    StreamMonitor,
    StreamSettings,
    apply,
    missing_gaps,
)
from ..tracker import SegmentReport, Tracker
from ..winch import WinchSegment
from . import common
from .alarms import SlackAlarms
from .diagnostics import CertifierDiagnostics
from .forecast_alarms import ForecastAlarms
from .intake import Intake, RefusedRun
from .outcomes import Published, SegmentOutcomes
from .parameters import parameters_of, read_parameters, updated
from .runtime import START_ERRORS, one_line

#: s wall: period of the stall and publisher checks, and the worker's idle wake-up
WATCH_PERIOD = 0.25
#: s wall: while segments wait in the queue, the worker takes what waits in DDS at least this often
#: (the queue's ``max_queue`` check and the reception times happen when a WinchState is taken)
TAKE_PERIOD = 0.002
#: s wall: the idle worker's longest wait for a WinchState (the inbox's executor cannot be woken:
#: a worker told to stop ends within this)
IDLE_WAIT = 0.05
UNNAMED_WAITS = 20  # watch periods (5 s) the two-publishers alarm waits for the graph to name a publisher
UNNAMED_PUBLISHER = "(unnamed)"  # a winch_state publisher whose node the graph does not know
#: s: the interpreter's thread switch interval in a process with a certifier (Python's default is
#: 5 ms).  The subscription callback needs the GIL for every WinchState while the worker thread
#: certifies: with 5 ms it got it about once per 5 ms, fewer than the 1000 WinchStates/s of a
#: 1 kHz winch, and the messages waited in DDS (measured: end-to-end p50 3 s at 1 kHz).
SWITCH_INTERVAL = 1e-4


#: the case files, then the parameters declared in :data:`cdpr_monitor.settings.CERTIFIER`
#: (:class:`~cdpr_monitor.node_params.CertifierParams`)
PARAMETERS: common.ParameterTable = parameters_of(CertifierParams.SETTINGS)


def _kernel_dispatchers() -> list[Any]:
    try:
        import numba

        from .. import fastcert, fastrun
    except ImportError:
        return []
    return [v for mod in (fastcert, fastrun) for v in vars(mod).values()
            if isinstance(v, numba.core.registry.CPUDispatcher)]


def kernel_cached() -> bool | None:
    """Whether numba's on-disk cache holds an up-to-date compiled kernel entry point (its index
    exists and was written for the current fastcert.py); None: no numba, or its cache cannot be
    inspected (numba's private API)."""
    try:
        from .. import fastcert

        return bool(getattr(fastcert._kernel, "_cache")._cache_file._load_index())  # noqa: B009 (private)
    except Exception:
        return None


def warm_kernel(case: Any = None, logger: Any = None, offline: bool = False) -> tuple[float, int]:
    """Load the compiled certifier kernel, compiling what numba's cache does not hold, by
    certifying the first segment of ``case`` (``None``: the paper case); ``scripts/setup.sh``
    calls it so that the nodes' first start only loads.  Logs (``logger``) before and after;
    returns (wall seconds, functions compiled).  ``offline`` also loads the compiled run of
    offline tracking (:func:`cdpr_monitor.fastrun.warm_up`: ``cdpr-monitor track``, ``bench``,
    the forecast; the node does not use it)."""
    if case is None:
        case = params.load_case()
    cached = kernel_cached()
    if logger is not None and cached is False:
        logger.warning("compiling the certifier kernel (not in numba's cache: first start after a change "
                       "of fastcert.py; scripts/setup.sh compiles it): this takes 1-2 minutes")
    t0 = time.monotonic()
    warm = runner.build(case)
    seg = warm.controller.next_segment()
    rep = warm.tracker.process(seg)
    if rep.verdict is not None and rep.verdict.box is not None:  # the compiled box summary of the CableStates
        common.BoxSummarizer(warm.model).summary(rep.verdict.box)
    # the fewer-than-six-cable kernel (II-E, a 5-cable configuration), through the tracker's
    # own call: else the first 5-cable configuration of a live run compiles it (about 15-40 s)
    taut = warm.tracker.taut
    if taut is not None and len(taut) >= 6:
        certify_configuration(warm.model, warm.tracker.data, tuple(sorted(taut))[:5], seg, 0.0, seg.duration,
                              warm.tracker.guess)
    if offline:
        fastrun.warm_up()
    wall = time.monotonic() - t0
    compiled = sum(sum(d.stats.cache_misses.values()) for d in _kernel_dispatchers())
    if logger is not None:
        how = f"compiled ({compiled} functions not in numba's cache)" if compiled else "loaded"
        logger.info(f"certifier kernel {how} in {wall:.1f} s")
    return wall, compiled


@common.released_if_construction_fails
class Certifier(LifecycleNode):
    """Certified cable-configuration monitor of a stream of winch segments: a managed
    (lifecycle) node.

    Transitions (the standard services ``~/change_state``, ``~/get_state``, ...):
    configure = load the case and the compiled kernel (``on_configure``); activate = start the
    worker thread and announce ready; deactivate = stop certifying after the segment in work
    (log WARN, ``/diagnostics`` WARN: the WinchStates arriving meanwhile are counted and, once
    active again, reported as dropped with GAP states); cleanup = release the case and the
    tracker.  With ``autostart`` (default true) the node configures and activates itself when
    built, so ``ros2 run cdpr_monitor certifier`` certifies at once; a bad parameter or case file
    then raises (the one-line error, exit code 2)."""

    case: Case
    model: Model
    tracker: Tracker
    stream: StreamMonitor
    n_cables: int
    outcomes: SegmentOutcomes

    def __init__(self, **kwargs: object) -> None:
        shared = kwargs.pop("shared_parameters", ())
        super().__init__("certifier", **kwargs)  # type: ignore[arg-type]
        self.params = read_parameters(self, CertifierParams, shared)  # type: ignore[arg-type]
        p = self.params
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.lifecycle_state = "unconfigured"
        self.configured = False
        self.active = False
        self.hardware_id = f"unconfigured@{self.get_namespace()}"
        self.worker_scheduling = "not started"  # set by the worker thread (common.real_time_priority)
        self.cpu_latency = common.CpuLatencyRequest()  # held while active (cpu_dma_latency)
        self._init_figures()
        self._create_publishers(p)
        self.alarms = SlackAlarms(self._publish_alarm)
        # the intake: a raw subscription whose callback only queues the CDR bytes (nodes/intake.py), on
        # a hidden node that the worker thread spins (no global arguments: a `-r __node:=x` must not
        # rename it too; the topic name is resolved by this node)
        self.intake = Intake(p.max_queue)
        self._inbox = Node(f"_{self.get_name()}_inbox", context=self.context, namespace=self.get_namespace(),
                           start_parameter_services=False, enable_rosout=False, use_global_arguments=False)
        self.winch_sub = self._inbox.create_subscription(
            WinchState, self.resolve_topic_name(common.TOPIC_WINCH_STATE), self.intake.on_message,
            common.input_qos(), raw=True)
        self.winch_topic = self.winch_sub.topic_name
        self._inbox_executor = common.make_executor(common.DEFAULT_EXECUTOR, self.context)
        self._inbox_executor.add_node(self._inbox)
        self._lock = threading.Lock()  # publication counts (two threads)
        self._stop = threading.Event()
        self._worker: threading.Thread | None = None
        self._last_take = 0.0  # time.monotonic() s of the last _take_arrivals
        self._take_lock = threading.Lock()  # the inbox's executor: one thread at a time, none once closed
        self._closed = False
        self.ready: common.ReadyAnnouncer | None = None
        self._diagnostics = CertifierDiagnostics(self)
        self.diag_timer = common.wall_timer(self, p.diagnostics_period, self._on_diagnostics_timer)
        self.watch_timer = common.wall_timer(self, WATCH_PERIOD, self._on_watch_timer)
        if sys.getswitchinterval() > SWITCH_INTERVAL:
            sys.setswitchinterval(SWITCH_INTERVAL)  # process-wide (see SWITCH_INTERVAL)
        # FORECAST alarms of the plans' forecasts (heard in the executor thread, not the worker's)
        self.forecast_alarms = ForecastAlarms(self, self._publish_alarm,
                                              lambda: self.last_t_end if self.processed else None)
        self._configure_error: BaseException | None = None
        self._activations = 0
        self._starting = p.autostart  # a configure error is raised (run_main's one line), not logged
        if self._starting:
            self.trigger_configure()
            if self._configure_error is not None:
                raise self._configure_error
            self.trigger_activate()
        self._starting = False

    def _create_publishers(self, p: CertifierParams) -> None:
        qos = common.stream_qos()
        # TRANSIENT_LOCAL: a reader that the graph showed only after the first publications (a
        # listener running across a restart, discovered late) still gets them, up to the depth
        self.state_pub = self.create_publisher(CableState, common.TOPIC_CABLE_STATE,
                                               common.latched_qos(common.STREAM_DEPTH))
        self.change_pub = self.create_publisher(
            ConfigurationChange, common.TOPIC_CHANGE, common.latched_qos(p.change_history)
        )
        self.alarm_pub = self.create_publisher(
            SlackAlarm, common.TOPIC_ALARM, common.latched_qos(p.alarm_history))
        self.withdrawal_pub = self.create_publisher(
            Withdrawal, common.TOPIC_WITHDRAWAL, common.latched_qos(p.change_history))
        self.pose_pub = self.create_publisher(PoseStamped, common.TOPIC_POSE, qos)
        self.marker_pub = self.create_publisher(MarkerArray, common.TOPIC_MARKERS, qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, common.TOPIC_DIAGNOSTICS, qos)

    def _init_figures(self) -> None:
        """The state of the stream (worker thread only; the rules are in cdpr_monitor.stream) and
        the figures the diagnostics read, over the node's life."""
        self._declared_reported = False  # the check of the declared start was logged and alarmed
        self.declared_faults = 0  # 1 once a declared start was refused (an ERROR fault)
        self._last_report: SegmentReport | None = None  # of the last segment given to the tracker
        self.counts: dict[str, int] = {}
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

    # -- lifecycle ----------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:  # noqa: ARG002 (rclpy's signature)
        """Load the case (parameters ``case_file`` ...) and the compiled kernel (compiling what
        numba's cache lacks); a bad parameter or file fails the transition (logged)."""
        p = self.params
        try:
            case = common.load_case(p.case_file, p.robot_file, "", p.trajectory_file, p.tracker_file)
            setup = runner.build(case)
            self.case, self.model, self.tracker = case, setup.model, setup.tracker
            self.n_cables = self.model.n_cables
            self._set_initial_configuration()
            # load (or compile) the certifier kernel now, not on the first live segment
            warm_kernel(case, self.get_logger())
            self.stream = StreamMonitor(self.n_cables, Plausibility.of_robot(case.robot), StreamSettings(
                time_tolerance=p.time_tolerance, length_tolerance=p.length_tolerance,
                velocity_tolerance=p.velocity_tolerance))
        except START_ERRORS as err:
            self._configure_error = err
            if not self._starting:
                self.get_logger().error(f"configure failed: {one_line(err)}")
            return TransitionCallbackReturn.FAILURE
        self._configure_error = None
        self.robot_name = case.robot.name
        # distinct per robot: two robots of one type differ by their namespace
        self.hardware_id = f"{self.robot_name}@{self.get_namespace()}"
        self.outcomes = SegmentOutcomes(self, self.model)
        self.alarms.start(self.n_cables, self.tracker.taut)
        self._declared_reported = False
        self._last_report = None
        self.run_complete = None
        self.configured = True
        self.lifecycle_state = "inactive"
        label = (f"{common.label(self.tracker.taut, self.n_cables)} declared (to be certified at the first "
                 "segment)") if self.tracker.taut else "to acquire"
        self.get_logger().info(f"robot {self.robot_name} ({self.n_cables} cables), initial configuration {label}")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Start the worker thread, take arrivals into the queue, announce ready."""
        self._stop.clear()
        self.intake.accepting = True
        self._worker = threading.Thread(target=self._work, name="certifier-worker", daemon=True)
        self._worker.start()
        self._hold_cpu_latency()
        self.active = True
        self.lifecycle_state = "active"
        self._activations += 1
        if self._activations > 1:
            self.get_logger().info("active: certifying again")
        # last: kernel loaded, subscription up (winch_sim waits for this: common.ReadyAnnouncer)
        self.ready = common.ReadyAnnouncer(self, common.ROLE_CERTIFIER, {"winch_state": self.winch_sub})
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop certifying (after the segment in work); say so (log WARN, /diagnostics now)."""
        self._stop_worker()
        self.get_logger().warning(
            f"inactive: not certifying; {self.intake.queued} segment(s) wait in the queue (certified once "
            "active again), later arrivals are counted and reported as dropped (GAP states) once active")
        self._publish_diagnostics()
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:  # noqa: ARG002 (rclpy's signature)
        """Release the case, the tracker and the stream monitor (configure loads them again)."""
        self.configured = False
        self.lifecycle_state = "unconfigured"
        del self.case, self.model, self.tracker, self.stream, self.outcomes
        self.get_logger().info("cleaned up: case and tracker released")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:  # noqa: ARG002 (rclpy's signature)
        """Stop the worker (the node is destroyed next)."""
        self._stop_worker()
        self.lifecycle_state = "finalized"
        return TransitionCallbackReturn.SUCCESS

    def _hold_cpu_latency(self) -> None:
        """The PM QoS request of ``cpu_dma_latency`` while active (logged: refused as a warning)."""
        wanted = self.params.cpu_dma_latency
        state = self.cpu_latency.hold(wanted)
        if wanted >= 0:
            if self.cpu_latency.held:
                self.get_logger().info(f"cpu_dma_latency: {state}")
            else:
                self.get_logger().warning(f"cpu_dma_latency: {state}")

    def _stop_worker(self) -> None:
        self.cpu_latency.release()
        self.active = False
        if self.configured:
            self.lifecycle_state = "inactive"
        self._stop.set()
        if self._worker is not None:  # (it takes what waits in DDS, still accepted, before it ends)
            self._worker.join(timeout=30.0)
            if not self._worker.is_alive():
                self._worker = None
        self.intake.accepting = False
        if self.ready is not None:
            self.ready.close()
            self.ready = None

    def _set_initial_configuration(self) -> None:
        """The tracker's configuration at segment 0 (parameter ``initial_configuration``)."""
        initial = self.params.initial_configuration.strip()
        if initial == "acquire":
            self.tracker.taut = None
        elif initial:
            try:
                self.tracker.taut = params.parse_configuration(initial, self.n_cables)
            except params.ParamsError as err:
                raise common.ParameterError(f"parameter 'initial_configuration': {err}") from None

    # -- parameters -------------------------------------------------------------------------
    def _apply_parameters(self, changed: list[Parameter]) -> None:
        """Apply the live parameters once set (their ranges were checked by rclpy): the new
        typed parameters replace the old (lag_warning, markers_every, pose_every)."""
        self.params = updated(self.params, changed)

    # -- callbacks ------------------------------------------------------------------------------
    def _on_diagnostics_timer(self) -> None:
        self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        self.diag_pub.publish(self._diagnostics.message())
        self.count_published(common.TOPIC_DIAGNOSTICS)

    def _on_watch_timer(self) -> None:
        """Stall alarm (while active), publishers of winch_state, and the arrivals while no
        worker takes them (executor thread)."""
        if self._worker is None:
            self._take_arrivals(0.0)
        silence = time.monotonic() - self.intake.last_rx
        if (self.active and self.params.stall_timeout > 0.0 and not self.stalled and self.received
                and silence > self.params.stall_timeout and not self._run_ends_here()):
            self.stalled = True
            self._alarm(SlackAlarm.DATA_FAULT, SlackAlarm.WARN, self.last_t_end, [],
                        f"stream stalled: no winch_state for {silence:.3g} s "
                        f"(stall_timeout {self.params.stall_timeout:g} s; last segment {self.last_sequence})")
        elif self.stalled and silence <= self.params.stall_timeout:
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
        data = self.intake.last_queued()
        if data is None:
            return False
        got = common.winch_state_from_cdr(data)
        return got is not None and got[1]

    # -- worker -----------------------------------------------------------------------------------
    def _take_arrivals(self, timeout: float) -> bool:
        """Move what waits in DDS into the queue (the inbox's executor: at most ``timeout`` s
        blocked, GIL released, until a WinchState arrives); whether one waits in the queue.  One
        thread at a time: the worker while it runs, else the executor thread's watch timer."""
        with self._take_lock:
            if self._closed:
                return False
            try:
                self._inbox_executor.spin_once(timeout_sec=timeout)
            except ExternalShutdownException:  # the context shut down (Ctrl-C): the node stops next
                self._stop.set()
            except Exception as err:  # never let the worker die: say so and go on
                self.get_logger().error(f"internal error while taking winch_state messages: {err!r}")
        self._last_take = time.monotonic()
        return self.intake.queued > 0

    def _work(self) -> None:
        """Certify the queued WinchStates in order, taking what waits in DDS when the queue is
        empty and every :data:`TAKE_PERIOD` while it is not; when nothing waits, block (GIL
        released) and report a run of refused arrivals that nothing followed.  Once stopped,
        take what waits (still accepted) and end."""
        try:
            self._work_until_stopped()
        finally:
            if self.context.ok():
                self._take_arrivals(0.0)

    def _work_until_stopped(self) -> None:
        intake = self.intake
        self.worker_scheduling = common.real_time_priority(self.params.thread_priority)
        if self.params.thread_priority and not self.worker_scheduling.startswith("SCHED_FIFO"):
            self.get_logger().warning(f"worker thread: {self.worker_scheduling}")  # refused: say why
        else:
            self.get_logger().info(f"worker thread: {self.worker_scheduling}")
        held = False
        while not self._stop.is_set():
            item = intake.next()
            if item is None:
                if not self._take_arrivals(IDLE_WAIT) and not self._stop.is_set() \
                        and time.monotonic() - intake.last_rx >= WATCH_PERIOD:
                    run = intake.take_last_run()  # refused, and nothing arrived after them
                    if run is not None:
                        self._report_refused(run, last=True)
                continue
            if time.monotonic() - self._last_take > TAKE_PERIOD:  # behind: what came meanwhile
                self._take_arrivals(0.0)
            if not held:
                held = True
                self._hold_first_burst()
            data, t_rx, before = item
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
                    self._report_refused(before, last=False)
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
        receive the first CableStates and alarms; arrivals are taken into the queue meanwhile (what
        does not fit is reported, nothing is lost)."""
        if self.params.start_hold <= 0.0:
            return
        pubs = (self.state_pub, self.alarm_pub, self.change_pub, self.withdrawal_pub)
        t_end = time.monotonic() + self.params.start_hold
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
                    + f" after start_hold = {self.params.start_hold:g} s (incompatible QoS?): publishing anyway")
                return
            self._take_arrivals(0.01)  # (they queue meanwhile)

    def _handle(self, seg: WinchSegment, t_rx: float) -> None:
        """Check one segment against the stream (:class:`StreamMonitor`), then apply the decision
        (:func:`cdpr_monitor.stream.apply`, as ``--recertify`` does) and publish what it came to
        (:class:`~.outcomes.SegmentOutcomes`); ``t_rx``: its reception, ``time.time()`` s."""
        d = self.stream.accept(seg)
        for f in d.faults:
            self._report(f)
        t0 = time.monotonic()
        out = apply(d, seg, self.tracker, self._last_report, self.params.max_gap_states)
        t1 = time.monotonic()
        self._last_report = out.last
        declared = None
        if out.report is not None and not self._declared_reported and self.tracker.declared_start is not None:
            self._declared_reported = True
            declared = self.tracker.declared_start
        done = self.outcomes.applied(out, seg.sequence, declared, self.last_t_end)
        self._count_outcome(done)
        if done.report is not None:
            self._certified_figures(seg, t_rx, t1 - t0)

    def _count_outcome(self, done: Published) -> None:
        """The figures of what :meth:`_handle` published (the diagnostics')."""
        self.gap_states += done.gap_states
        self.events += done.events
        if done.withdrawn_changes is not None:
            self.verdicts_withdrawn += 1
            self.changes_withdrawn += done.withdrawn_changes
        if done.refused:
            self.last_fault = done.refused
            self.declared_faults += 1

    def _certified_figures(self, seg: WinchSegment, t_rx: float, processing: float) -> None:
        """A segment certified (its report published now): the latency from its reception
        ``t_rx`` (``time.time()`` s) and the tracker's ``processing`` time (s)."""
        t_pub = time.time()
        self.certified += 1
        self.last_sequence = seg.sequence
        self.last_t_end = seg.end
        self.latency_last = max(0.0, t_pub - t_rx)
        self.latency_max = max(self.latency_max, self.latency_last)
        self.latency_sum += self.latency_last
        self.processing_max = max(self.processing_max, processing)
        self.processing_sum += processing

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
        self.count_published(common.TOPIC_DIAGNOSTICS)

    def _new_run(self, seg: WinchSegment) -> None:
        """The first segment after a complete run: a new run, certified as by a certifier
        started afresh (the case's tracker at segment 0, ``initial_configuration``)."""
        self.run_complete = None
        self.tracker = runner.build(self.case).tracker
        self._set_initial_configuration()
        self._declared_reported = False
        self.alarms.start(self.n_cables, self.tracker.taut)
        self.outcomes.new_run()
        self.get_logger().info(f"a new run starts at segment {seg.sequence} (t = {seg.start:.6g} s)")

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
        for g in missing_gaps(d, self.params.max_gap_states):
            self._publish_gap(g.sequence, g.t_start, g.t_end, g.reason)
        self.alarms.status(Status.GAP)

    def _report_refused(self, run: RefusedRun, last: bool) -> None:
        """A run of arrivals the intake refused (queue full, or the certifier not active):
        DATA_FAULT now; their GAP states come from the sequence jump at the segment that follows
        them, or here if none followed (``last``)."""
        first, end = run.first, run.last
        if run.inactive == 0:
            why = (f"{run.full} segment(s) {first}..{end} dropped: the certifier's queue held max_queue = "
                   f"{self.intake.max_queue} segments (the certifier is too slow for this stream)")
        else:
            why = (f"{run.count} segment(s) {first}..{end} dropped: {run.inactive} arrived while the certifier "
                   "was not active (lifecycle state inactive or unconfigured), not certified")
            if run.full:
                why += f"; {run.full} because its queue held max_queue = {self.intake.max_queue} segments"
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
        self.alarms.status(Status.GAP)

    def _publish_gap(self, seq: int, t_start: float, t_end: float, why: str) -> None:
        self.outcomes.gap(seq, t_start, t_end, why)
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
        """Publish a tracker report (:meth:`.outcomes.SegmentOutcomes.report`), counted."""
        self.outcomes.report(rep)
        self.events += len(rep.events)

    def _alarm(self, kind: int, severity: int, t: float, cables: list[int], message: str,
               change: tuple[float, float, bool] | None = None) -> None:
        """Publish a SlackAlarm (:meth:`.alarms.SlackAlarms.raise_alarm`)."""
        self.alarms.raise_alarm(kind, severity, t, cables, message, change)

    def _publish_alarm(self, msg: SlackAlarm) -> None:
        self.alarm_pub.publish(msg)
        self.count_published(common.TOPIC_ALARM)

    def count_published(self, topic: str) -> None:
        """One more message published on ``topic`` (any thread)."""
        with self._lock:
            self.counts[topic] = self.counts.get(topic, 0) + 1

    # -- state for callers ---------------------------------------------------------------------------
    @property
    def last_status(self) -> int | None:
        """The status of the last segment finished with (None before any, or since a new run)."""
        return self.alarms.last_status

    def published_counts(self) -> dict[str, int]:
        """Messages published so far per topic, keyed ``published_<topic>`` (the diagnostics')."""
        with self._lock:
            return {f"published_{t.lstrip('/')}": n for t, n in self.counts.items()}

    def diagnostics(self) -> DiagnosticArray:
        """The ``/diagnostics`` message of now (:class:`~.diagnostics.CertifierDiagnostics`)."""
        return self._diagnostics.message()

    def lag_now(self) -> float:
        """Wall s since the reception of the oldest segment not yet finished (0 when caught up)."""
        if self.segments_behind() == 0:
            return 0.0
        return max(0.0, time.time() - self._current_rx) if self.busy else self.latency_last

    @property
    def received(self) -> int:
        """WinchStates received on ``winch_state`` (queued or refused)."""
        return self.intake.received

    @property
    def segments_dropped(self) -> int:
        """WinchStates refused because the queue held max_queue (reported)."""
        return self.intake.dropped

    def segments_behind(self) -> int:
        """Received WinchStates not yet finished: in the certifier's queue plus the one in work."""
        intake = self.intake
        return max(0, intake.received - self.processed - intake.dropped - intake.inactive)

    @property
    def idle(self) -> bool:
        """Every received WinchState finished with (certified, GAP or ignored, or dropped)."""
        return self.segments_behind() == 0

    def destroy_node(self) -> None:
        """Stop the worker thread (the queue is left), then destroy the node and its inbox."""
        self._stop_worker()
        with self._take_lock:  # (the watch timer may run in another thread meanwhile)
            self._closed = True
            self._inbox_executor.shutdown()
        super().destroy_node()
        self._inbox.destroy_node()


def main(args: Sequence[str] | None = None) -> int:
    """``ros2 run cdpr_monitor certifier``; returns the exit code (2 for a bad parameter or file)."""
    parser = argparse.ArgumentParser(prog="certifier", description=__doc__.split("\n\n")[0])
    common.add_executor_argument(parser)
    common.add_case_arguments_help(parser)
    opts, ros_args = parser.parse_known_args(list(sys.argv[1:] if args is None else args))
    return common.run_main("certifier", ros_args, Certifier, opts.executor)


if __name__ == "__main__":
    sys.exit(main())
