"""Speed benchmarks of cdpr_monitor (``scripts/bench.sh``, ``python -m cdpr_tools.benchmarks``).

Prints one table with:

a. the offline certifier on the paper's circle (``cdpr-monitor bench --json`` in a subprocess,
   so that peak memory is that process's own ``ru_maxrss``);
b. the node suite over loopback DDS (winch_sim at ``rate`` real time with no flow-control
   window, certifier, recorder, and a probe node, all in this process): end-to-end latency from
   WinchState published to CableState received, certifier lag from its ``/diagnostics``, dropped
   segments (published minus CableStates received by the deadline), recorder losses per topic;
c. a recorder load test: a publisher in this process publishes WinchState and CableState as
   fast as it can for a few seconds, the recorder runs as its own process; messages/s and MB/s
   written, messages lost per topic (published vs in the bag's metadata.yaml);
d. cost vs number of cables (6, 7, 8, 12: ``params/case_*.yaml``) and vs trajectory length;
e. the paper case held at rest: ``--rest-duration`` s (default 25: the 20 s circle, then the
   trajectory stays at its end point and the platform holds still), real-time factor and the
   share of UNCERTAIN + FAILED segments;
f. hostile segments (commanded velocity or V0 of 1e6 m/s, lengths x 1000, a 1e-300 s time
   constant) fed to the paper-case tracker after 10 good segments, in this process: time and
   certifications (the work counter) of the hostile segment, statuses of the 3 good segments
   after it;
i. measured inputs (bounded segments, :data:`MEASURED_BOUNDS`): the paper case tracked from
   segments carrying measurement bounds (``cdpr-monitor bench --bounds``), and one compiled
   certification over a whole segment, exact vs bounded (:func:`measured_kernel`).

Benchmarks print figures; they are never timed unit tests (``test/ros/test_benchmarks.py`` runs this
with tiny durations and only checks that the table is produced).  ROS is imported lazily: the
offline parts (a, d) need no ROS.

End-to-end latency method: a subclass of ``WinchSim`` stores ``time.monotonic()`` per sequence
just before publishing the segment (the ``/clock`` and ``winch_state`` publications); a probe
node in the same process stores ``time.monotonic()`` when its ``cable_state`` callback runs (the
executor's delay included).  Same process, same clock: latency = receive - publish per sequence.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "acquisition",
    "commands",
    "doc_markers",
    "format_table",
    "hostile",
    "main",
    "markdown_table",
    "measured_kernel",
    "offline",
    "recorder_load",
    "run",
    "suite",
    "table_rows",
    "write_doc",
]

REPO = Path(__file__).resolve().parents[2]
PAPER_CASE = "params/paper_case.yaml"
# the paper's circle with gain 60 1/s: 5-cable configurations (II-E) appear
FIVE_CABLE_CASE = "params/case_paper_high_gain.yaml"
SCALING_CASES = (
    ("params/case_hex6.yaml", 6),
    ("params/case_cogiro7.yaml", 7),
    ("params/case_cogiro.yaml", 8),
    ("params/case_ring12.yaml", 12),
)


def _params_dir() -> Path:
    here = REPO / "params"
    if (here / "paper_case.yaml").is_file():
        return REPO
    from cdpr_monitor.params import default_params_dir

    return default_params_dir().parent


def _ros_isolation() -> None:
    """Own ROS_DOMAIN_ID (unless set) and localhost-only discovery, before any rclpy.init."""
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(101, 200)))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_LOCALHOST_ONLY", None)


def _pct(values: Sequence[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if len(values) else float("nan")


# --------------------------------------------------------------------------- offline (a, d)

CLI = "import sys; from cdpr_monitor.cli import main; sys.exit(main())"


def offline_command(case: str, duration: float, bounds: str | None = None) -> list[str]:
    extra = [] if bounds is None else ["--bounds", bounds]
    return [sys.executable, "-c", CLI, "bench", "--duration", f"{duration:g}", "--params", case, "--json", *extra]


def offline(case: str, duration: float, timeout: float = 900.0, bounds: str | None = None) -> dict[str, Any]:
    """``cdpr-monitor bench --json`` in its own process (``bounds``: its ``--bounds``); adds the
    process's wall time."""
    cmd = offline_command(case, duration, bounds)
    t0 = time.monotonic()
    out = subprocess.run(cmd, cwd=_params_dir(), capture_output=True, text=True, timeout=timeout)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[3:])}: exit {out.returncode}: {out.stderr.strip()[-500:]}")
    res: dict[str, Any] = json.loads(out.stdout)
    res["process_wall_seconds"] = time.monotonic() - t0
    res["command"] = f"cdpr-monitor bench --duration {duration:g} --params {case} --json" + (
        "" if bounds is None else f" --bounds {bounds}")
    return res


# --------------------------------------------------------------------------- measured inputs (i)

#: (i): the bounds of the offline rows: LE,VE,SPREAD (VE = 2 LE / dt_i, an encoder difference
#: over one 1 ms period; the time constant within +-5 %)
MEASURED_BOUNDS = ("1e-9,2e-6,0.05", "1e-6,2e-3,0.05")


def measured_kernel(n_segments: int = 300, repeats: int = 5) -> list[dict[str, Any]]:
    """Cost of one compiled certification, exact vs bounded segments (paper case): the tracker's
    configuration and pose guess before each of the first ``n_segments`` segments, certified over
    the whole segment, exact and with each of :data:`MEASURED_BOUNDS`, interleaved ``repeats``
    times; the best time of each (us per certification) and the ratio to the exact one."""
    from cdpr_monitor import fastcert, runner
    from cdpr_monitor.params import load_case
    from cdpr_monitor.workspace import Data

    st = runner.build(load_case())
    cases = []
    for _ in range(n_segments):
        seg = st.controller.next_segment()
        if st.tracker.taut is not None and len(st.tracker.taut) == 6:
            cases.append((seg, st.tracker.taut, st.tracker.guess.copy()))
        st.tracker.process(seg)
    model = st.model
    bounds = [None, *MEASURED_BOUNDS]
    variants = []
    for b in bounds:
        if b is None:
            variants.append([c[0] for c in cases])
        else:
            le, ve, sp = (float(x) for x in b.split(","))
            variants.append([c[0].with_bounds(le, ve, sp) for c in cases])
    best = [float("inf")] * len(bounds)
    statuses: list[dict[str, int]] = [{} for _ in bounds]
    for r in range(repeats):
        for k, segs in enumerate(variants):
            data = Data(model)
            t0 = time.perf_counter()
            for seg, (_, taut, guess) in zip(segs, cases, strict=True):
                v = fastcert.certify_configuration_fast(model, data, taut, seg, 0.0, seg.duration, guess,
                                                        validate=False)
                if r == 0:
                    statuses[k][v.status.name] = statuses[k].get(v.status.name, 0) + 1
            best[k] = min(best[k], (time.perf_counter() - t0) / max(1, len(segs)))
    return [{"bounds": b or "exact", "us_per_certification": 1e6 * t, "ratio": t / best[0],
             "certifications": len(cases), "statuses": statuses[k]}
            for k, (b, t) in enumerate(zip(bounds, best, strict=True))]


# --------------------------------------------------------------------------- hostile segments (f)

HOSTILE_KINDS = ("commanded 1e6 m/s", "V0 1e6 m/s", "lengths x 1000", "time constant 1e-300 s")


def _hostile_segment(g: Any, kind: str) -> Any:
    import dataclasses

    big = np.full_like(g.commanded, 1e6)
    if kind.startswith("commanded"):
        return dataclasses.replace(g, commanded=big)
    if kind.startswith("V0"):
        return dataclasses.replace(g, velocity=big, commanded=-big)
    if kind.startswith("lengths"):
        return dataclasses.replace(g, length=g.length * 1e3)
    return dataclasses.replace(g, time_constant=1e-300, commanded=g.commanded + 1e3)


