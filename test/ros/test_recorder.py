"""recorder: the bag holds every message published; clean close on SIGINT; kill -9 leaves a
readable bag (up to its last complete chunk)."""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter

from cdpr_monitor import bagio, params, runner
from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.nodes.recorder import Recorder
from cdpr_monitor.nodes.winch_sim import WinchSim
from cdpr_msgs.msg import WinchState
from helpers.ros import Listener, Suite
from helpers.waiting import settle, wait_for

TIMEOUT = 240.0  # s: bounds a failure only (a loaded machine starts a process in seconds)

pytestmark = pytest.mark.ros


def _mcap_decoded(bag: Path) -> list[tuple[str, Any]]:
    out = []
    for path in bagio.mcap_files(bag):
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _schema, channel, _message, decoded in reader.iter_decoded_messages(log_time_order=False):
                out.append((channel.topic, decoded))
    return out


def test_bag_holds_every_message(suite: Suite, tmp_path: Path) -> None:
    bag = tmp_path / "suite_bag"
    recorder = suite.add(Recorder, parameter_overrides=[Parameter("output", value=str(bag)),
                                                         Parameter("chunk_size", value=16384)])
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[Parameter("diagnostics_period", value=0.2)])
    sim = suite.add(WinchSim, parameter_overrides=[
        Parameter("duration", value=0.03), Parameter("wait_for_subscribers", value=2),
        Parameter("wait_for_recorder", value=True), Parameter("start_delay", value=0.5),
    ])
    suite.start()
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "the run")
    certifier.diag_timer.cancel()
    settle(lambda: sum(certifier.counts.values()) + sum(recorder.counts.values()), quiet=0.5,
           what="the certifier's and recorder's counts")
    published = {("/" + k.lstrip("/")): v for k, v in {**sim.counts, **certifier.counts}.items()}
    wait_for(lambda: all(recorder.counts.get(t, 0) >= n for t, n in published.items()), 60.0, "the recorder")
    recorder.close()
    assert recorder.counts == published
    assert published["/winch_state"] == 30 and published["/cable_state"] == 30

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == sum(published.values())
    per_topic = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert {k: v for k, v in per_topic.items() if v} == published
    assert all(t["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
               for t in meta["topics_with_message_count"] if t["message_count"])

    ros = bagio.read_rosbags(bag)
    mc = _mcap_decoded(bag)
    assert len(ros) == len(mc) == sum(published.values())
    for (ta, a), (tb, b) in zip(((t, m) for t, _, m in ros), mc):
        assert ta == tb
        if ta == "/winch_state":
            assert a.sequence == b.sequence and np.array_equal(a.length, np.asarray(b.length))
            assert np.array_equal(a.commanded_velocity, np.asarray(b.commanded_velocity))
        elif ta == "/cable_state":
            assert (a.sequence, a.status, a.configuration) == (b.sequence, b.status, b.configuration)
            assert np.array_equal(a.tension_lower, np.asarray(b.tension_lower))
            assert np.array_equal(a.attachment_box_half_width, np.asarray(b.attachment_box_half_width))
        elif ta == "/platform_pose":
            assert a.pose.position.x == b.pose.position.x and a.pose.orientation.w == b.pose.orientation.w
    # what was recorded is what the listener received
    states = [m for t, _, m in ros if t == "/cable_state"]
    assert [s.sequence for s in states] == [s.sequence for s in listener.states]
    assert [s.tension_upper.tolist() for s in states] == [list(s.tension_upper) for s in listener.states]


class Feeder(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_bag_feeder", **kwargs)
        self.pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())
        self.ready: list[DiagnosticStatus] = []
        self.create_subscription(DiagnosticStatus, common.TOPIC_READY, self.ready.append, common.ready_qos())

    def recorder_ready(self) -> bool:
        """The recorder announced ready: built (bag open, subscriptions made), so a signal now
        is a stop, not an interrupted start (exit 130)."""
        return any(kv.key == "role" and kv.value == common.ROLE_RECORDER for s in self.ready for kv in s.values)


def _start_recorder(venv_dir: Path, bag: Path, *extra: str) -> subprocess.Popen[str]:
    cmd = [str(venv_dir / "bin" / "cdpr-run"), "recorder", "--ros-args", "-p", f"output:={bag}", *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))


def _feed(suite: Suite, proc: subprocess.Popen[str], n: int, bag: Path) -> None:
    feeder = suite.add(Feeder)
    suite.start()
    wait_for(lambda: (feeder.pub.get_subscription_count() >= 1 and feeder.recorder_ready()) or proc.poll() is not None,
             TIMEOUT, "the recorder's ready announcement")
    assert proc.poll() is None, proc.stdout.read() if proc.stdout else ""
    setup = runner.build(params.load_case())
    for seg in setup.controller.segments(n * setup.controller.inner_period):
        feeder.pub.publish(common.winch_state_msg(seg, setup.controller.inner_per_outer))
    # reliable: acknowledged = received by the recorder's reader; then its writes to the bag
    # (every poll_period) settle
    assert feeder.pub.wait_for_all_acked(Duration(seconds=30)), "the recorder did not acknowledge every segment"
    settle(lambda: sum(f.stat().st_size for f in bag.glob("*.mcap")), quiet=0.5, timeout=30.0,
           what="the bag's size")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_leaves_a_complete_bag(suite: Suite, tmp_path: Path, venv_dir: Path, sig: int) -> None:
    bag = tmp_path / "signal_bag"
    proc = _start_recorder(venv_dir, bag)
    try:
        _feed(suite, proc, 150, bag)
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    files = bagio.mcap_files(bag)
    assert files and all(bagio.is_complete(f) for f in files)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 150
    seqs = [m.sequence for t, _, m in bagio.read_rosbags(bag) if t == "/winch_state"]
    assert seqs == list(range(150))


def test_kill9_leaves_a_readable_bag(suite: Suite, tmp_path: Path, venv_dir: Path) -> None:
    bag = tmp_path / "kill9_bag"
    proc = _start_recorder(venv_dir, bag, "-p", "chunk_size:=2048")
    try:
        _feed(suite, proc, 300, bag)
        # written, not only received: the complete chunks hold all but the last few (a recorder
        # process on a loaded machine may pause longer than the settle's quiet time)
        wait_for(lambda: sum(1 for _ in bagio.iter_raw(bag, [])) >= 250, 300.0, "250 messages in complete chunks")
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert (bag / "metadata.yaml").is_file()  # the provisional metadata written at start
    files = bagio.mcap_files(bag)
    assert files and not bagio.is_complete(files[-1])
    errors: list[str] = []
    raws = list(bagio.iter_raw(bag, errors))
    assert 250 <= len(raws) <= 300, (len(raws), errors)  # all but the open chunk (unless flushed since)
    seqs = [m.sequence for _, _, m in bagio.read_mcap(bag)]
    assert seqs == list(range(len(raws)))
    bagio.recover(bag)
    ros = [m.sequence for _, _, m in bagio.read_rosbags(bag)]
    assert ros == seqs
