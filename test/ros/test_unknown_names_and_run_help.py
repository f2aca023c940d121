"""Smaller leaks (issue 19 item 7): the two-publishers alarm never names a node
``_NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_`` (what the graph gives for a publisher whose node
it does not know yet); ``cdpr-run --help`` prints the usage and the executables and exits 0."""

from __future__ import annotations

import subprocess
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

UNKNOWN = SimpleNamespace(node_name="_NODE_NAME_UNKNOWN_", node_namespace="_NODE_NAMESPACE_UNKNOWN_")
SIM = SimpleNamespace(node_name="winch_sim", node_namespace="/")
OTHER = SimpleNamespace(node_name="controller", node_namespace="/lab")


def _certifier_with_graph(context: Any, monkeypatch: pytest.MonkeyPatch, graph: list[list[Any]]) -> tuple[Any, list]:
    from cdpr_monitor.nodes.certifier import Certifier

    node = Certifier(context=context)
    node.watch_timer.cancel()
    alarms: list[tuple[int, str]] = []
    monkeypatch.setattr(node, "_alarm", lambda kind, sev, t, cables, message: alarms.append((sev, message)))
    monkeypatch.setattr(node, "count_publishers", lambda topic: len(graph[0]))
    monkeypatch.setattr(node, "get_publishers_info_by_topic",
                        lambda topic: graph.pop(0) if len(graph) > 1 else graph[0])
    return node, alarms


@pytest.mark.ros
def test_two_publishers_alarm_waits_for_the_graph_to_name_them(rclpy_context: Any,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    from cdpr_monitor.nodes.certifier import UNNAMED_WAITS

    node, alarms = _certifier_with_graph(rclpy_context, monkeypatch, [[SIM, UNKNOWN]] * 3 + [[SIM, OTHER]])
    try:
        for _ in range(5):
            node._on_watch_timer()
        assert len(alarms) == 1, alarms
        assert "2 publishers on /winch_state: /lab/controller, /winch_sim" in alarms[0][1]
        assert "UNKNOWN" not in alarms[0][1]
    finally:
        node.destroy_node()
    node, alarms = _certifier_with_graph(rclpy_context, monkeypatch, [[SIM, UNKNOWN]])  # never named
    try:
        for _ in range(UNNAMED_WAITS + 3):
            node._on_watch_timer()
        assert len(alarms) == 1, alarms
        assert "2 publishers on /winch_state: /winch_sim and 1 of a node the graph does not know" in alarms[0][1]
        assert "UNKNOWN" not in alarms[0][1]
        assert "UNKNOWN" not in node.diagnostics().status[0].message
    finally:
        node.destroy_node()


def test_cdpr_run_help_lists_the_executables(venv_dir: Path) -> None:
    run = str(venv_dir / "bin" / "cdpr-run")
    out = subprocess.run([run, "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage: cdpr-run")
    for exe in ("certifier", "winch_sim", "recorder", "joint_input", "bringup", "analyze", "trajectory_checker"):
        assert f"  {exe}\n" in out.stdout, out.stdout
    bad = subprocess.run([run, "no_such_exe"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "no executable 'no_such_exe'" in bad.stderr
    none = subprocess.run([run], capture_output=True, text=True, timeout=60)
    assert none.returncode == 2 and none.stderr.startswith("usage: cdpr-run")