def hostile(repeat: int = 3) -> list[dict[str, Any]]:
    """Per hostile kind: the worst of ``repeat`` runs (each on a fresh tracker after 10 good
    segments of the paper case) of the hostile segment's time and work, and what follows."""
    from cdpr_monitor.params import load_case
    from cdpr_monitor.runner import build
    from cdpr_monitor.tracker import initial_tracker
    from cdpr_monitor.verdict import Status

    setup = build(load_case(_params_dir() / PAPER_CASE))
    segs = list(setup.controller.segments(0.015))
    bound = setup.tracker.settings.max_certifications
    taut = setup.tracker.taut
    assert taut is not None
    out = []
    for kind in HOSTILE_KINDS:
        worst_t, worst_w, status, after = 0.0, 0, "", []
        for _ in range(repeat):
            tr = initial_tracker(setup.model, setup.tracker.settings, taut, setup.tracker.guess)
            for g in segs[:10]:
                tr.process(g)
            bad = _hostile_segment(segs[10], kind)
            t0 = time.perf_counter()
            rep = tr.process(bad)
            dt = time.perf_counter() - t0
            if dt >= worst_t:
                worst_t, worst_w, status = dt, rep.work, Status(rep.status).name
            after = [Status(tr.process(g).status).name for g in segs[11:14]]
        out.append({"kind": kind, "worst_ms": 1e3 * worst_t, "work": worst_w, "bound": bound, "status": status,
                    "after": after})
    return out


# --------------------------------------------------------------------------- node suite (b)

CERTIFIER = "import sys; from cdpr_monitor.nodes.certifier import main; sys.exit(main())"

# one more subscriber on cable_state in its own process, as ``ros2 topic hz cable_state`` adds
# (raw, like hz; RELIABLE + KEEP_LAST(100): a reliable reader the writer must serve); prints its count
EXTRA_SUBSCRIBER = """
import sys, rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from cdpr_msgs.msg import CableState
n = [0]
def on(_data):
    n[0] += 1
# everything from init on inside the try: the SIGINT that ends the run may come as soon as the
# subscription is matched, before spin() is entered (a loaded machine)
try:
    rclpy.init(args=sys.argv)
    node = rclpy.create_node("extra_cable_state_subscriber")
    node.create_subscription(CableState, "cable_state", on, QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE), raw=True)
    while rclpy.ok():  # (a timeout: a SIGINT whose wake-up rclpy.spin loses under load still ends it)
        rclpy.spin_once(node, timeout_sec=0.1)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
print(f"extra subscriber: {n[0]} CableStates", flush=True)
"""


#: the machine watch of (b): a process that sleeps 1 ms in a loop and records how late it wakes
#: up, with the hypervisor's steal time (/proc/stat) over each late wake-up; prints JSON on SIGINT
STALL_MONITOR = """
import json, signal, sys, time
def steal():
    try:
        with open("/proc/stat") as f:
            return int(f.readline().split()[8]) / 100.0  # s, all CPUs (USER_HZ)
    except (OSError, IndexError, ValueError):
        return float("nan")
stop = []
signal.signal(signal.SIGINT, lambda *_: stop.append(1))
late, n, worst = [], 0, 0.0
st0 = st = steal()
print("ready", flush=True)
while not stop:
    t0 = time.monotonic()
    time.sleep(0.001)
    over = time.monotonic() - t0 - 0.001
    n += 1
    worst = max(worst, over)
    if over > 0.005:
        st1 = steal()
        late.append((round(t0, 4), round(over * 1e3, 2), round((st1 - st) * 1e3, 1)))
        st = st1
    elif n % 1000 == 0:
        st = steal()
print(json.dumps({"samples": n, "worst_ms": worst * 1e3, "late": late,
                  "steal_ms": (steal() - st0) * 1e3}), flush=True)
"""


