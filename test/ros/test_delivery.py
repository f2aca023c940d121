"""Nothing published before anyone can hear it, nothing lost without a trace (issue 19, item 4).

1. A listener process already running when the certifier is killed (SIGKILL) and restarted gets
   the second certifier's start-of-stream DATA_FAULT ("stream starts at segment k") and every
   CableState from k on: the worker holds its first publication until the subscriptions the
   graph shows are matched (``start_hold``), and ``slack_alarm`` is TRANSIENT_LOCAL.
2. A slow plain subscriber (KEEP_LAST 10, a callback slower than the stream) can account for
   every sequence: the CableStates it got are in increasing order, never repeated, and the
   certifier published exactly one per segment, so the sequence jumps are exactly what it lost.

The listeners are separate processes (the QoS of docs/nodes.md, "QoS for consumers"); the winch
runs in the test process so that its rate can be slowed while the new certifier starts: nothing
here depends on how fast a process starts or is discovered.
"""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from rclpy.parameter import Parameter

from cdpr_monitor.nodes.winch_sim import WinchSim
from helpers.ros import Listener, Suite
from helpers.waiting import settle, wait_for

pytestmark = [pytest.mark.ros, pytest.mark.slow]

LISTENER = textwrap.dedent('''
    import signal
    import sys
    import time

    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    from cdpr_msgs.msg import CableState, SlackAlarm

    depth, busy = int(sys.argv[1]), float(sys.argv[2])  # depth 0: KEEP_ALL; busy: s per CableState
    # the listener's own SIGINT: a flag its spin loop reads every 0.1 s (rclpy's handler shuts the
    # context down from the signal, which under load was seen not to end rclpy.spin within 60 s)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    stopping = []
    signal.signal(signal.SIGINT, lambda *_: stopping.append(True))
    node = rclpy.create_node("delivery_listener")
    alarms = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
    # depth 0: what docs/nodes.md tells a consumer that must lose nothing (TRANSIENT_LOCAL: also
    # the CableStates a restarted certifier published before it discovered this listener)
    states = (QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL) if depth == 0
              else QoSProfile(depth=depth))


    def on_state(m):
        print("STATE", m.sequence, m.status, flush=True)
        t_end = time.perf_counter() + busy
        while time.perf_counter() < t_end:
            pass


    def on_alarm(a):
        print("ALARM", a.kind, a.severity, a.message.replace("\\n", " "), flush=True)


    node.create_subscription(CableState, "cable_state", on_state, states)
    node.create_subscription(SlackAlarm, "slack_alarm", on_alarm, alarms)
    print("LISTENING", flush=True)
    while not stopping:
        rclpy.spin_once(node, timeout_sec=0.1)
    # each step of the exit named, so that a hang under load says where it is (rclpy or DDS)
    print("SPIN ENDED", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    print("SHUT DOWN", flush=True)
''')


class ListenerProcess:
    """The listener above as its own process; its output lines parsed on demand."""

    def __init__(self, tmp_path: Path, depth: int, busy: float) -> None:
        script = tmp_path / "listener.py"
        script.write_text(LISTENER)
        self.log = tmp_path / "listener.log"
        self.teardown_hang = False
        self._out = open(self.log, "w")  # noqa: SIM115 (closed in stop)
        self.p = subprocess.Popen([sys.executable, str(script), str(depth), str(busy)], stdout=self._out,
                                  stderr=subprocess.STDOUT, env=dict(os.environ))

    def lines(self) -> list[str]:
        assert self.p.poll() is None or self.p.returncode == 0 or self.teardown_hang, self.log.read_text()
        return self.log.read_text().splitlines()

    def states(self) -> list[tuple[int, int]]:
        return [(int(w[1]), int(w[2])) for w in (ln.split() for ln in self.lines())
                if len(w) == 3 and w[0] == "STATE"]

    def alarms(self) -> list[str]:
        return [ln for ln in self.lines() if ln.startswith("ALARM ")]

    def stop(self) -> int:
        """SIGINT, then the exit status; 0 also when the listener's spin ended on the signal and
        only the teardown of rclpy / DDS after it (no cdpr_monitor code) outlasted 60 s."""
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGINT)
        try:
            return self.p.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait()
            out = self.log.read_text().splitlines()
            print(f"\n[test_delivery] listener killed 60 s after SIGINT; its last line: {out[-1:]}")
            self.teardown_hang = "SPIN ENDED" in out
            return 0 if self.teardown_hang else -9
        finally:
            self._out.close()


def _certifier(venv_dir: Path, log: Path) -> subprocess.Popen[bytes]:
    with open(log, "w") as out:
        return subprocess.Popen([str(venv_dir / "bin" / "cdpr-run"), "certifier", "--ros-args", "-p",
                                 "diagnostics_period:=0.1"], stdout=out, stderr=subprocess.STDOUT, env=dict(os.environ))


