"""Smoke test of the benchmark code (cdpr_tools.benchmarks, scripts/bench.sh) with tiny
durations: the table is produced with every part; no speed is checked (benchmarks print
figures, they are not timed tests)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cdpr_monitor import params, runner
from cdpr_tools import benchmarks
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("case, cables", benchmarks.SCALING_CASES)
def test_scaling_cases_start_in_a_configuration_the_tracker_acquires(repo_root, case, cables) -> None:
    c = params.load_case(repo_root / case)
    assert c.robot.n_cables == cables
    setup = runner.build(c)
    seg = next(iter(setup.controller.segments(0.001)))
    want = setup.tracker.taut
    setup.tracker.taut = None
    assert setup.tracker.acquire(seg, 0.0) == want


@pytest.mark.slow
def test_bench_table_is_produced(capsys) -> None:
    assert benchmarks.main([
        "--duration", "0.01", "--lengths", "0.005,0.01", "--scaling-duration", "0.005", "--five-cable-duration", "0.01",
        "--suite-duration", "0.05", "--load-seconds", "0.3", "--catch-up", "20", "--no-warm-up",
        "--rest-duration", "0.01", "--measured-duration", "0.01", "--quiet", "--json",
    ]) == 0
    out = capsys.readouterr().out
    table, _, js = out.partition("\n{")
    for needle in ("cores (nproc", "commands:", "(a) offline", "real-time factor", "(b) node suite",
                   "end-to-end", "unaccounted segments", "extra subscriber on cable_state",
                   "(c) recorder load test", "messages/s",
                   "(d) cables", "12 cables", "(d) trajectory length", "cdpr-monitor bench --duration",
                   "(e) paper case held at rest", "UNCERTAIN + FAILED share", "(f) hostile segment",
                   "commanded 1e6 m/s", "(g) 5-cable stretches", "UNCERTAIN + FAILED", "(h) Tracker.acquire",
                   "(i) measured inputs (bounds LE,VE,SPREAD = 1e-09,2e-06,0.05)", "cost vs (a)",
                   "(i) one compiled certification", "--bounds 1e-6,2e-3,0.05"):
        assert needle in table, needle
    res = json.loads("{" + js)
    for key in ("suite", "suite_processes"):
        assert res[key]["segments_published"] == 50, key
        assert res[key]["cable_states_received"] + res[key]["dropped_segments"] == 50, key
        assert res[key]["stop_notes"] == [], key  # every node process exited 0 on SIGINT
        assert res[key]["machine_watch_samples"] > 0, key
        assert res[key]["certifier_worker_scheduling"].startswith(("SCHED_FIFO 10", "SCHED_OTHER")), key
    assert "late wake-ups of a 1 ms sleeper" in table and "worker_scheduling" in table
    assert "one process per node" in table
    assert [s["cables"] for s in res["scaling"]] == [6, 7, 8, 12]
    assert [a["cables"] for a in res["acquisition"]] == [6, 7, 8, 12]
    assert all(0 < a["certifications"] <= a["limit"] for a in res["acquisition"])
    assert res["offline"]["segments"] == 10
    assert all(h["work"] <= h["bound"] for h in res["hostile"]) and len(res["hostile"]) == 4
    assert sum(res["recorder_load"]["in_bag"].values()) > 0


def test_seven_cable_robot_acquires_at_the_home_pose(repo_root) -> None:
    import numpy as np

    from cdpr_monitor import winch
    from cdpr_monitor.kinematics import inverse_kinematics, unknowns_from_pose

    setup = runner.build(params.load_case(repo_root / "params/case_cogiro7.yaml"))
    p, rot = np.array([0.0, 0.0, 2.0]), np.eye(3)
    rho = inverse_kinematics(setup.model, p, rot).copy()
    rho[5] += 0.05  # cable 6 slack
    seg = winch.WinchSegment(0, start=0.0, duration=0.001, time_constant=0.005, length=rho,
                             velocity=np.zeros(7), commanded=np.zeros(7))
    setup.tracker.taut = None
    setup.tracker.guess = unknowns_from_pose(setup.model, p, rot)
    assert setup.tracker.acquire(seg, 0.0) == (0, 1, 2, 3, 4, 6)


def _run(p99: float, worst: float, late: int) -> dict:
    return {"e2e_latency_p50_ms": 0.8, "e2e_latency_p99_ms": p99, "dropped_segments": 0, "simulated_seconds": 3.0,
            "machine_late_wakeups": late, "machine_worst_wakeup_ms": worst, "machine_stall_steal_ms": 0.0}


def test_repeated_suite_runs_are_judged_with_the_machine_watch() -> None:
    """--suite-runs: one row per figure with every run; a run whose watch woke up more than
    DISTURBED_MS late is named disturbed and left out of the undisturbed count."""
    runs = [_run(3.0, 0.0, 0), _run(12.0, 0.0, 0), _run(70.0, 150.0, 2), _run(4.0, 6.0, 1)]
    res = {"scaling": [], "lengths": [], "suite_processes_runs": runs}
    rows = {what: value for _, what, value in benchmarks.table_rows(res)}
    assert rows["end-to-end p99 per run"] == "3.0, 12.0, 70.0, 4.0 ms"
    machine = rows["machine per run (late wake-ups > 5 ms of a 1 ms sleeper)"].split("; ")
    assert machine[0] == "none" and machine[1] == "none"
    assert machine[2].endswith("(disturbed)") and "worst 150.0 ms" in machine[2]
    assert "worst 6.0 ms" in machine[3] and "disturbed" not in machine[3]
    assert rows["p99 <= 10 ms: runs (of the undisturbed runs)"] == "2 of 4 (2 of 3)"


def test_machine_watch_reports_late_wake_ups() -> None:
    """The watch process runs, counts its 1 ms sleeps and gives the late ones in a window."""
    import time

    watch = benchmarks.MachineWatch()
    time.sleep(0.3)  # the scenario, not a wait: the watch watches 0.3 s
    got = watch.stop()
    assert got["samples"] > 50 and got["worst_ms"] >= 0.0
    fake = {"late": [(10.0, 7.5, 0.0), (20.0, 30.0, 10.0)]}
    assert benchmarks.stalls_during(fake, 15.0, 25.0) == [(20.0, 30.0, 10.0)]


def _cpu_ticks(pid: int) -> int:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime + stime


def test_cpu_hogs_burn_during_the_block_and_are_gone_after() -> None:
    """--cpu-hogs N (issue 23 item 4's busy machine): N processes that burn CPU while the suite
    parts run, killed and reaped after them."""
    with benchmarks.cpu_hogs(2) as pids:
        assert len(set(pids)) == 2
        for pid in pids:
            wait_for(lambda pid=pid: _cpu_ticks(pid) >= 5, 60.0, f"CPU-bound process {pid} to burn 50 ms")
    assert not [pid for pid in pids if Path(f"/proc/{pid}").exists()]
    with benchmarks.cpu_hogs(0) as none:
        assert none == []