class MachineWatch:
    """:data:`STALL_MONITOR` in its own process while the suite runs: the machine's own stalls
    (a sleeper that wakes up late was not run by the kernel, whatever our nodes do; steal time is
    the hypervisor running other guests), so that a figure taken through one is known as such."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-c", STALL_MONITOR], stdout=subprocess.PIPE, text=True)
        assert self.proc.stdout is not None
        self.proc.stdout.readline()  # "ready"

    def stop(self) -> dict[str, Any]:
        """Stop the monitor; its figures: samples, worst_ms, late [(t, overshoot ms, steal ms)], steal_ms."""
        self.proc.send_signal(signal.SIGINT)
        try:
            out, _ = self.proc.communicate(timeout=10.0)
            return dict(json.loads(out.strip().splitlines()[-1]))
        except (subprocess.TimeoutExpired, ValueError, IndexError):
            self.proc.kill()
            return {"samples": 0, "worst_ms": float("nan"), "late": [], "steal_ms": float("nan")}


def stalls_during(watch: dict[str, Any], t0: float, t1: float) -> list[tuple[float, float, float]]:
    """The late wake-ups of a :class:`MachineWatch` result that began between monotonic times
    t0 - 0.2 s and t1 (a stall that began just before the first publication still delays it)."""
    return [(float(x[0]), float(x[1]), float(x[2])) for x in watch.get("late", []) if t0 - 0.2 <= x[0] <= t1]


def suite(duration: float = 2.0, rate: float = 1.0, catch_up: float = 120.0,
          bag_dir: Path | None = None, executor_kind: str = "events", processes: bool = False,
          diagnostics_period: float = 0.5, extra_subscriber: bool = True,
          thread_priority: int | None = None, cpu_dma_latency: int | None = None) -> dict[str, Any]:
    """winch_sim (rate real time, no window) + certifier + recorder + probe over loopback DDS.

    ``processes=False``: all four in this process, one executor (what ``bringup`` does).
    ``processes=True``: certifier and recorder each in its own process (``cdpr-run certifier``,
    ``cdpr-run recorder``, as a user runs them), winch_sim and the probe in this one.
    ``extra_subscriber``: one more subscriber on ``cable_state`` in a process of its own
    (:data:`EXTRA_SUBSCRIBER`, what ``ros2 topic hz`` adds).  ``thread_priority``,
    ``cpu_dma_latency``: the certifier's parameters of those names (None: their defaults)."""
    _ros_isolation()
    tmp = Path(tempfile.mkdtemp(prefix="cdpr_bench_suite_")) if bag_dir is None else bag_dir
    run = _SuiteRun(tmp / "bag", executor_kind, diagnostics_period, thread_priority, cpu_dma_latency)
    try:
        if processes:
            run.start_node_processes(tmp)
        if extra_subscriber:
            run.procs["extra"] = subprocess.Popen(
                [sys.executable, "-c", EXTRA_SUBSCRIBER, "--ros-args", "--log-level", "warn"],
                cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        run.start_nodes(processes, 2 + (1 if extra_subscriber else 0), duration, rate)
        timing = run.measure(duration, rate, catch_up)
        stopped = run.stop_nodes()
        return _suite_figures(run, timing, stopped, duration, rate, processes)
    finally:
        run.close()
        if bag_dir is None:
            shutil.rmtree(tmp, ignore_errors=True)


def _wait_until(done: Any, timeout: float, period: float = 0.05) -> bool:
    """Poll ``done()`` every ``period`` s until it is true (True) or ``timeout`` s passed (False)."""
    t_end = time.monotonic() + timeout
    while not done():
        if time.monotonic() >= t_end:
            return False
        time.sleep(period)
    return True


@dataclass(frozen=True)
class _SuiteTiming:
    """What :meth:`_SuiteRun.measure` took: the wall s from the winch's start to the last
    CableState, the machine watch's figures and its stalls during the run, the CPU s by
    thread role and node process."""

    wall_all: float
    machine: dict[str, Any]
    stalls: list[tuple[float, float, float]]
    cpu: dict[str, float]


@dataclass(frozen=True)
class _SuiteStop:
    """What stopping the suite counted: the messages published per topic (the recorder's
    reference), those in the bag, the extra subscriber's CableStates (-1: none ran), the notes
    on node processes that did not stop cleanly."""

    published: dict[str, int]
    in_bag: dict[str, int]
    extra_count: int
    stop_notes: list[str]


class _SuiteRun:
    """The node suite of :func:`suite` while it runs: its ROS context and executor (spun in a
    thread of its own), the nodes of this process, the node processes, the machine watch."""

    def __init__(self, bag: Path, executor_kind: str, diagnostics_period: float, thread_priority: int | None,
                 cpu_dma_latency: int | None = None) -> None:
        import rclpy
        from rclpy.context import Context

        from cdpr_monitor.nodes import common

        self.bag = bag
        self.executor_kind = executor_kind
        self.diagnostics_period = diagnostics_period
        self.thread_priority = thread_priority
        self.cpu_dma_latency = cpu_dma_latency
        self.procs: dict[str, subprocess.Popen[str]] = {}
        self.context = Context()
        rclpy.init(args=["bench_suite", "--ros-args", "--log-level", "warn"], context=self.context)
        self.executor = common.make_executor(executor_kind, self.context, num_threads=3)
        self.nodes: list[Any] = []
        self.thread: threading.Thread | None = None
        self.watch: MachineWatch | None = None
        self.stop = threading.Event()
        self.certifier: Any = None
        self.recorder: Any = None

    def _priority(self) -> list[str]:
        return ([] if self.thread_priority is None else ["-p", f"thread_priority:={self.thread_priority}"]) + (
            [] if self.cpu_dma_latency is None else ["-p", f"cpu_dma_latency:={self.cpu_dma_latency}"])

    def start_node_processes(self, cwd: Path) -> None:
        """The certifier and the recorder, each in a process of its own."""
        warn = ["--log-level", "warn"]
        self.procs["certifier"] = subprocess.Popen(
            [sys.executable, "-c", CERTIFIER, "--executor", self.executor_kind, "--ros-args",
             "-p", f"diagnostics_period:={self.diagnostics_period}", *self._priority(), *warn],
            cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.procs["recorder"] = subprocess.Popen(
            [sys.executable, "-c", RECORDER, "-o", str(self.bag), "--executor", self.executor_kind, "--ros-args",
             *warn], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def start_nodes(self, processes: bool, readers: int, duration: float, rate: float) -> None:
        """The probe (and, in one process, the certifier and the recorder), then, once the
        ``readers`` cable_state readers are discovered, the winch; spin them in a thread."""
        from rclpy.parameter import Parameter

        from cdpr_monitor.nodes import common

        from .bench_nodes import Probe, TimedWinchSim

        self.probe = Probe(context=self.context)
        if not processes:
            from cdpr_monitor.nodes.certifier import Certifier
            from cdpr_monitor.nodes.recorder import Recorder

            self.certifier = Certifier(context=self.context, parameter_overrides=[
                Parameter("diagnostics_period", value=float(self.diagnostics_period)),
                *([] if self.thread_priority is None
                  else [Parameter("thread_priority", value=int(self.thread_priority))]),
                *([] if self.cpu_dma_latency is None
                  else [Parameter("cpu_dma_latency", value=int(self.cpu_dma_latency))])])
            self.recorder = Recorder(context=self.context, parameter_overrides=[
                Parameter("output", value=str(self.bag))])
        # the cable_state readers (probe, recorder, extra subscriber) discovered before the winch starts
        _wait_until(lambda: self.probe.ready_for(readers) or any(p.poll() is not None for p in self.procs.values()),
                    120.0)
        self.sim = TimedWinchSim(context=self.context, parameter_overrides=[
            Parameter("duration", value=float(duration)), Parameter("rate", value=float(rate)),
            Parameter("max_in_flight", value=0), Parameter("wait_for_subscribers", value=2),
            Parameter("wait_for_recorder", value=True),
            Parameter("start_delay", value=1.0),
        ])
        self.nodes = [n for n in (self.probe, self.certifier, self.recorder, self.sim) if n is not None]
        for n in self.nodes:
            self.executor.add_node(n)
        common.freeze_gc()  # as the nodes' main() and bringup do
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.watch = MachineWatch()
        self.thread.start()

    def _spin(self) -> None:
        while not self.stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def _exited(self) -> str | None:
        """The names and output of the node processes that exited (None: none did)."""
        gone = [(k, p) for k, p in self.procs.items() if p.poll() is not None]
        if not gone:
            return None
        return "; ".join(f"{k}: {p.stdout.read() if p.stdout else ''}" for k, p in gone)

    def measure(self, duration: float, rate: float, catch_up: float) -> _SuiteTiming:
        """Wait for the winch to start, publish its segments and the probe to receive their
        CableStates (at most ``catch_up`` s after the winch finished); the CPU each took."""
        sim, probe = self.sim, self.probe
        assert self.watch is not None and self.thread is not None
        t0 = time.monotonic()
        while sim.started_at is None and time.monotonic() - t0 < 120.0:
            exited = self._exited()
            if exited is not None:
                raise RuntimeError("a node process exited: " + exited)
            time.sleep(0.01)
        cpu0 = _thread_cpu()
        pcpu0 = {k: _process_cpu(p.pid) for k, p in self.procs.items()}
        t0 = time.monotonic()
        _wait_until(lambda: sim.finished, duration / max(rate, 1e-9) + 60.0)
        _wait_until(lambda: len(probe.rx_wall) >= sim.published, catch_up)
        wall_all = time.monotonic() - (sim.started_at or t0)
        machine = self.watch.stop()
        t_first = min(sim.pub_wall.values(), default=t0)
        t_last = max(probe.rx_wall.values(), default=time.monotonic())
        cpu1 = _thread_cpu()
        named = {self.thread.native_id: "executor"}
        if self.certifier is not None and self.certifier._worker is not None:
            named[self.certifier._worker.native_id] = "certifier worker"
        cpu: dict[str, float] = {}
        for tid, c in cpu1.items():
            key = named.get(tid, "other (DDS, main)")
            cpu[key] = cpu.get(key, 0.0) + c - cpu0.get(tid, 0.0)
        for k, p in self.procs.items():
            cpu[f"{k} process"] = _process_cpu(p.pid) - pcpu0[k]
        return _SuiteTiming(wall_all, machine, stalls_during(machine, t_first, t_last), cpu)

    def published(self) -> dict[str, int]:
        """Messages published per topic: winch_sim's, and the certifier's own counts (in one
        process), or those of its last /diagnostics with /diagnostics as received."""
        if self.certifier is not None:
            theirs = dict(self.certifier.counts)
        else:
            last = self.probe.diagnostics[-1] if self.probe.diagnostics else {}
            theirs = {k[len("published_"):]: int(v) for k, v in last.items()
                      if k.startswith("published_") and k != "published_diagnostics"}
            theirs["/diagnostics"] = self.probe.counts.get("/diagnostics", 0)
        return {("/" + k.lstrip("/")): v for k, v in {**self.sim.counts, **theirs}.items()}

    def stop_nodes(self) -> _SuiteStop:
        """Stop the extra subscriber, the certifier and the recorder once the last messages are
        in, and count what was published and what is in the bag."""
        from cdpr_monitor.nodes import common

        probe = self.probe
        # a last diagnostics message after the run (its counts include the last publications)
        heard = probe.counts.get("/diagnostics", 0)
        _wait_until(lambda: probe.counts.get("/diagnostics", 0) > heard, 5.0 + 4.0 * self.diagnostics_period)
        extra_count = -1
        stop_notes: list[str] = []
        if "extra" in self.procs:
            out = _interrupt(self.procs["extra"], "extra subscriber", stop_notes)
            for line in out.splitlines():
                if line.startswith("extra subscriber:"):
                    extra_count = int(line.split()[2])
        if self.recorder is not None:
            recorder = self.recorder

            def recorded() -> bool:
                return all(recorder.counts.get(t, 0) >= n for t, n in self.published().items())

            _wait_until(recorded, 5.0)
            self.certifier.diag_timer.cancel()
            _wait_until(recorded, 5.0)  # a diagnostics message published as the timer was cancelled
            pub = self.published()
            recorder.close()
        else:
            _interrupt(self.procs["certifier"], "certifier", stop_notes)  # no more diagnostics
            # the certifier's endpoints gone from the graph: what it sent before it stopped is in
            _wait_until(lambda: probe.count_publishers(common.TOPIC_CABLE_STATE) == 0, 10.0)
            pub = self.published()
            _interrupt(self.procs["recorder"], "recorder", stop_notes)
        return _SuiteStop(pub, _bag_counts(self.bag), extra_count, stop_notes)

    def close(self) -> None:
        """Stop the spin thread, the executor, the nodes, the context and every process left."""
        import rclpy

        self.stop.set()
        if self.thread is not None:
            self.thread.join(timeout=10.0)
        self.executor.shutdown(timeout_sec=5.0)
        for n in reversed(self.nodes):
            n.destroy_node()
        rclpy.try_shutdown(context=self.context)
        for p in [*self.procs.values(), *([self.watch.proc] if self.watch is not None else [])]:
            if p.poll() is None:
                p.kill()
                p.wait()


def _suite_figures(run: _SuiteRun, timing: _SuiteTiming, stopped: _SuiteStop, duration: float, rate: float,
                   processes: bool) -> dict[str, Any]:
    """The figures of a :func:`suite` run."""
    sim, probe = run.sim, run.probe
    lat = [probe.rx_wall[s] - sim.pub_wall[s] for s in probe.rx_wall if s in sim.pub_wall]
    # steady state: after the first simulated second (start-up: discovery, first calls)
    steady = [probe.rx_wall[s] - sim.pub_wall[s] for s in probe.rx_wall if s in sim.pub_wall and s >= 1000]
    by_seq = sorted((s, probe.rx_wall[s] - sim.pub_wall[s]) for s in probe.rx_wall if s in sim.pub_wall)
    worst = sorted(by_seq, key=lambda x: -x[1])[:10]
    diag = probe.diagnostics
    behind = [int(d.get("segments_behind", 0)) for d in diag]
    last = diag[-1] if diag else {}
    stalls, pub, in_bag = timing.stalls, stopped.published, stopped.in_bag
    return {
        "simulated_seconds": duration,
        "rate": rate,
        "mode": "one process per node (certifier, recorder; winch_sim + probe)" if processes else "one process",
        "executor": run.executor_kind,
        "segments_published": sim.published,
        "cable_states_received": len(probe.rx_wall),
        "dropped_segments": sim.published - len(probe.rx_wall),
        "extra_subscriber_cable_states": stopped.extra_count,
        "winch_wall_seconds": sim.wall_elapsed,
        "wall_until_last_cable_state": timing.wall_all,
        "e2e_latency_p50_ms": _pct(lat, 50) * 1e3,
        "e2e_latency_p99_ms": _pct(lat, 99) * 1e3,
        "e2e_latency_max_ms": (max(lat) if lat else float("nan")) * 1e3,
        "e2e_steady_p50_ms": _pct(steady, 50) * 1e3,
        "e2e_steady_p99_ms": _pct(steady, 99) * 1e3,
        "e2e_steady_max_ms": (max(steady) if steady else float("nan")) * 1e3,
        "e2e_worst": [(s, round(x * 1e3, 1)) for s, x in worst],
        "machine_worst_wakeup_ms": max((x[1] for x in stalls), default=0.0),
        "machine_late_wakeups": len(stalls),
        "machine_stall_steal_ms": sum(x[2] for x in stalls),
        "machine_stalls": stalls,
        "machine_watch_samples": timing.machine.get("samples", 0),
        "diag_lag_mean_ms": float(last.get("lag_wall_mean_s", "nan")) * 1e3,
        "diag_lag_max_ms": float(last.get("lag_wall_max_s", "nan")) * 1e3,
        "diag_processing_mean_ms": float(last.get("processing_mean_s", "nan")) * 1e3,
        "diag_segments_behind_max": max(behind) if behind else -1,
        "certifier_worker_scheduling": last.get("worker_scheduling", "?"),
        "diagnostics_messages": len(diag),
        "cpu_seconds": timing.cpu,
        "cpu_window_seconds": timing.wall_all,
        "recorder_published": pub,
        "recorder_in_bag": in_bag,
        "recorder_lost": {t: n - in_bag.get(t, 0) for t, n in pub.items()},
        "stop_notes": stopped.stop_notes,
    }


def _interrupt(proc: subprocess.Popen[str], name: str, notes: list[str], timeout: float = 30.0) -> str:
    """SIGINT to a node process of the suite, as Ctrl-C; its output.  A process still running
    ``timeout`` s later is killed and named in ``notes`` with the end of its output."""
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=timeout)
        if proc.returncode != 0:
            notes.append(f"{name} exited with {proc.returncode} after SIGINT: {(out or '')[-400:]!r}")
        return out or ""
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
        notes.append(f"{name} still running {timeout:g} s after SIGINT (killed): {(out or '')[-400:]!r}")
        return out or ""


def _process_cpu(pid: int) -> float:
    """CPU seconds (user + system, all threads) of a process (Linux /proc)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _thread_cpu() -> dict[int, float]:
    """CPU seconds (user + system) of each thread of this process, by native thread id (Linux)."""
    out: dict[int, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    for task in Path("/proc/self/task").glob("*"):
        try:
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[int(task.name)] = (int(fields[11]) + int(fields[12])) / tick
    return out


def _bag_counts(bag: Path) -> dict[str, int]:
    import yaml

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: int(t["message_count"]) for t in meta["topics_with_message_count"]}


# --------------------------------------------------------------------------- recorder load (c)

RECORDER = "import sys; from cdpr_monitor.nodes.recorder import main; sys.exit(main())"


def recorder_command(bag: Path, executor: str = "events") -> list[str]:
    return [sys.executable, "-c", RECORDER, "-o", str(bag), "--executor", executor, "--ros-args",
            "-p", "topics:=[winch_state, cable_state]", "--log-level", "warn"]


def recorder_load(seconds: float = 3.0, bag_dir: Path | None = None, executor_kind: str = "events") -> dict[str, Any]:
    """Publish WinchState + CableState as fast as possible for ``seconds``; recorder in a subprocess."""
    _ros_isolation()
    import rclpy
    from rclpy.context import Context
    from rclpy.serialization import serialize_message

    from cdpr_monitor.nodes import common
    from cdpr_msgs.msg import CableState, WinchState

    tmp = Path(tempfile.mkdtemp(prefix="cdpr_bench_rec_")) if bag_dir is None else bag_dir
    bag = tmp / "load_bag"
    proc = subprocess.Popen(recorder_command(bag, executor_kind), cwd=tmp, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bench_load", context=context)
    try:
        qos = common.stream_qos()
        pubs = {"/winch_state": node.create_publisher(WinchState, common.TOPIC_WINCH_STATE, qos),
                "/cable_state": node.create_publisher(CableState, common.TOPIC_CABLE_STATE, qos)}
        ws = WinchState()
        ws.length = [10.0] * 8
        ws.actuator_velocity = [0.0] * 8
        ws.commanded_velocity = [0.0] * 8
        ws.segment_duration = 0.001
        ws.actuator_time_constant = 0.005
        cs = CableState()
        cs.configuration = "345678"
        msgs = {"/winch_state": ws, "/cable_state": cs}
        size = {t: len(serialize_message(m)) for t, m in msgs.items()}
        t0 = time.monotonic()
        while any(p.get_subscription_count() < 1 for p in pubs.values()):
            if time.monotonic() - t0 > 30.0 or proc.poll() is not None:
                raise RuntimeError("recorder did not subscribe: " + (proc.stdout.read() if proc.stdout else ""))
            time.sleep(0.05)
        time.sleep(0.5)
        sent = dict.fromkeys(pubs, 0)
        t_start = time.monotonic()
        seq = 0
        while time.monotonic() - t_start < seconds:
            for _ in range(50):
                ws.sequence = seq
                cs.sequence = seq
                pubs["/winch_state"].publish(ws)
                pubs["/cable_state"].publish(cs)
                seq += 1
        pub_seconds = time.monotonic() - t_start
        sent = dict.fromkeys(pubs, seq)
        time.sleep(2.0)  # let the recorder drain
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        in_bag = _bag_counts(bag)
        total_bytes = sum(in_bag.get(t, 0) * size[t] for t in pubs)
        total = sum(in_bag.get(t, 0) for t in pubs)
        files = sum(p.stat().st_size for p in bag.glob("*.mcap"))
        return {
            "publish_seconds": pub_seconds,
            "published": sent,
            "in_bag": in_bag,
            "lost": {t: sent[t] - in_bag.get(t, 0) for t in pubs},
            "message_bytes": size,
            "messages_per_second": total / pub_seconds,
            "published_per_second": sum(sent.values()) / pub_seconds,
            "mb_per_second": total_bytes / pub_seconds / 1e6,
            "bag_file_mb": files / 1e6,
            "command": "cdpr-run recorder -o BAG --ros-args -p 'topics:=[winch_state, cable_state]'",
        }
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        if bag_dir is None:
            shutil.rmtree(tmp, ignore_errors=True)


# --------------------------------------------------------------------------- the table

def acquisition(case: str, repeats: int = 5) -> dict[str, Any]:
    """Wall time of ``Tracker.acquire`` at the start of ``case`` (in this process, after
    one discarded call that loads the kernel): median of ``repeats``, with the number of
    certifications of one acquisition and its outcome."""
    from cdpr_monitor.params import configuration_label, load_case
    from cdpr_monitor.runner import build

    setup = build(load_case(_params_dir() / case))
    trk = setup.tracker
    seg = setup.controller.next_segment()
    guess = trk.guess.copy()
    times, certs = [], 0
    for k in range(repeats + 1):
        trk.guess = guess.copy()
        n0 = trk.data.certifications
        t0 = time.perf_counter()
        found = trk.acquire(seg, 0.0)
        dt = time.perf_counter() - t0
        certs = trk.data.certifications - n0
        if k:
            times.append(dt)
    acq = trk.acquisition
    return {
        "case": case, "cables": setup.model.n_cables, "acquire_ms": float(np.median(times) * 1e3),
        "certifications": certs, "limit": trk.settings.acquisition_limit,
        "found": configuration_label(found) if found else "none",
        "certified": bool(acq.certified) if acq is not None else False,
        "command": f"python -m cdpr_tools.benchmarks (acquisition: Tracker.acquire at the start of {case})",
    }


def _f(x: float, nd: int = 3) -> str:
    return "n/a" if x != x else f"{x:.{nd}f}"


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the parts the parsed options select; returns every figure (the JSON object)."""
    res: dict[str, Any] = {"nproc": os.cpu_count(), "args": vars(args)}
    say = (lambda m: print(f"[bench] {m}", file=sys.stderr, flush=True)) if not args.quiet else (lambda _: None)
    lengths = sorted({float(x) for x in args.lengths.split(",") if x})
    res["lengths"], res["scaling"] = [], []
    if not args.suite_only:
        if args.warm_up:
            say("warm-up (numba cache, discarded): 0.01 s of each case")
            for case in (PAPER_CASE, FIVE_CABLE_CASE, *(c for c, _ in SCALING_CASES)):
                offline(case, 0.01)
        say(f"offline: {PAPER_CASE}, {args.duration:g} s")
        res["offline"] = offline(PAPER_CASE, args.duration)
        res["lengths"] = []
        for d in lengths:
            if d == args.duration:
                r = res["offline"]
            else:
                say(f"offline: {PAPER_CASE}, {d:g} s")
                r = offline(PAPER_CASE, d)
            res["lengths"].append(r)
        if args.rest_duration > 0:
            say(f"offline at rest: {PAPER_CASE}, {args.rest_duration:g} s")
            res["rest"] = offline(PAPER_CASE, args.rest_duration)
        if args.five_cable_duration > 0:
            say(f"offline: {FIVE_CABLE_CASE}, {args.five_cable_duration:g} s")
            res["five_cable"] = offline(FIVE_CABLE_CASE, args.five_cable_duration)
        if args.acquisition:
            say("acquisition time by cable count")
            res["acquisition"] = [acquisition(case) for case, _m in SCALING_CASES]
        if args.measured:
            res["measured"] = []
            for b in MEASURED_BOUNDS:
                d = args.duration if b == MEASURED_BOUNDS[0] else args.measured_duration
                say(f"offline, measured inputs {b}: {PAPER_CASE}, {d:g} s")
                res["measured"].append(offline(PAPER_CASE, d, bounds=b))
            say("kernel cost, exact vs bounded segments")
            res["measured_kernel"] = measured_kernel()
        say("hostile segments")
        res["hostile"] = hostile()
        res["scaling"] = []
        for case, _m in SCALING_CASES:
            say(f"offline: {case}, {args.scaling_duration:g} s")
            res["scaling"].append(offline(case, args.scaling_duration))
    if not args.no_ros:
        with cpu_hogs(args.cpu_hogs) as hogs:
            if hogs:
                say(f"{len(hogs)} CPU-bound process(es) beside the node suite parts (pids {hogs})")
            _ros_parts(args, res, say)
        res["cpu_hogs"] = args.cpu_hogs
    res["bench_peak_memory_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return res


#: what --cpu-hogs starts: what a controller or a physics simulator on the same computer does
CPU_HOG = "while 1: pass"


@contextlib.contextmanager
def cpu_hogs(n: int) -> Iterator[list[int]]:
    """``n`` CPU-bound processes (``python -c 'while 1: pass'``, each its own session) running
    while the block runs, killed (SIGKILL) and reaped after it whatever happens; yields their pids."""
    procs = [subprocess.Popen([sys.executable, "-c", CPU_HOG], start_new_session=True,
                              stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL) for _ in range(n)]
    try:
        yield [p.pid for p in procs]
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()


def _ros_parts(args: argparse.Namespace, res: dict[str, Any], say: Callable[[str], None]) -> None:
    """The node suite parts (b), (j) and the recorder load into ``res``."""
    say(f"node suite: {args.suite_duration:g} s simulated at rate {args.rate:g}")
    res["suite"] = suite(args.suite_duration, args.rate, catch_up=args.catch_up,
                         extra_subscriber=args.extra_subscriber, thread_priority=args.thread_priority,
                         cpu_dma_latency=args.cpu_dma_latency)
    if args.processes:
        say(f"node suite, one process per node: {args.suite_duration:g} s simulated at rate {args.rate:g}")
        runs = []
        for i in range(max(1, args.suite_runs)):
            if i:
                say(f"node suite, one process per node: run {i + 1} of {args.suite_runs}")
            runs.append(suite(args.suite_duration, args.rate, catch_up=args.catch_up, processes=True,
                              extra_subscriber=args.extra_subscriber, thread_priority=args.thread_priority,
                              cpu_dma_latency=args.cpu_dma_latency))
        res["suite_processes"] = runs[0]
        if len(runs) > 1:
            res["suite_processes_runs"] = runs
    if args.node_cpu:
        from .node_cpu import node_cpu

        res["node_cpu"] = []
        for output in [o for o in args.node_cpu_output.split(",") if o]:
            say(f"CPU per node, one process per node, output {output}: {args.node_cpu_duration:g} s at rate 1")
            res["node_cpu"].append(node_cpu(args.node_cpu_duration, output, catch_up=min(args.catch_up, 20.0),
                                            extra_subscriber=args.extra_subscriber,
                                            thread_priority=args.thread_priority))
    if not args.suite_only:
        say(f"recorder load: {args.load_seconds:g} s")
        res["recorder_load"] = recorder_load(args.load_seconds)


#: a table row's writer: (part, figure, value)
_Row = Callable[[str, str, str], None]


def _offline_rows(o: dict[str, Any], row: _Row) -> None:
    part = f"(a) offline, {o['case']}, {o['simulated_seconds']:g} s"
    row(part, "real-time factor: wall / CPU time / certifier alone",
        f"{_f(o['real_time_factor'], 3)} / {_f(o.get('cpu_real_time_factor', float('nan')), 3)} / "
        f"{_f(o.get('certifier_real_time_factor', float('nan')), 3)}")
    row(part, "start-up (kernel load, not in the figures), certifications per segment",
        f"{o.get('startup_seconds', float('nan')):.2f} s, {o.get('certifications_per_segment', float('nan')):.3f}")
    row(part, "segments/s", _f(o["segments_per_second"], 1))
    row(part, "latency per segment p50 / p99 / max", f"{_f(o['latency_p50_ms'])} / {_f(o['latency_p99_ms'])} / "
        f"{_f(o['latency_max_ms'], 1)} ms")
    row(part, "peak memory (process)", f"{o['peak_memory_mib']:.0f} MiB")
    row(part, "wall / events / statuses", f"{o['wall_seconds']:.1f} s / {o['events']} / "
        + ", ".join(f"{k} {v}" for k, v in sorted(o["status_counts"].items())))


#: ms: a suite run in which the machine watch woke up this late is "disturbed": for that long
#: the kernel ran no process of ours, whatever the suite did (the p99 target itself)
DISTURBED_MS = 10.0


def machine_summary(s: dict[str, Any]) -> str:
    """The machine watch's figures of one suite result, with "disturbed" past DISTURBED_MS."""
    n = s["machine_late_wakeups"]
    if not n:
        return "none"
    worst = s["machine_worst_wakeup_ms"]
    return (f"{n}, worst {worst:.1f} ms, steal {s['machine_stall_steal_ms']:.0f} ms"
            + (" (disturbed)" if worst > DISTURBED_MS else ""))


def table_rows(res: dict[str, Any]) -> list[tuple[str, str, str]]:
    """The figures of a :func:`run` result as (part, figure, value) rows."""
    rows: list[tuple[str, str, str]] = []

    def row(part: str, what: str, value: str) -> None:
        rows.append((part, what, value))

    o = res.get("offline")
    if o is not None:
        _offline_rows(o, row)
    for part_rows in (_suite_rows, _suite_runs_rows, _node_cpu_rows, _recorder_rows, _five_cable_rows, _scaling_rows,
                      _rest_rows, _measured_rows):
        part_rows(res, row)
    return rows


def _suite_rows(res: dict[str, Any], row: _Row) -> None:
    """(b) the node suite, one process and one process per node."""
    for key, label in (("suite", "one process"), ("suite_processes", "one process per node")):
        if key not in res:
            continue
        s = res[key]
        part = f"(b) node suite, {label}, {s['simulated_seconds']:g} s at rate {s['rate']:g} (1 kHz)"
        row(part, "end-to-end WinchState pub -> CableState rx p50 / p99 / max",
            f"{_f(s['e2e_latency_p50_ms'], 1)} / {_f(s['e2e_latency_p99_ms'], 1)} / "
            f"{_f(s['e2e_latency_max_ms'], 1)} ms")
        row(part, "the same after the first simulated second",
            f"{_f(s['e2e_steady_p50_ms'], 1)} / {_f(s['e2e_steady_p99_ms'], 1)} / "
            f"{_f(s['e2e_steady_max_ms'], 1)} ms")
        row(part, "certifier lag (/diagnostics) mean / max",
            f"{_f(s['diag_lag_mean_ms'], 1)} / {_f(s['diag_lag_max_ms'], 1)} ms")
        row(part, "certifier segments_behind max, processing mean",
            f"{s['diag_segments_behind_max']}, {_f(s['diag_processing_mean_ms'], 2)} ms")
        row(part, "certifier worker thread (/diagnostics worker_scheduling)", s.get("certifier_worker_scheduling", "?"))
        row(part, "unaccounted segments (published - sequences with a CableState)",
            f"{s['dropped_segments']} ({s['segments_published']} - {s['cable_states_received']})")
        if "machine_late_wakeups" in s:
            row(part, "machine: late wake-ups of a 1 ms sleeper (own process) > 5 ms, worst, their steal time",
                machine_summary(s))
        if s.get("extra_subscriber_cable_states", -1) >= 0:
            row(part, "extra subscriber on cable_state (own process): CableStates received",
                str(s["extra_subscriber_cable_states"]))
        for note in s.get("stop_notes", []):
            row(part, "stopping the node processes (SIGINT)", note)
        row(part, "wall: winch publishing / until last CableState",
            f"{s['winch_wall_seconds']:.2f} s / {s['wall_until_last_cable_state']:.2f} s")
        # in the one-process-per-node layout the certifier's topics are counted as the probe
        # received them: a bag holding more than that (a last /diagnostics) is no loss
        lost = {t: n for t, n in s["recorder_lost"].items() if n > 0}
        extra = {t: -n for t, n in s["recorder_lost"].items() if n < 0}
        row(part, "recorder: messages lost (published - in bag)",
            f"{sum(lost.values())} of {sum(s['recorder_published'].values())}"
            + (f" ({', '.join(f'{t} {n}' for t, n in sorted(lost.items()))})" if lost else " (every topic complete)")
            + (f"; in the bag beyond the probe's count: {', '.join(f'{t} {n}' for t, n in sorted(extra.items()))}"
               if extra else ""))


def _suite_runs_rows(res: dict[str, Any], row: _Row) -> None:
    """(b) the node suite's repeated runs, one process per node."""
    runs = res.get("suite_processes_runs", [])
    if runs:
        part = (f"(b) node suite, one process per node, {len(runs)} runs of {runs[0]['simulated_seconds']:g} s "
                "(the first above)")
        row(part, "end-to-end p50 per run", ", ".join(_f(r["e2e_latency_p50_ms"], 1) for r in runs) + " ms")
        row(part, "end-to-end p99 per run", ", ".join(_f(r["e2e_latency_p99_ms"], 1) for r in runs) + " ms")
        row(part, "unaccounted segments per run", ", ".join(str(r["dropped_segments"]) for r in runs))
        row(part, "machine per run (late wake-ups > 5 ms of a 1 ms sleeper)",
            "; ".join(machine_summary(r) for r in runs))
        quiet = [r for r in runs if r.get("machine_worst_wakeup_ms", 0.0) <= DISTURBED_MS]
        row(part, "p99 <= 10 ms: runs (of the undisturbed runs)",
            f"{sum(r['e2e_latency_p99_ms'] <= 10.0 for r in runs)} of {len(runs)} "
            f"({sum(r['e2e_latency_p99_ms'] <= 10.0 for r in quiet)} of {len(quiet)})")


def _node_cpu_rows(res: dict[str, Any], row: _Row) -> None:
    """(j) the CPU of every node per segment, one process per node (:mod:`cdpr_tools.node_cpu`)."""
    if res.get("node_cpu"):
        from .node_cpu import rows

        for r in res["node_cpu"]:
            for part, what, value in rows(r):
                row(part, what, value)


def _recorder_rows(res: dict[str, Any], row: _Row) -> None:
    """(c) the recorder load test."""
    if "recorder_load" in res:
        r = res["recorder_load"]
        part = f"(c) recorder load test, {r['publish_seconds']:.1f} s, 2 topics"
        row(part, "messages/s written (published/s)",
            f"{r['messages_per_second']:.0f} ({r['published_per_second']:.0f})")
        row(part, "MB/s written (CDR; bag file)", f"{r['mb_per_second']:.2f} ({r['bag_file_mb']:.2f} MB zstd)")
        row(part, "messages lost per topic (published - in bag)",
            ", ".join(f"{t} {r['lost'][t]} of {r['published'][t]}" for t in sorted(r["lost"])))


def _five_cable_rows(res: dict[str, Any], row: _Row) -> None:
    """(g) the 5-cable stretches (II-E)."""
    if "five_cable" in res:
        f5 = res["five_cable"]
        part = f"(g) 5-cable stretches (II-E), {f5['case']}, {f5['simulated_seconds']:g} s"
        bad = sum(n for k, n in f5["status_counts"].items() if k in ("UNCERTAIN", "FAILED"))
        row(part, "real-time factor: wall / CPU time / certifier alone",
            f"{_f(f5['real_time_factor'], 3)} / {_f(f5.get('cpu_real_time_factor', float('nan')), 3)} / "
            f"{_f(f5.get('certifier_real_time_factor', float('nan')), 3)}")
        row(part, "latency per segment p50 / p99 / max", f"{_f(f5['latency_p50_ms'])} / "
            f"{_f(f5['latency_p99_ms'])} / {_f(f5['latency_max_ms'], 1)} ms")
        row(part, "events / statuses / UNCERTAIN + FAILED", f"{f5['events']} / "
            + ", ".join(f"{k} {v}" for k, v in sorted(f5["status_counts"].items()))
            + f" / {100.0 * bad / max(f5['segments'], 1):.3f} %")


def _scaling_rows(res: dict[str, Any], row: _Row) -> None:
    """(h) the acquisition and (d) the scaling by cable count and trajectory length."""
    for ac in res.get("acquisition", []):
        part = "(h) Tracker.acquire at the start, by cable count"
        row(part, f"{ac['cables']:>2} cables ({ac['case']})",
            f"{_f(ac['acquire_ms'], 2)} ms, {ac['certifications']} certifications (limit {ac['limit']}), "
            f"found {ac['found']}{' (certified unique)' if ac['certified'] else ''}")
    for sc in res["scaling"]:
        part = f"(d) cables, {sc['simulated_seconds']:g} s"
        row(part, f"{sc['cables']:>2} cables ({sc['case']})",
            f"RTF {_f(sc['real_time_factor'], 3)}, p50 {_f(sc['latency_p50_ms'])} ms, "
            f"p99 {_f(sc['latency_p99_ms'], 1)} ms, {sc['events']} events")
    for ln in res["lengths"]:
        part = "(d) trajectory length, paper case"
        row(part, f"{ln['simulated_seconds']:g} s simulated",
            f"wall {ln['wall_seconds']:.1f} s (process {ln['process_wall_seconds']:.1f} s), "
            f"RTF {_f(ln['real_time_factor'], 3)}, peak {ln['peak_memory_mib']:.0f} MiB")


def _rest_rows(res: dict[str, Any], row: _Row) -> None:
    """(e) the paper case held at rest."""
    if "rest" in res:
        o = res["rest"]
        part = f"(e) paper case held at rest, {o['simulated_seconds']:g} s (circle 20 s, then still)"
        counts = o["status_counts"]
        n = max(1, sum(counts.values()))
        bad = counts.get("UNCERTAIN", 0) + counts.get("FAILED", 0)
        row(part, "real-time factor: wall / CPU time / certifier alone",
            f"{_f(o['real_time_factor'], 3)} / {_f(o.get('cpu_real_time_factor', float('nan')), 3)} / "
            f"{_f(o.get('certifier_real_time_factor', float('nan')), 3)}")
        row(part, "latency per segment p50 / p99 / max, certifications per segment",
            f"{_f(o['latency_p50_ms'])} / {_f(o['latency_p99_ms'])} / {_f(o['latency_max_ms'], 1)} ms, "
            f"{o.get('certifications_per_segment', float('nan')):.3f}")
        row(part, "statuses; UNCERTAIN + FAILED share",
            ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + f"; {100.0 * bad / n:.3f} %")


def _measured_rows(res: dict[str, Any], row: _Row) -> None:
    """(i) measured inputs and (f) the hostile segments."""
    for o in res.get("measured", []):
        part = f"(i) measured inputs (bounds LE,VE,SPREAD = {','.join(f'{x:g}' for x in o['bounds'])}), paper case"
        base = res.get("offline") if o["simulated_seconds"] == res.get("offline", {}).get("simulated_seconds") else None
        counts = o["status_counts"]
        n = max(1, sum(counts.values()))
        row(part, f"{o['simulated_seconds']:g} s: real-time factor wall / certifier alone"
            + (", cost vs (a) (certifier time ratio)" if base else ""),
            f"{_f(o['real_time_factor'], 3)} / {_f(o.get('certifier_real_time_factor', float('nan')), 3)}"
            + (f", x{base['certifier_real_time_factor'] / o['certifier_real_time_factor']:.2f}" if base else ""))
        row(part, "certifications per segment, latency p50 / p99 / max",
            f"{o.get('certifications_per_segment', float('nan')):.3f}, {_f(o['latency_p50_ms'])} / "
            f"{_f(o['latency_p99_ms'])} / {_f(o['latency_max_ms'], 1)} ms")
        row(part, "events / statuses (FEASIBLE share)", f"{o['events']} / "
            + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
            + f" ({100.0 * counts.get('FEASIBLE', 0) / n:.1f} %)")
    for mk in res.get("measured_kernel", []):
        part = "(i) one compiled certification over a whole segment, exact vs bounded (paper case)"
        row(part, f"{mk['bounds']}", f"{_f(mk['us_per_certification'], 1)} us (x{mk['ratio']:.2f}), "
            f"{mk['certifications']} segments: " + ", ".join(f"{k} {v}" for k, v in sorted(mk["statuses"].items())))
    for h in res.get("hostile", []):
        part = "(f) hostile segment after 10 good ones (paper case)"
        row(part, h["kind"], f"worst {_f(h['worst_ms'], 2)} ms, {h['work']} certifications (bound {h['bound']}), "
            f"{h['status']}; next 3: {', '.join(h['after'])}")

def format_table(res: dict[str, Any]) -> str:
    """The figures as a plain-text table (one row per figure, the part named once)."""
    rows = table_rows(res)
    if not rows:
        return "(no figures)"
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    out = [f"{'part':<{w0}} | {'figure':<{w1}} | value", f"{'-' * w0}-+-{'-' * w1}-+-{'-' * 30}"]
    prev = None
    for p, w, v in rows:
        out.append(f"{(p if p != prev else ''):<{w0}} | {w:<{w1}} | {v}")
        prev = p
    return "\n".join(out)


def doc_markers(block: str) -> tuple[str, str]:
    """The markers around the table ``block`` (e.g. ``offline``, ``suite``) in a Markdown file."""
    return (f"<!-- bench:{block} begin (written by scripts/bench.sh --write-doc; do not edit by hand) -->",
            f"<!-- bench:{block} end -->")


def markdown_table(res: dict[str, Any], header: str) -> str:
    """The figures as the dated Markdown block of docs/performance.md: ``header`` (date,
    commit, machine), the commands, then one table."""
    out = [header, "", "Commands:", ""]
    out += [f"* `{c}`" for c in commands(res)]
    out += ["", "| part | figure | value |", "| --- | --- | --- |"]
    prev = None
    for p, w, v in table_rows(res):
        cells = [(p if p != prev else ""), w, v]
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        prev = p
    return "\n".join(out)


def write_doc(path: Path, name: str, block: str) -> None:
    """Replace the text between the markers of table ``name`` (:func:`doc_markers`) in
    ``path`` by ``block``."""
    begin, end = doc_markers(name)
    text = path.read_text()
    a, b = text.find(begin), text.find(end)
    if a < 0 or b < a:
        raise SystemExit(f"{path}: no {begin!r} ... {end!r} markers to write the table between")
    path.write_text(text[: a + len(begin)] + "\n" + block + "\n" + text[b:])


def commands(res: dict[str, Any]) -> list[str]:
    """The command line of each part of a :func:`run` result, as printed above the table."""
    a = res["args"]
    out = [f"cdpr-monitor bench --duration {a['duration']:g} --params {PAPER_CASE} --json"] if "offline" in res else []
    for ln in res["lengths"]:
        out.append(ln["command"])
    if "rest" in res:
        out.append(res["rest"]["command"])
    for o in res.get("measured", []):
        out.append(o["command"])
    if res.get("measured_kernel"):
        out.append("in-process: cdpr_tools.benchmarks.measured_kernel() (paper case, first 300 segments, "
                   "each certified over the whole segment, exact and bounded, best of 5)")
    if "hostile" in res:
        out.append("in-process: cdpr_tools.benchmarks.hostile() (paper case, 10 good segments, one hostile, 3 good)")
    if "five_cable" in res:
        out.append(res["five_cable"]["command"])
    if res.get("acquisition"):
        out.append(res["acquisition"][0]["command"].replace(res["acquisition"][0]["case"], "each (d) case"))
    for sc in res["scaling"]:
        out.append(sc["command"])
    if "suite" in res:
        out.append(f"in-process: WinchSim(rate {a['rate']:g}, max_in_flight 0, duration {a['suite_duration']:g}) "
                   "+ Certifier(diagnostics_period 0.5) + Recorder + probe (cdpr_tools.benchmarks.suite)")
    if "suite_processes" in res:
        tp = a.get("thread_priority")
        lat = a.get("cpu_dma_latency")
        out.append("one process per node: cdpr-run certifier"
                   + (f" -p thread_priority:={tp}" if tp is not None else "")
                   + (f" -p cpu_dma_latency:={lat}" if lat is not None else "")
                   + ", cdpr-run recorder as processes; WinchSim + probe in the benchmark process, a machine "
                   "watch (1 ms sleeper) in its own (cdpr_tools.benchmarks.suite(processes=True))")
    if res.get("node_cpu"):
        from .node_cpu import command

        out += [command(r["output"], r["simulated_seconds"]) for r in res["node_cpu"]]
    if "recorder_load" in res:
        out.append(res["recorder_load"]["command"] + f"  + publisher loop {a['load_seconds']:g} s "
                   "(cdpr_tools.benchmarks.recorder_load)")
    return list(dict.fromkeys(out))


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cdpr_tools.benchmarks", description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=20.0, help="offline run of the paper case, s (default 20)")
    p.add_argument("--lengths", default="1,5,20", help="trajectory lengths, s (default 1,5,20)")
    p.add_argument("--rest-duration", type=float, default=25.0,
                   help="paper case held at rest after the circle, s (default 25; 0 skips)")
    p.add_argument("--five-cable-duration", type=float, default=20.0,
                   help=f"offline run of {FIVE_CABLE_CASE} (5-cable stretches), s (default 20; 0 skips)")
    p.add_argument("--no-measured", dest="measured", action="store_false",
                   help="skip (i), the measured inputs (bounded segments)")
    p.add_argument("--measured-duration", type=float, default=2.0,
                   help=f"(i): simulated s of the {MEASURED_BOUNDS[1]} row (default 2; the first row runs --duration)")
    p.add_argument("--no-acquisition", dest="acquisition", action="store_false",
                   help="skip the Tracker.acquire timings by cable count")
    p.add_argument("--scaling-duration", type=float, default=2.0, help="simulated s per cable-count case (2)")
    p.add_argument("--suite-duration", type=float, default=3.0, help="node suite, simulated s (default 3)")
    p.add_argument("--suite-runs", type=int, default=1,
                   help="runs of the node suite with one process per node (default 1; each is reported with "
                   "the machine's own stalls during it)")
    p.add_argument("--rate", type=float, default=1.0, help="winch_sim real-time factor (default 1)")
    p.add_argument("--thread-priority", type=int, default=None, metavar="N",
                   help="(b): the certifier's thread_priority parameter (default: the node's default; 0 = "
                   "the normal scheduler)")
    p.add_argument("--cpu-dma-latency", type=int, default=None, metavar="US",
                   help="(b): the certifier's cpu_dma_latency parameter (default: the node's default, -1; 0 = "
                   "idle CPUs poll while it is active, machine-wide: needs root)")
    p.add_argument("--cpu-hogs", type=int, default=0, metavar="N",
                   help="(b), (j) and the recorder load: N CPU-bound processes (python -c 'while 1: pass') beside "
                   "them, started before and killed after them (default 0)")
    p.add_argument("--catch-up", type=float, default=120.0,
                   help="wall s to wait for the certifier after the winch finished (default 120)")
    p.add_argument("--node-cpu", action="store_true",
                   help="(j): the CPU of every node per segment at 1 kHz, one process per node (winch_sim, "
                   "joint_input with output standard, certifier, recorder; cdpr_tools.node_cpu)")
    p.add_argument("--node-cpu-duration", type=float, default=5.0, help="(j): simulated s per run (default 5)")
    p.add_argument("--node-cpu-output", default="winch_state,standard",
                   help="(j): winch_sim's output, one run each (default winch_state,standard)")
    p.add_argument("--load-seconds", type=float, default=3.0, help="recorder load test, s (default 3)")
    p.add_argument("--no-warm-up", dest="warm_up", action="store_false",
                   help="skip the discarded 0.01 s runs that fill the numba cache first")
    p.add_argument("--no-ros", action="store_true", help="offline parts only")
    p.add_argument("--suite-only", action="store_true", help="the node suite parts (b) only")
    p.add_argument("--no-extra-subscriber", dest="extra_subscriber", action="store_false",
                   help="(b) without the extra cable_state subscriber process")
    p.add_argument("--no-processes", dest="processes", action="store_false",
                   help="skip the node suite with one process per node (certifier, recorder: cdpr-run processes)")
    p.add_argument("--json", action="store_true", help="also write the figures as JSON to stdout")
    p.add_argument("--write-doc", metavar="FILE.md", default=None,
                   help="also write the dated table into FILE.md between the markers of --doc-block "
                   "(docs/performance.md)")
    p.add_argument("--doc-block", default="offline", metavar="NAME",
                   help="which table of --write-doc: offline (default) or suite (the node suite parts)")
    p.add_argument("--note", default="", help="text added to the dated header of --write-doc (e.g. 'one core')")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m cdpr_tools.benchmarks``: run, print the commands and the table."""
    args = build_parser().parse_args(argv)
    t0 = time.monotonic()
    res = run(args)
    res["total_wall_seconds"] = time.monotonic() - t0
    hogs = f"; {res['cpu_hogs']} CPU-bound process(es) beside the node suite" if res.get("cpu_hogs") else ""
    print(f"machine: {res['nproc']} cores (nproc {_nproc()}); python {sys.version.split()[0]}{hogs}")
    print("commands:")
    for c in commands(res):
        print(f"  {c}")
    print()
    print(format_table(res))
    print()
    print(f"total benchmark wall time {res['total_wall_seconds']:.0f} s")
    if args.write_doc:
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        header = (f"**Figures of {time.strftime('%Y-%m-%d', time.gmtime())}** (commit {_commit()}, "
                  f"{res['nproc']} cores, load average {load:.1f} at the end"
                  + (f", {args.note}" if args.note else "") + f"; `scripts/bench.sh {' '.join(argv or sys.argv[1:])}`)")
        write_doc(Path(args.write_doc), args.doc_block, markdown_table(res, header))
        print(f"wrote the table into {args.write_doc}")
    if args.json:
        print(json.dumps(res, indent=2, default=str))
    return 0


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


def _nproc() -> str:
    try:
        return subprocess.run(["nproc"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return str(os.cpu_count())


if __name__ == "__main__":
    sys.exit(main())
