"""Node processes of the ROS half of the tests (``cdpr-run EXE`` as a user starts them): :class:`Proc`
(its log, waiting for a line), :func:`stop_piped` (Ctrl-C, its output), :func:`stop_in_order`
(Ctrl-C in turn), :func:`bag_checks` (a recorded bag is complete and consistent), :class:`FakeNode`
(an announcer on ``ready``)."""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

import yaml

from cdpr_monitor import bagio
from cdpr_monitor.nodes import common
from helpers.waiting import wait_until


def _default_signals() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class Proc:
    """A node process; ``group``: join that process group (0: a new one of its own, in this
    session; None: a new session)."""

    def __init__(self, venv_dir: Path, log: Path, exe: str, *args: str, group: int | None = None,
                 default_signals: bool = False) -> None:
        self.exe = exe
        self.log = log
        self._out = open(log, "w")  # noqa: SIM115 (closed in wait)
        cmd = [str(venv_dir / "bin" / "cdpr-run"), exe, *args]
        kwargs: dict[str, object] = {"start_new_session": True} if group is None else {"process_group": group}
        if default_signals:  # SIGINT / SIGTERM as a terminal gives them, whatever this process inherited
            kwargs["preexec_fn"] = _default_signals
        self.p = subprocess.Popen(cmd, stdout=self._out, stderr=subprocess.STDOUT, env=dict(os.environ),
                                  **kwargs)  # type: ignore[call-overload]

    @property
    def pid(self) -> int:
        return self.p.pid

    def text(self) -> str:
        return self.log.read_text()

    def wait_for_text(self, text: str, timeout: float) -> None:
        def logged() -> bool:
            assert self.p.poll() is None, f"{self.exe} exited ({self.p.returncode}):\n{self.text()}"
            return text in self.text()

        assert wait_until(logged, timeout, interval=0.05), f"{self.exe}: no {text!r} after {timeout} s:\n{self.text()}"

    def wait(self, timeout: float) -> int:
        try:
            return self.p.wait(timeout=timeout)
        finally:
            self._out.close()

    def kill(self) -> None:
        if self.p.poll() is None:
            os.killpg(os.getpgid(self.p.pid), signal.SIGKILL)
            self.p.wait(timeout=10)
        self._out.close()


def stop_piped(proc: subprocess.Popen[str]) -> str:
    """Ctrl-C to a process started with its output piped; its output (killed after 30 s)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out or ""


def stop_in_order(procs: dict[str, Proc], order: tuple[str, ...]) -> None:
    """Ctrl-C (SIGINT) to each named process's group in turn, as a terminal sends it; each
    must exit with 0 within 30 s before the next is stopped."""
    for which in order:
        os.killpg(os.getpgid(procs[which].pid), signal.SIGINT)
        assert procs[which].wait(30.0) == 0, procs[which].text()


def bag_checks(bag: Path) -> dict[str, list]:
    """Every .mcap complete, metadata.yaml counts and times equal to the messages in the files,
    type hashes present; returns the messages by topic."""
    files = bagio.mcap_files(bag)
    assert files and all(bagio.is_complete(f) for f in files), files
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    msgs = bagio.read_rosbags(bag)
    by_topic: dict[str, list] = {}
    for topic, _, m in msgs:
        by_topic.setdefault(topic, []).append(m)
    assert meta["message_count"] == len(msgs) > 0
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert {t: c for t, c in counts.items() if c} == {t: len(v) for t, v in by_topic.items()}
    times = [t for _, t, _ in msgs]
    start = meta["starting_time"]["nanoseconds_since_epoch"]
    assert start == min(times) and start > 1_700_000_000 * 10**9  # not the placeholder (1970)
    assert start + meta["duration"]["nanoseconds"] == max(times)
    for t in meta["topics_with_message_count"]:
        if t["message_count"]:
            assert t["topic_metadata"]["type_description_hash"].startswith("RIHS01_"), t
    return by_topic


class FakeNode:
    """A node that announces itself on ``ready`` as ``role`` with the given matched counts."""

    def __init__(self, context: object, name: str, role: str, counts: dict[str, int], cable_state: bool) -> None:
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        from rclpy.node import Node

        from cdpr_msgs.msg import CableState

        self.node = Node(name, context=context)
        self.pub = self.node.create_publisher(DiagnosticStatus, common.TOPIC_READY, common.ready_qos())
        self.acks = self.node.create_publisher(CableState, common.TOPIC_CABLE_STATE, 10) if cable_state else None
        values = [KeyValue(key="role", value=role)] + [KeyValue(key=f"{k}_publishers", value=str(v))
                                                         for k, v in counts.items()]
        self.pub.publish(DiagnosticStatus(name=self.node.get_fully_qualified_name(), message="ready",
                                          hardware_id=role, values=values))