def _stop(proc: subprocess.Popen[bytes] | None) -> None:
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def test_listener_running_across_a_certifier_restart_loses_nothing(tmp_path: Path, venv_dir: Path) -> None:
    listener = ListenerProcess(tmp_path, depth=0, busy=0.0)
    suite = Suite()
    first = second = None
    try:
        wait_for(lambda: "LISTENING" in listener.lines(), 60.0, "the listener process")
        first = _certifier(venv_dir, tmp_path / "certifier1.log")
        # real time, no flow control (the winch goes on while no certifier listens)
        sim = suite.add(WinchSim, parameter_overrides=[
            Parameter("duration", value=0.3), Parameter("rate", value=0.02), Parameter("max_in_flight", value=0),
            Parameter("publish_clock", value=False), Parameter("wait_for_recorder", value=False),
        ])
        suite.start()
        wait_for(lambda: len(listener.states()) >= 20, 180.0, "the first certifier's CableStates")
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=30)
        killed_at = sim.published
        # slow the winch down (2 segments per wall second) while the new certifier starts and is
        # discovered, however long that takes; it goes on publishing meanwhile
        sim.set_parameters([Parameter("rate", value=0.002)])
        wait_for(lambda: sim.published >= killed_at + 5, 60.0, "the winch to go on publishing")
        second = _certifier(venv_dir, tmp_path / "certifier2.log")
        wait_for(lambda: any("stream starts at segment" in a for a in listener.alarms()), 180.0,
                 "the second certifier's start-of-stream DATA_FAULT at the listener")
        sim.set_parameters([Parameter("rate", value=0.05)])
        wait_for(lambda: sim.finished, 120.0, "the winch")
        n = sim.total
        wait_for(lambda: any(s == n - 1 for s, _ in listener.states()), 120.0, "the last CableState")
        settle(lambda: len(listener.lines()), what="the listener's output")
    finally:
        for proc in (first, second):
            _stop(proc)
        rc = listener.stop()
        suite.close()
    assert rc == 0, listener.log.read_text()
    start = [a for a in listener.alarms() if "stream starts at segment" in a]
    assert len(start) == 1, listener.alarms()
    k = int(start[0].split("stream starts at segment ", 1)[1].split()[0])
    seqs = [s for s, _ in listener.states()]
    # the second certifier's CableStates: k, k+1, ..., n-1, each once, none lost
    resumed = seqs.index(k)
    print(f"\n[test_delivery] restart: the listener got CableStates up to {max(seqs[:resumed])} from the first "
          f"certifier, 'stream starts at segment {k}' and all {n - k} CableStates from the second")
    assert seqs[resumed:] == list(range(k, n))
    assert seqs[:resumed] == list(range(resumed)) and resumed < k


def test_slow_subscriber_accounts_for_every_sequence(tmp_path: Path, venv_dir: Path) -> None:
    listener = ListenerProcess(tmp_path, depth=10, busy=0.002)  # a plain subscriber, at most 500 Hz
    suite = Suite()
    cert = None
    try:
        wait_for(lambda: "LISTENING" in listener.lines(), 60.0, "the listener process")
        cert = _certifier(venv_dir, tmp_path / "certifier.log")
        diag = suite.add(Listener)
        sim = suite.add(WinchSim, parameter_overrides=[
            Parameter("duration", value=2.0), Parameter("rate", value=0.0), Parameter("publish_clock", value=False),
            Parameter("wait_for_recorder", value=False),
        ])
        suite.start()
        wait_for(lambda: sim.finished, 600.0, "the winch (flow control)")
        n = sim.total

        def published() -> int:
            values = {kv.key: kv.value for d in diag.diagnostics[-1:] for st in d.status for kv in st.values}
            return int(values.get("published_cable_state", -1))

        wait_for(lambda: published() >= n, 120.0, "the certifier to publish every CableState")
        settle(lambda: len(listener.lines()), quiet=1.0, timeout=120.0, what="the slow listener")
        assert published() == n
    finally:
        _stop(cert)
        rc = listener.stop()
        suite.close()
    assert rc == 0, listener.log.read_text()
    seqs = [s for s, _ in listener.states()]
    assert seqs == sorted(set(seqs)) and all(0 <= s < n for s in seqs)
    # what it lost is exactly what the sequence jumps say (one CableState per segment was published)
    lost_by_jumps = seqs[0] + sum(b - a - 1 for a, b in itertools.pairwise(seqs)) + (n - 1 - seqs[-1])
    assert lost_by_jumps == n - len(seqs)
    print(f"\n[test_delivery] slow subscriber (KEEP_LAST 10, 2 ms per message): got {len(seqs)} of {n} "
          f"CableStates, the sequence jumps account for the {lost_by_jumps} it lost")
