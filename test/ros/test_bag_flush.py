"""Bags valid from their first byte and as rosbag2 writes them (issue 19 item 6b, issue 20 item 6):
the header, schemas and channels reach the file at once, the open chunk at every flush (the
recorder flushes every flush_period), so a kill -9 at any time leaves a file the mcap reader
reads up to the cut (rosbags after bagio.recover); the channels carry topic_type_hash, a closed
file holds the rosbag2 serialized_metadata record."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from cdpr_monitor import bagio
from helpers.bags import winch as _winch
from helpers.bags import write as _write  # the bagio tests' message helpers
from helpers.waiting import wait_for


def _channels(path: Path) -> tuple[dict[str, str], list[str], int]:
    chans: dict[str, str] = {}
    errors: list[str] = []
    n = sum(1 for _ in bagio.iter_raw(path, errors, chans))
    return chans, errors, n


def test_header_schemas_and_channels_are_on_disk_at_once(tmp_path: Path) -> None:
    """Today the writer's 8 KiB buffer held them: a file of 0 bytes while the writer is open."""
    w = bagio.BagWriter(tmp_path / "b", chunk_size=1 << 20)
    w.add_topic("/winch_state", "cdpr_msgs/msg/WinchState", bagio.qos_yaml([bagio.qos_dict(depth=1000)]))
    w.add_topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
    f = tmp_path / "b" / "b_0.mcap"
    assert f.stat().st_size > 0
    chans, errors, n = _channels(f)  # read while the writer is open (as after a kill -9)
    assert chans == {"/winch_state": "cdpr_msgs/msg/WinchState", "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray"}
    assert n == 0 and len(errors) == 1  # it ends where the writer is: no footer yet
    w.close()


def test_flush_puts_every_message_written_on_disk(tmp_path: Path) -> None:
    w = _write(tmp_path / "b", 50, chunk_size=1 << 20)
    f = tmp_path / "b" / "b_0.mcap"
    assert _channels(f)[2] == 0  # all 50 in the open chunk
    w.flush()
    assert _channels(f)[2] == 50
    store = bagio.typestore()
    for k in range(50, 60):
        w.write("/winch_state", store.serialize_cdr(_winch(store, k), "cdpr_msgs/msg/WinchState"), 1_000_000 * k)
    w.flush()
    w.flush()  # nothing new: no empty chunk
    seqs = [m.sequence for _, _, m in bagio.read_mcap(tmp_path / "b")]
    assert seqs == list(range(60))
    w.close()
    assert [m.sequence for _, _, m in bagio.read_rosbags(tmp_path / "b")] == list(range(60))


