"""CPU of every node of the live suite per segment at 1 kHz, one process per node (part (j) of
``scripts/bench.sh``; alone: ``python -m cdpr_tools.node_cpu``).

The suite as a user runs it, each node its own process (``cdpr-run winch_sim``, ``certifier``,
``recorder`` and, with ``output standard``, ``joint_input``): winch_sim at ``rate`` 1 (1 kHz real
time, no flow-control window), the certifier, the recorder (every topic of the suite), an extra
``cable_state`` subscriber in a process of its own (as ``ros2 topic hz`` adds) and the machine
watch (:class:`cdpr_tools.benchmarks.MachineWatch`); this process holds a probe node
(``cable_state`` raw and ``/diagnostics``, :class:`cdpr_tools.bench_nodes.Probe`) that says when the
segments arrive.

Method: each process's CPU time (user + system, every thread: ``/proc/PID/stat``) is read when
the probe has received the ``--skip``-th CableState (default 1000: the first simulated second,
discovery and first calls, left out) and again when it has received the last one; the difference,
divided by the CableStates received in between, is the node's CPU per segment (us), and the sum
over the nodes divided by the wall time in between is the suite's load (cores).  The certifier's
worker thread (the one under SCHED_FIFO, ``/proc/PID/task/TID/stat``) is given apart.  CPU time,
not wall time: on a loaded machine the figures move far less than the latencies, but caches
shared with other processes still make them somewhat higher than on a quiet one.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .benchmarks import (
    CERTIFIER,
    EXTRA_SUBSCRIBER,
    RECORDER,
    MachineWatch,
    _bag_counts,
    _interrupt,
    _process_cpu,
    _ros_isolation,
    _wait_until,
    machine_summary,
    stalls_during,
)

__all__ = ["NODES", "longest_silence", "main", "missing_ranges", "node_cpu", "rows", "thread_cpu"]

WINCH_SIM = "import sys; from cdpr_monitor.nodes.winch_sim import main; sys.exit(main())"
JOINT_INPUT = "import sys; from cdpr_monitor.nodes.joint_input import main; sys.exit(main())"

#: the suite's nodes, in the order of the table
NODES = ("winch_sim", "joint_input", "certifier", "recorder")
#: ... and the measuring processes beside them (not the suite's load)
OBSERVERS = ("extra subscriber", "probe (benchmark process)")

SCHED_FIFO = 1
SAMPLE_PERIOD = 0.02  # s wall between CPU samples while CableStates arrive


def thread_cpu(pid: int) -> dict[int, tuple[float, int]]:
    """(CPU s, scheduling policy) of each thread of process ``pid`` by thread id (Linux /proc;
    policy 1 = SCHED_FIFO)."""
    out: dict[int, tuple[float, int]] = {}
    tick = os.sysconf("SC_CLK_TCK")
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[int(task.name)] = ((int(fields[11]) + int(fields[12])) / tick, int(fields[38]))
    return out


def _worker_cpu(pid: int) -> float:
    """CPU s of the SCHED_FIFO threads of ``pid`` (the certifier's worker), NaN if none."""
    fifo = [c for c, policy in thread_cpu(pid).values() if policy == SCHED_FIFO]
    return sum(fifo) if fifo else float("nan")


class _Run:
    """The processes and the probe of one :func:`node_cpu` run."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.bag = tmp / "bag"
        self.procs: dict[str, subprocess.Popen[str]] = {}
        self.outputs: dict[str, str] = {}  # what each process printed, once stopped
        self.context: Any = None
        self.probe: Any = None  # cdpr_tools.bench_nodes.Probe, once started
        self.thread: threading.Thread | None = None
        self.watch: MachineWatch | None = None
        self.closed = False

    def start(self, output: str, duration: float, rate: float, extra_subscriber: bool,
              thread_priority: int | None, certifier_params: Sequence[str] = (),
              winch_params: Sequence[str] = ()) -> None:
        """The node processes, the probe (spun in a thread), the winch last, the machine watch."""
        import rclpy
        from rclpy.context import Context

        from cdpr_monitor.nodes import common

        warn = ["--log-level", "warn"]
        prio = [] if thread_priority is None else ["-p", f"thread_priority:={thread_priority}"]
        prio += [a for p in certifier_params for a in ("-p", p)]
        self._start("certifier", [CERTIFIER, "--ros-args", "-p", "diagnostics_period:=0.5", *prio, *warn])
        self._start("recorder", [RECORDER, "-o", str(self.bag), "--ros-args", *warn])
        if output == "standard":
            self._start("joint_input", [JOINT_INPUT, "--ros-args", *warn])
        if extra_subscriber:
            self._start("extra subscriber", [EXTRA_SUBSCRIBER, "--ros-args", *warn])
        self.context = Context()
        rclpy.init(args=["bench_node_cpu", "--ros-args", *warn], context=self.context)
        from .bench_nodes import Probe

        self.probe = Probe(context=self.context)
        self.executor = common.make_executor("events", self.context)
        self.executor.add_node(self.probe)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()
        # the cable_state readers (probe, recorder, extra) before the winch (it waits for the rest)
        readers = 2 + int(extra_subscriber)
        _wait_until(lambda: self.probe.ready_for(readers) or self.exited() is not None, 120.0)
        self._start("winch_sim", [WINCH_SIM, "--ros-args", "-p", f"duration:={duration}", "-p", f"rate:={rate}",
                                  "-p", "max_in_flight:=0", "-p", f"output:={output}", "-p", "start_delay:=1.0",
                                  "-p", "exit_when_done:=false", "-p", "wait_for_recorder:=true",
                                  *[a for p in winch_params for a in ("-p", p)], *warn])
        self.watch = MachineWatch()

    def _start(self, name: str, argv: list[str]) -> None:
        self.procs[name] = subprocess.Popen([sys.executable, "-c", *argv], cwd=self.tmp, stdout=subprocess.PIPE,
                                            stderr=subprocess.STDOUT, text=True)

    def _spin(self) -> None:
        while not self.stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def exited(self) -> str | None:
        """The names and output of the node processes that exited (None: none did)."""
        gone = [(k, p) for k, p in self.procs.items() if p.poll() is not None]
        return "; ".join(f"{k}: {p.stdout.read() if p.stdout else ''}" for k, p in gone) if gone else None

    def sample(self) -> tuple[float, int, dict[str, float], float]:
        """(monotonic s, CableStates received, CPU s per process, the certifier's worker CPU s)."""
        cpu = {k: _process_cpu(p.pid) for k, p in self.procs.items()}
        cpu[OBSERVERS[1]] = time.process_time()
        return time.monotonic(), len(self.probe.rx_wall), cpu, _worker_cpu(self.procs["certifier"].pid)

    def close(self) -> list[str]:
        """Stop every process (SIGINT, as Ctrl-C: the recorder closes its bag), the probe; notes
        on the processes that did not stop cleanly."""
        import rclpy

        notes: list[str] = []
        if self.closed:
            return notes
        self.closed = True
        for name in ("extra subscriber", "winch_sim", "joint_input", "certifier", "recorder"):
            if name in self.procs and self.procs[name].poll() is None:
                self.outputs[name] = _interrupt(self.procs[name], name, notes)
        if self.thread is not None:
            self.stop.set()
            self.thread.join(timeout=10.0)
            self.executor.shutdown(timeout_sec=5.0)
            self.probe.destroy_node()
        if self.context is not None:
            rclpy.try_shutdown(context=self.context)
        for p in [*self.procs.values(), *([self.watch.proc] if self.watch is not None else [])]:
            if p.poll() is None:
                p.kill()
                p.wait()
        return notes


def _window(run: _Run, expected: int, skip: int, catch_up: float, start_timeout: float) -> tuple[Any, Any]:
    """The samples of ``run`` (:meth:`_Run.sample`) at the ``skip``-th CableState and when the
    last one had arrived: the ``expected``-th, or the last before nothing new came for
    ``catch_up`` s (samples every SAMPLE_PERIOD s while they come)."""
    probe = run.probe

    def got(n: int) -> bool:
        return len(probe.rx_wall) >= n

    if not _wait_until(lambda: got(max(skip, 1)) or run.exited() is not None, start_timeout, 0.002):
        raise RuntimeError(f"no CableState within {start_timeout:g} s")
    if run.exited() is not None:
        raise RuntimeError("a node process exited: " + str(run.exited()))
    first = run.sample()
    last = first
    t_new, seen = time.monotonic(), first[1]
    while not got(expected):
        time.sleep(0.002)
        now, count = time.monotonic(), len(probe.rx_wall)
        if count != seen:
            seen, t_new = count, now
            if now - last[0] >= SAMPLE_PERIOD:
                last = run.sample()
        elif now - t_new > catch_up:
            break
    if len(probe.rx_wall) != last[1]:
        last = run.sample()
    return first, last


def node_cpu(duration: float = 5.0, output: str = "winch_state", rate: float = 1.0, skip: int = 1000,
             extra_subscriber: bool = True, thread_priority: int | None = None, catch_up: float = 20.0,
             segment_period: float = 0.001, certifier_params: Sequence[str] = (),
             winch_params: Sequence[str] = ()) -> dict[str, Any]:
    """One run of the suite, one process per node (module doc); its figures.

    ``output``: winch_sim's (``winch_state``, or ``standard``: joint_input converts);
    ``skip``: CableStates left out at the start (capped at a quarter of the run); ``catch_up``: wall
    s without a new CableState after which the run is taken as over (the unaccounted ones counted);
    ``segment_period``: s per segment of the case (the paper case's 1 ms), for the count;
    ``certifier_params``, ``winch_params``: more ``NAME:=VALUE`` parameters of the certifier (e.g.
    ``pose_every:=20``) and of winch_sim (e.g. ``publish_clock:=false``)."""
    _ros_isolation()
    expected = round(duration / segment_period)
    skip = min(skip, expected // 4)
    tmp = Path(tempfile.mkdtemp(prefix="cdpr_bench_cpu_"))
    run = _Run(tmp)
    try:
        run.start(output, duration, rate, extra_subscriber, thread_priority, certifier_params, winch_params)
        first, last = _window(run, expected, skip, catch_up, 180.0 + duration)
        probe = run.probe
        assert run.watch is not None
        machine = run.watch.stop()
        # the certifier's counts (its last /diagnostics), then everything stopped
        heard = probe.counts.get("/diagnostics", 0)
        _wait_until(lambda: probe.counts.get("/diagnostics", 0) > heard, 5.0)
        diag: dict[str, str] = next((d for d in reversed(probe.diagnostics) if "worker_scheduling" in d), {})
        notes = run.close()
        in_bag = _bag_counts(run.bag)
    finally:
        run.close()
        shutil.rmtree(tmp, ignore_errors=True)
    (t0, n0, cpu0, w0), (t1, n1, cpu1, w1) = first, last
    segments = max(n1 - n0, 1)
    wall = t1 - t0
    per = {k: (cpu1[k] - cpu0[k]) / segments * 1e6 for k in cpu1 if k in cpu0}
    nodes = {k: v for k, v in per.items() if k in NODES}
    published = int(in_bag.get("/winch_state", 0))
    received = len(run.probe.rx_wall)
    # every sequence from 0 to the last one published (or given a CableState: a GAP of a
    # sequence that never came as a WinchState) without a CableState
    top = max(published, max(run.probe.rx_wall, default=-1) + 1)
    missing = missing_ranges(run.probe.rx_wall, top)
    unaccounted = sum(b - a + 1 for a, b in missing)
    return {
        "output": output, "simulated_seconds": duration, "rate": rate, "window_segments": n1 - n0,
        "window_wall_seconds": wall, "skipped": n0,
        "cpu_us_per_segment": nodes,
        "observers_cpu_us_per_segment": {k: v for k, v in per.items() if k in OBSERVERS},
        "certifier_worker_us_per_segment": (w1 - w0) / segments * 1e6,
        # the nodes' CPU per segment x the segment rate of the stream (1 kHz at rate 1)
        "suite_cores": sum(nodes.values()) * 1e-6 * rate / segment_period,
        "suite_cores_window": sum((cpu1[k] - cpu0[k]) for k in nodes) / wall if wall > 0 else float("nan"),
        "all_cores": sum((cpu1[k] - cpu0[k]) for k in per) / wall if wall > 0 else float("nan"),
        "segments_per_second": (n1 - n0) / wall if wall > 0 else float("nan"),
        "winch_states_in_bag": published, "cable_states_received": received,
        "unaccounted": unaccounted, "missing": missing[:MISSING_SHOWN],
        "probe_longest_silence_ms": 1e3 * longest_silence(run.probe.rx_wall, t0, t1),
        "cable_states_in_bag": int(in_bag.get("/cable_state", 0)),
        "joint_states_in_bag": int(in_bag.get("/joint_states", 0)),
        "certifier_params": list(certifier_params),
        "winch_params": list(winch_params),
        "in_bag": in_bag, "worker_scheduling": diag.get("worker_scheduling", "?"),
        "certifier_published": {k: v for k, v in diag.items() if k.startswith("published_")},
        "machine_late_wakeups": len(stalls_during(machine, t0, t1)),
        "machine_worst_wakeup_ms": max((x[1] for x in stalls_during(machine, t0, t1)), default=0.0),
        "machine_stall_steal_ms": sum(x[2] for x in stalls_during(machine, t0, t1)),
        "load_average": os.getloadavg()[0],
        "stop_notes": notes,
    }


MISSING_SHOWN = 10  # missing ranges kept in a result


def missing_ranges(received: dict[int, float], top: int) -> list[tuple[int, int]]:
    """The runs ``(first, last)`` of sequence numbers in ``[0, top)`` not in ``received``."""
    out: list[tuple[int, int]] = []
    for k in range(top):
        if k in received:
            continue
        if out and out[-1][1] == k - 1:
            out[-1] = (out[-1][0], k)
        else:
            out.append((k, k))
    return out


def longest_silence(received: dict[int, float], t0: float, t1: float) -> float:
    """The longest time (s) between two consecutive receptions (``time.monotonic()`` values of
    ``received``) within ``[t0, t1]``: how long the probe took nothing (0 if fewer than two)."""
    times = sorted(t for t in received.values() if t0 <= t <= t1)
    return max((b - a for a, b in itertools.pairwise(times)), default=0.0)


def command(output: str, duration: float) -> str:
    """The suite this row runs, as a user would start it."""
    nodes = ["cdpr-run winch_sim --ros-args -p rate:=1 -p max_in_flight:=0 -p duration:="
             f"{duration:g}" + (" -p output:=standard" if output == "standard" else "")]
    if output == "standard":
        nodes.append("cdpr-run joint_input")
    nodes += ["cdpr-run certifier", "cdpr-run recorder", "extra cable_state subscriber"]
    return " & ".join(nodes) + " (cdpr_tools.node_cpu, CPU from /proc/PID/stat)"


def rows(res: dict[str, Any]) -> list[tuple[str, str, str]]:
    """The table rows of one :func:`node_cpu` result: (part, figure, value)."""
    part = (f"(j) CPU per node, one process per node, {res['simulated_seconds']:g} s at rate {res['rate']:g}"
            f" (1 kHz), output {res['output']}")
    cpu = res["cpu_us_per_segment"]
    out = [(part, "CPU us per segment: " + " / ".join(k for k in NODES if k in cpu),
            " / ".join(f"{cpu[k]:.0f}" for k in NODES if k in cpu)
            + f" (certifier worker thread {res['certifier_worker_us_per_segment']:.0f})")]
    obs = res["observers_cpu_us_per_segment"]
    out.append((part, "suite at 1 kHz (the nodes' CPU per segment x 1000/s); measured over the window: "
                "the nodes / with the observers (" + ", ".join(obs) + ")",
                f"{res['suite_cores']:.2f} cores; {res.get('suite_cores_window', float('nan')):.2f} / "
                f"{res['all_cores']:.2f} cores"))
    out.append((part, "window (after the first CableStates), segments/s",
                f"{res['window_segments']} segments in {res['window_wall_seconds']:.2f} s wall, "
                f"{res['segments_per_second']:.0f}/s"
                + ("" if res["segments_per_second"] > 900 else " (behind real time: the producers' figures include "
                   "idle time)")))
    out.append((part, "unaccounted segments (sequences without a CableState; WinchStates in the bag, CableStates)",
                f"{res['unaccounted']} ({res['winch_states_in_bag']}, {res['cable_states_received']})"))
    if res.get("missing"):
        out.append((part, "sequences the probe never received (first ranges); CableStates in the bag; the probe's "
                    "longest silence in the window",
                    ", ".join(f"{a}-{b}" if b > a else f"{a}" for a, b in res["missing"])
                    + f"; {res.get('cable_states_in_bag', '?')}; "
                    f"{res.get('probe_longest_silence_ms', float('nan')):.0f} ms"))
    if res.get("certifier_params"):
        out.append((part, "certifier parameters", " ".join(res["certifier_params"])))
    if res.get("winch_params"):
        out.append((part, "winch_sim parameters", " ".join(res["winch_params"])))
    out.append((part, "machine: late wake-ups > 5 ms of a 1 ms sleeper; load average", machine_summary(res)
                + f"; {res['load_average']:.1f}"))
    for note in res.get("stop_notes", []):
        out.append((part, "stopping the node processes (SIGINT)", note))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m cdpr_tools.node_cpu``: run, print the rows (and ``--json``)."""
    p = argparse.ArgumentParser(prog="python -m cdpr_tools.node_cpu", description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=5.0, help="simulated s per run (default 5)")
    p.add_argument("--output", default="winch_state,standard",
                   help="winch_sim's output, one run each: winch_state, standard (default both)")
    p.add_argument("--runs", type=int, default=1, help="runs of each output (default 1)")
    p.add_argument("--skip", type=int, default=1000, help="CableStates left out at the start (default 1000)")
    p.add_argument("--thread-priority", type=int, default=None, help="the certifier's thread_priority")
    p.add_argument("--no-extra-subscriber", dest="extra_subscriber", action="store_false")
    p.add_argument("--certifier-param", action="append", default=[], metavar="NAME:=VALUE",
                   help="a parameter of the certifier (repeatable), e.g. pose_every:=20")
    p.add_argument("--winch-param", action="append", default=[], metavar="NAME:=VALUE",
                   help="a parameter of winch_sim (repeatable), e.g. publish_clock:=false")
    p.add_argument("--json", action="store_true", help="also print the figures as JSON")
    args = p.parse_args(argv)
    results = []
    for output in [o for o in args.output.split(",") if o]:
        for _ in range(max(1, args.runs)):
            results.append(node_cpu(args.duration, output, skip=args.skip, extra_subscriber=args.extra_subscriber,
                                    thread_priority=args.thread_priority, certifier_params=args.certifier_param,
                                    winch_params=args.winch_param))
    for res in results:
        print(f"command: {command(res['output'], res['simulated_seconds'])}")
        for part, what, value in rows(res):
            print(f"{part} | {what} | {value}")
    if args.json:
        print(json.dumps(results, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
