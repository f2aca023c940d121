"""Process runtime of the nodes: the DDS profiles, executors, signals, the garbage collector,
real-time priority, ``run_main`` and the wall-clock timers.

Importing this module points Fast DDS at ``params/fastdds_profiles.xml`` (see
:func:`use_dds_profiles`): it must happen before the first ``rclpy.init`` of the process.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import os
import signal
import struct
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from rclpy.exceptions import (
    ParameterException,
)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node

from .. import params
from .parameters import ParameterError

_N = TypeVar("_N", bound=Node)  # a node class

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


def wall_timer(node: Any, period: float, callback: Callable[[], None]) -> Any:
    """A timer of ``node`` on the steady (wall) clock: pacing, polling, watchdogs and the
    diagnostics period run in wall seconds whether or not the node follows ``/clock``
    (``use_sim_time``; on simulated time a ROS-time timer stops with the simulation, and a
    winch_sim that publishes ``/clock`` itself would never start)."""
    from rclpy.clock import Clock, ClockType

    return node.create_timer(period, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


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


CPU_DMA_LATENCY = "/dev/cpu_dma_latency"


class CpuLatencyRequest:
    """A Linux PM QoS request on ``/dev/cpu_dma_latency`` (the kernel's PM QoS interface: a
    32-bit latency in us written to the open file holds for as long as the file stays open, for
    every CPU), as ``cyclictest`` makes one.  0 keeps idle CPUs in their polling state instead of
    halting: on this kind of virtual machine (cpuidle ``haltpoll``, ``guest_halt_poll_ns=0``) a
    halted vCPU costs the next wake-up of a 1 kHz stream its caches (docs/performance.md, "Live
    costs twice offline").  :attr:`state` says what holds (or why nothing does)."""

    def __init__(self) -> None:
        self._fd: int | None = None
        self.state = "not requested"

    def hold(self, latency_us: int, path: str = CPU_DMA_LATENCY) -> str:
        """Hold ``latency_us`` (< 0: release any request and hold none); returns :attr:`state`."""
        self.release()
        if latency_us < 0:
            self.state = "not requested (cpu_dma_latency -1)"
            return self.state
        try:
            fd = os.open(path, os.O_WRONLY)
        except OSError as err:
            self.state = (f"none ({path} {latency_us} us refused: {err.strerror or err}; needs write access to "
                          f"{path}, or set cpu_dma_latency to -1)")
            return self.state
        try:
            os.write(fd, struct.pack("i", latency_us))
        except OSError as err:
            os.close(fd)
            self.state = f"none ({path} {latency_us} us refused: {err.strerror or err})"
            return self.state
        self._fd = fd
        self.state = f"{latency_us} us held on {path}"
        return self.state

    def release(self) -> None:
        """Close the request (the kernel drops it); idempotent."""
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.close(self._fd)
            self._fd = None
            self.state = "released"

    @property
    def held(self) -> bool:
        """Whether a request is held."""
        return self._fd is not None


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

    Once :meth:`arm` is called (``run_main`` does before it builds the node), the first SIGINT /
    SIGTERM only sets :attr:`received` (a node still starting exits with 130 once built; a running
    one's spin loop ends and the node closes in order: bag written, nodes destroyed, context shut
    down), and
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


def released_if_construction_fails(cls: type[_N]) -> type[_N]:
    """Class decorator of a node class: when its constructor raises (a bad parameter, case or
    file), the half-built node is destroyed before the error propagates (its own ``destroy_node``,
    or, where that fails on what was not built yet, its rclpy base class's), so that nothing of it
    is left for the garbage collector. rclpy finalizing an rcl node from the collector, at some
    later moment and with the GIL held, can hang in Fast DDS's participant destruction (seen in
    the test suite: ``DomainParticipant::set_listener`` spinning while a DDS thread waits)."""
    init = cls.__init__

    @functools.wraps(init)
    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        try:
            init(self, *args, **kwargs)
        except BaseException:
            try:
                self.destroy_node()
            except Exception:
                with contextlib.suppress(Exception):
                    super(cls, self).destroy_node()
            raise

    cls.__init__ = __init__  # type: ignore[method-assign]
    return cls


def one_line(err: BaseException) -> str:
    """The message of ``err`` on one line."""
    text = " ".join(str(err).split())
    return text or type(err).__name__


def run_main(prog: str, ros_args: Sequence[str], factory: Callable[[], Any], executor_kind: str,
             done: Callable[[Any], bool] | None = None) -> int:
    """What every executable's ``main`` does (:func:`run_nodes` with one node): ``rclpy.init``
    (ROS arguments ``ros_args``, no rclpy signal handlers), build the node with ``factory()``,
    spin it (:func:`run_node`) until ``done(node)``, SIGINT or SIGTERM (:class:`StopSignals`),
    then flush its publishers, destroy it (the node's ``destroy_node`` closes what it holds) and
    shut the context down.

    A bad parameter, parameter file or path at start (:data:`START_ERRORS`) is one line on
    stderr, ``<prog>: error: ...``, and exit code 2; Ctrl-C or SIGTERM while starting exits with
    130 once the node is built, no traceback.  Returns the exit code."""

    def build(nodes: list[Any], _context: Any) -> None:
        nodes.append(factory())

    def run(nodes: list[Any], stop: StopSignals) -> int:
        node = nodes[0]
        run_node(node, executor_kind, lambda: stop.requested or (done is not None and done(node)))
        return 0

    return run_nodes(prog, ros_args, build, run, flush=True)


def run_nodes(prog: str, ros_args: Sequence[str], build: Callable[[list[Any], Any], None],
              run: Callable[[list[Any], StopSignals], int], context: Any = None, flush: bool = False) -> int:
    """The life of a process of nodes: arm the stop signals (:class:`StopSignals`, before
    ``rclpy.init``), ``rclpy.init`` (``context``, or the default one; ROS arguments ``ros_args``,
    no rclpy signal handlers), ``build(nodes, context)`` (appends each node to ``nodes`` as soon as
    it is built, so that a failure later destroys those built), ``run(nodes, stop)`` (spins them;
    returns the exit code), then, whatever happened, ignore further stop signals, flush the
    publishers (``flush``), destroy the nodes in reverse order and shut the context down.

    A bad parameter, parameter file or path at start (:data:`START_ERRORS`) is one line on
    stderr, ``<prog>: error: ...``, and exit code 2; Ctrl-C or SIGTERM while starting exits with
    130, no traceback.  Returns the exit code."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    stop = StopSignals()
    # armed before rclpy.init and the node: a SIGINT / SIGTERM while the node starts is kept, not
    # raised as a KeyboardInterrupt in the middle of rclpy's initialisation (seen on a loaded
    # machine: a joint_input signalled while it started went on, or never exited)
    stop.arm()
    try:
        rclpy.init(args=[prog, *ros_args], context=context, signal_handler_options=SignalHandlerOptions.NO)
    except START_ERRORS as err:
        print(f"{prog}: error: {one_line(err)}", file=sys.stderr)
        return 2
    nodes: list[Any] = []
    try:
        if stop.requested:
            print(f"{prog}: interrupted while starting", file=sys.stderr)
            return 130
        try:
            build(nodes, context)
        except START_ERRORS as err:
            print(f"{prog}: error: {one_line(err)}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(f"{prog}: interrupted while starting", file=sys.stderr)
            return 130
        if stop.requested:
            print(f"{prog}: interrupted while starting", file=sys.stderr)
            return 130
        return run(nodes, stop)
    finally:
        stop.ignore()  # nothing interrupts the close and the exit (the process's main: not restored)
        for node in reversed(nodes):
            if flush:
                flush_publishers(node)
            node.destroy_node()
        rclpy.try_shutdown(context=context)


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