def test_channel_type_hash_and_serialized_metadata(tmp_path: Path) -> None:
    """As rosbag2_storage_mcap (Jazzy) writes them: channel metadata offered_qos_profiles and
    topic_type_hash (the installed type description's RIHS01 hash, also for a topic nobody
    published), and a Metadata record 'rosbag2' whose serialized_metadata is the bag metadata."""
    w = _write(tmp_path / "b", 5)
    w.add_topic("/slack_alarm", "cdpr_msgs/msg/SlackAlarm")  # never published
    w.close()
    h = bagio.type_hash("cdpr_msgs/msg/WinchState")
    assert h.startswith("RIHS01_") and len(h) == 7 + 64
    with open(tmp_path / "b" / "b_0.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        meta = {c.topic: c.metadata for c in summary.channels.values()}
        metadata = list(reader.iter_metadata())
    assert meta["/winch_state"]["topic_type_hash"] == h
    assert meta["/slack_alarm"]["topic_type_hash"] == bagio.type_hash("cdpr_msgs/msg/SlackAlarm") != ""
    assert yaml.safe_load(meta["/winch_state"]["offered_qos_profiles"])[0]["depth"] == 1000
    assert [m.name for m in metadata] == ["rosbag2"] and list(metadata[0].metadata) == ["serialized_metadata"]
    info = yaml.safe_load(metadata[0].metadata["serialized_metadata"])
    on_disk = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == 5 and info["topics_with_message_count"] == on_disk["topics_with_message_count"]
    hashes = {t["topic_metadata"]["name"]: t["topic_metadata"]["type_description_hash"]
              for t in on_disk["topics_with_message_count"]}
    assert hashes == {"/winch_state": h, "/slack_alarm": bagio.type_hash("cdpr_msgs/msg/SlackAlarm")}
    assert bagio.type_hash("diagnostic_msgs/msg/DiagnosticArray").startswith("RIHS01_")
    assert bagio.type_hash("no_such_pkg/msg/Nothing") == ""


# --------------------------------------------------------------------------- the recorder process


@pytest.mark.ros
def test_recorder_killed_at_once_and_after_a_second_leaves_a_readable_file(tmp_path: Path, venv_dir: Path) -> None:
    """kill -9 right after the recorder created its file, and 1 s after messages arrived:
    today a 0-byte .mcap (nothing within the first 8 KiB / the 1 MiB chunk reached the disk)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.duration import Duration
    from rclpy.node import Node

    from cdpr_monitor import params, runner
    from cdpr_monitor.nodes import common
    from cdpr_msgs.msg import WinchState

    def start(bag: Path) -> subprocess.Popen[str]:
        return subprocess.Popen([str(venv_dir / "bin" / "cdpr-run"), "recorder", "--ros-args", "-p",
                                 f"output:={bag}"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                env=dict(os.environ))

    def kill(proc: subprocess.Popen[str]) -> None:
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=30)

    # 1. killed as soon as its file exists: the suite's channels are there, no message
    bag = tmp_path / "at_once"
    proc = start(bag)
    try:
        wait_for(lambda: ((bag / "at_once_0.mcap").is_file() and (bag / "at_once_0.mcap").stat().st_size > 0)
             or proc.poll() is not None, 120.0, "the bag file")
    finally:
        kill(proc)
    chans, errors, n = _channels(bag / "at_once_0.mcap")  # the header, and the channels declared so far
    assert n == 0 and set(chans) <= {"/" + t.lstrip("/") for t in common.SUITE_TOPICS}, chans
    assert len(errors) == 1 and ("EndOfFile" in errors[0] or "EOF" in errors[0]), errors  # a clean cut

    # 2. messages, then kill -9 once the flush (every 1 s) has written them
    bag = tmp_path / "after_a_second"
    proc = start(bag)
    ctx = Context()
    rclpy.init(context=ctx)
    node = Node("test_flush_feeder", context=ctx)
    pub = node.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())
    try:
        wait_for(lambda: pub.get_subscription_count() >= 1 or proc.poll() is not None, 120.0, "the recorder")
        assert proc.poll() is None
        setup = runner.build(params.load_case())
        for seg in setup.controller.segments(40 * setup.controller.inner_period):
            pub.publish(common.winch_state_msg(seg, setup.controller.inner_per_outer))
        assert pub.wait_for_all_acked(Duration(seconds=30))
        # the hash read from the installed type description is the one the graph shows
        graph = {str(i.topic_type_hash) for i in node.get_publishers_info_by_topic(common.TOPIC_WINCH_STATE)}
        assert graph == {bagio.type_hash("cdpr_msgs/msg/WinchState")}, graph
        t0 = time.monotonic()
        wait_for(lambda: _channels(bag / "after_a_second_0.mcap")[2] == 40, 30.0, "the 40 messages on disk")
        assert time.monotonic() - t0 < 10.0  # a flush period (1 s) plus a poll, on a loaded machine
    finally:
        kill(proc)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    chans = _channels(bag / "after_a_second_0.mcap")[0]
    assert set(chans) == {"/" + t.lstrip("/") for t in common.SUITE_TOPICS}, chans  # every one declared
    seqs = [m.sequence for t, _, m in bagio.read_mcap(bag) if t == "/winch_state"]
    assert seqs == list(range(40))
    bagio.recover(bag)
    assert [m.sequence for t, _, m in bagio.read_rosbags(bag) if t == "/winch_state"] == seqs


def test_recover_keeps_the_channels_of_a_cut_file(tmp_path: Path) -> None:
    """A cut file's topics without a message (declared at once) stay in the recovered bag."""
    w = _write(tmp_path / "b", 30, chunk_size=1 << 20)
    w.add_topic("/slack_alarm", "cdpr_msgs/msg/SlackAlarm")
    w.flush()  # then the process dies: no summary, no footer
    notes = bagio.recover(tmp_path / "b")
    assert "rewritten with 30 messages" in notes[0]
    meta = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    got = {t["topic_metadata"]["name"]: (t["message_count"], t["topic_metadata"]["type_description_hash"])
           for t in meta["topics_with_message_count"]}
    assert got == {"/winch_state": (30, bagio.type_hash("cdpr_msgs/msg/WinchState")),
                   "/slack_alarm": (0, bagio.type_hash("cdpr_msgs/msg/SlackAlarm"))}
    assert len(bagio.read_rosbags(tmp_path / "b")) == 30
    w._stream.close()  # type: ignore[union-attr]  # (the dead writer's file)


@pytest.mark.ros
def test_recorder_on_sim_time_without_clock_still_writes(tmp_path: Path, venv_dir: Path) -> None:
    """use_sim_time and no /clock (yet): the recorder's polling and flushing run on the steady
    clock, so the messages reach the file (today its ROS-time poll timer never fired: nothing
    was written until the close)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node

    from cdpr_monitor import params, runner
    from cdpr_monitor.nodes import common
    from cdpr_msgs.msg import WinchState

    bag = tmp_path / "sim"
    proc = subprocess.Popen([str(venv_dir / "bin" / "cdpr-run"), "recorder", "--ros-args", "-p", f"output:={bag}",
                             "-p", "use_sim_time:=true"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=dict(os.environ))
    ctx = Context()
    rclpy.init(context=ctx)
    node = Node("test_sim_feeder", context=ctx)
    pub = node.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())
    try:
        wait_for(lambda: pub.get_subscription_count() >= 1 or proc.poll() is not None, 120.0,
                 "the recorder's subscription")
        setup = runner.build(params.load_case())
        for seg in setup.controller.segments(10 * setup.controller.inner_period):
            pub.publish(common.winch_state_msg(seg, setup.controller.inner_per_outer))
        wait_for(lambda: _channels(bag / "sim_0.mcap")[2] >= 10, 30.0, "the messages in the file")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=30)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert [m.sequence for t, _, m in bagio.read_mcap(bag) if t == "/winch_state"] == list(range(10))
