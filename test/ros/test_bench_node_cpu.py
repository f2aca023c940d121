"""The CPU-per-node row of the benchmarks (cdpr_tools.node_cpu, ``scripts/bench.sh --node-cpu``):
the live suite, one process per node, with tiny durations: every node's CPU is measured and
every segment accounted for; no speed is checked (benchmarks print figures)."""

from __future__ import annotations

import os
import threading
import time

import pytest

from cdpr_tools import benchmarks, node_cpu

pytestmark = pytest.mark.ros


def test_thread_cpu_names_the_scheduling_policy_of_each_thread() -> None:
    """/proc/PID/task: this process's threads with their CPU and policy (SCHED_OTHER = 0)."""
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        got = node_cpu.thread_cpu(os.getpid())
        assert threading.get_native_id() in got and t.native_id in got
        assert all(cpu >= 0.0 and policy == 0 for cpu, policy in got.values())
    finally:
        stop.set()
        t.join()


def _fake(output: str) -> dict:
    nodes = {"winch_sim": 40.0, "certifier": 300.0, "recorder": 60.0}
    if output == "standard":
        nodes["joint_input"] = 50.0
    return {"output": output, "simulated_seconds": 5.0, "rate": 1.0, "window_segments": 4000,
            "window_wall_seconds": 4.0, "cpu_us_per_segment": nodes, "certifier_worker_us_per_segment": 250.0,
            "observers_cpu_us_per_segment": {"extra subscriber": 30.0}, "suite_cores": 0.45, "all_cores": 0.48,
            "suite_cores_window": 0.44,
            "segments_per_second": 1000.0, "unaccounted": 0, "winch_states_in_bag": 5000,
            "cable_states_received": 5000, "machine_late_wakeups": 0, "machine_worst_wakeup_ms": 0.0,
            "machine_stall_steal_ms": 0.0, "load_average": 1.5}


def test_rows_give_every_node_in_the_suite_order_and_the_cores() -> None:
    rows = {what: value for _, what, value in node_cpu.rows(_fake("standard"))}
    assert rows["CPU us per segment: winch_sim / joint_input / certifier / recorder"] == (
        "40 / 50 / 300 / 60 (certifier worker thread 250)")
    assert rows["suite at 1 kHz (the nodes' CPU per segment x 1000/s); measured over the window: the nodes / "
                "with the observers (extra subscriber)"] == "0.45 cores; 0.44 / 0.48 cores"
    res = {"scaling": [], "lengths": [], "node_cpu": [_fake("winch_state"), _fake("standard")]}
    parts = {p for p, _, _ in benchmarks.table_rows(res)}
    assert any("(j)" in p and "output winch_state" in p for p in parts)
    assert any("(j)" in p and "output standard" in p for p in parts)


def test_a_run_with_losses_names_the_missing_sequences_and_the_probes_silence() -> None:
    # 1.2 s without a reception between sequences 14 and 15
    received = {k: 10.0 + 0.001 * k + (1.2 if k >= 15 else 0.0) for k in range(20) if k not in (3, 7, 8, 9)}
    assert node_cpu.missing_ranges(received, 22) == [(3, 3), (7, 9), (20, 21)]
    assert node_cpu.longest_silence(received, 0.0, 100.0) == pytest.approx(1.201)
    assert node_cpu.longest_silence(received, 11.2185, 100.0) == 0.0  # (fewer than two in the window)
    res = {**_fake("winch_state"), "unaccounted": 5, "missing": [(3, 3), (7, 9)], "cable_states_in_bag": 5000,
           "probe_longest_silence_ms": 1200.0}
    rows = {what: value for _, what, value in node_cpu.rows(res)}
    assert rows["sequences the probe never received (first ranges); CableStates in the bag; the probe's longest "
                "silence in the window"] == "3, 7-9; 5000; 1200 ms"
    assert not any("never received" in what for _, what, _ in node_cpu.rows(_fake("winch_state")))


def test_the_probe_gets_the_cable_states_published_before_it_was_matched(rclpy_context) -> None:
    """The certifier's cable_state publisher is TRANSIENT_LOCAL: a probe matched late (DDS
    matches some time after the graph shows both) still gets what was published before."""
    import rclpy

    from cdpr_monitor.nodes import common
    from cdpr_msgs.msg import CableState
    from cdpr_tools.bench_nodes import Probe

    pub_node = rclpy.create_node("early_certifier", context=rclpy_context)
    pub = pub_node.create_publisher(CableState, common.TOPIC_CABLE_STATE, common.latched_qos(common.STREAM_DEPTH))
    for k in range(5):
        pub.publish(CableState(sequence=k))
    probe = Probe(context=rclpy_context)
    executor = common.make_executor("events", rclpy_context)
    executor.add_node(probe)
    try:
        t_end = time.monotonic() + 60.0
        while len(probe.rx_wall) < 5 and time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
        assert sorted(probe.rx_wall) == [0, 1, 2, 3, 4]
        assert probe.cable_state_writers == 1
    finally:
        executor.shutdown()
        probe.destroy_node()
        pub_node.destroy_node()


@pytest.mark.slow
@pytest.mark.parametrize("output", ["winch_state", "standard"])
def test_every_node_of_the_live_suite_is_measured(output: str) -> None:
    res = node_cpu.node_cpu(1.0, output, skip=100)
    want = {"winch_sim", "certifier", "recorder"} | ({"joint_input"} if output == "standard" else set())
    assert set(res["cpu_us_per_segment"]) == want
    # /proc counts CPU in 10 ms ticks: a node may show 0 over a short window, the certifier not
    assert all(v >= 0.0 for v in res["cpu_us_per_segment"].values()), res["cpu_us_per_segment"]
    assert res["cpu_us_per_segment"]["certifier"] > 0.0
    assert res["window_segments"] > 0 and res["suite_cores"] > 0.0
    assert res["winch_states_in_bag"] == 1000 and res["unaccounted"] == 0, res
    assert res["stop_notes"] == []  # every node process exited 0 on SIGINT
    assert res["worker_scheduling"].startswith(("SCHED_FIFO 10", "SCHED_OTHER"))
