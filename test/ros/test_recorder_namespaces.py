"""Two recorders of two robots side by side (namespaces r1 and r2, issue 20 item 6): each bag
holds its own robot's /diagnostics statuses only, and /clock only in the bag of the robot whose
node publishes it (today each bag held the other's /diagnostics and /clock)."""

from __future__ import annotations

from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from cdpr_monitor import bagio
from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.recorder import Recorder
from helpers.ros import Suite
from helpers.waiting import settle, wait_for

pytestmark = pytest.mark.ros


def _status(name: str, hw: str) -> DiagnosticStatus:
    return DiagnosticStatus(level=DiagnosticStatus.OK, name=name, message="ok", hardware_id=hw)


def test_each_robots_recorder_keeps_its_own_diagnostics_and_clock(suite: Suite, tmp_path: Path) -> None:
    recs = {ns: suite.add(Recorder, namespace=ns, parameter_overrides=[
        Parameter("output", value=str(tmp_path / ns)), Parameter("discovery_period", value=0.1)])
        for ns in ("r1", "r2")}
    pubs = {ns: suite.add(Node, node_name="robot_driver", namespace=ns) for ns in ("r1", "r2")}
    root = suite.add(Node, node_name="aggregator")  # a /diagnostics message with both robots' statuses
    qos = common.stream_qos()
    diag = {ns: n.create_publisher(DiagnosticArray, common.TOPIC_DIAGNOSTICS, qos) for ns, n in pubs.items()}
    mixed = root.create_publisher(DiagnosticArray, common.TOPIC_DIAGNOSTICS, qos)
    clock = pubs["r1"].create_publisher(Clock, common.TOPIC_CLOCK, qos)  # robot 1 drives /clock
    suite.start()
    for r in recs.values():
        wait_for(lambda r=r: r.subscriptions_by_topic[common.TOPIC_DIAGNOSTICS].get_publisher_count() >= 3
                 and r.subscriptions_by_topic[common.TOPIC_CLOCK].get_publisher_count() >= 1, 60.0, "matched")
    wait_for(lambda: recs["r2"]._foreign_clock == ["/r1/robot_driver"] and recs["r1"]._foreign_clock == [], 30.0,
             "the recorders' look-up of the /clock publishers")
    for _k in range(5):
        for ns, pub in diag.items():
            pub.publish(DiagnosticArray(status=[_status(f"/{ns}/certifier: certification", f"cogiro@/{ns}")]))
        mixed.publish(DiagnosticArray(status=[_status("/r1/joint_input: joint input", "joint_input@/r1"),
                                              _status("/r2/joint_input: joint input", "joint_input@/r2"),
                                              _status("/other/thing", "elsewhere")]))
        clock.publish(Clock())
    settle(lambda: [(dict(r.counts), dict(r.dropped)) for r in recs.values()], quiet=0.5, timeout=30.0,
           what="the recorders' counts")
    for r in recs.values():
        r.close()
    for ns in ("r1", "r2"):
        got = bagio.read_mcap(tmp_path / ns)
        names = {s.name for t, _, m in got if t == "/diagnostics" for s in m.status}
        assert names == {f"/{ns}/certifier: certification", f"/{ns}/joint_input: joint input"}, (ns, names)
        assert sum(t == "/diagnostics" for t, _, _ in got) == 10  # 5 of its own, 5 mixed ones cut down
        clocks = sum(t == "/clock" for t, _, _ in got)
        assert clocks == (5 if ns == "r1" else 0), (ns, clocks)
    assert recs["r1"].dropped == {"/diagnostics": 5}  # r2's own messages
    assert recs["r2"].dropped == {"/diagnostics": 5, "/clock": 5}
    meta = (tmp_path / "r1" / "metadata.yaml").read_text()
    assert "namespace: /r1" in meta
