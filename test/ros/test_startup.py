"""The node suite as separate processes, as a user starts it: every start order, Ctrl-C to the
process group (then a second SIGINT, as ``ros2 launch`` sends), SIGTERM; the bag is then read.

Each test starts ``cdpr-run certifier``, ``cdpr-run recorder`` and ``cdpr-run winch_sim`` (the
kernel is loaded from numba's cache, compiled by scripts/setup.sh).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from cdpr_monitor import bagio
from cdpr_monitor.certify import Status
from cdpr_monitor.nodes import common
from helpers.procs import FakeNode, Proc, stop_in_order
from helpers.procs import bag_checks as _bag_checks
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros

N = 100  # segments (0.1 s simulated: both configuration changes of the paper case)


def _start(venv_dir: Path, tmp_path: Path, which: str, bag: Path, winch_args: list[str],
           group: int | None = None) -> Proc:
    log = tmp_path / f"{which}.log"
    if which == "certifier":
        return Proc(venv_dir, log, "certifier", group=group)
    if which == "recorder":
        return Proc(venv_dir, log, "recorder", "-o", str(bag), group=group)
    return Proc(venv_dir, log, "winch_sim", *winch_args, group=group)


ORDERS = [
    ("certifier", "recorder", "winch_sim"),
    ("winch_sim", "recorder", "certifier"),  # certifier last
    ("recorder", "winch_sim", "certifier"),  # recorder first
    ("winch_sim", "certifier", "recorder"),  # recorder last
    ("certifier", "winch_sim", "recorder"),
]


@pytest.mark.parametrize(("order", "rate"), [*((o, 0.0) for o in ORDERS), (ORDERS[1], 1.0), (ORDERS[3], 1.0)],
                         ids=[*("-".join(o) + "-flow" for o in ORDERS), "-".join(ORDERS[1]) + "-realtime",
                              "-".join(ORDERS[3]) + "-realtime"])
@pytest.mark.slow
def test_every_start_order_certifies_from_segment_0(tmp_path: Path, venv_dir: Path, order: tuple[str, ...],
                                                    rate: float) -> None:
    """With the defaults (as ``ros2 run`` one node at a time): winch_sim waits for a ready
    certifier and a ready recorder (wait_for_recorder), and exits by itself at the end of its run."""
    bag = tmp_path / "bag"
    winch_args = ["--ros-args", "-p", f"duration:={N / 1000}", "-p", f"rate:={rate}",
                  "-p", f"max_in_flight:={8 if rate == 0 else 0}"]
    procs: dict[str, Proc] = {}
    try:
        for which in order:
            procs[which] = _start(venv_dir, tmp_path, which, bag, winch_args)
            if which == "winch_sim" and which != order[-1]:
                procs[which].wait_for_text("waiting", 60.0)  # it is up and waits (logged every 5 s)
            else:
                time.sleep(1.0)  # the scenario, not a wait: the next one starts while this one is still starting
        assert procs["winch_sim"].wait(180.0) == 0, procs["winch_sim"].text()
        # the winch exits once its readers acknowledged everything (common.flush_publishers);
        # the certifier, stopped first, likewise waits for the recorder's acknowledgements
        stop_in_order(procs, ("certifier", "recorder"))
    finally:
        for p in procs.values():
            p.kill()
    for p in procs.values():
        assert "Traceback" not in p.text(), p.text()
    by_topic = _bag_checks(bag)
    assert [m.sequence for m in by_topic["/winch_state"]] == list(range(N))
    states = by_topic["/cable_state"]
    assert [m.sequence for m in states] == list(range(N))
    assert all(m.status == Status.FEASIBLE for m in states), [(m.sequence, m.status) for m in states][:5]
    assert len(by_topic["/configuration_change"]) == 2
    assert [m.last_segment for m in by_topic["/winch_state"]] == [False] * (N - 1) + [True]
    # the certifier's "run complete" (published at once) is in the bag too
    assert any(st.message.startswith("run complete") for d in by_topic["/diagnostics"] for st in d.status)


def _recorded(bag: Path, topic: str) -> int:
    """Messages on ``topic`` in the complete chunks of the bag being written."""
    return sum(1 for r in bagio.iter_raw(bag, []) if r.topic == topic) if bagio.mcap_files(bag) else 0


def wait_recorded(bag: Path, n: int, proc: Proc) -> None:
    """Until the recorder's bag holds ``n`` winch_states (a condition, not a time: on a loaded
    machine the first second of a run may record far fewer)."""
    def recorded() -> bool:
        assert proc.p.poll() is None, f"{proc.exe} exited ({proc.p.returncode}):\n{proc.text()}"
        return _recorded(bag, "/winch_state") >= n

    wait_for(recorded, 300.0, f"{n} winch_state recorded", interval=0.2)


def _suite_in_one_group(tmp_path: Path, venv_dir: Path, bag: Path) -> tuple[list[Proc], int]:
    """The three nodes in one process group (as a terminal's foreground job), the winch in real
    time for 60 s; returns once the recorder has written 600 winch_states."""
    first = _start(venv_dir, tmp_path, "certifier", bag, [], group=0)
    group = os.getpgid(first.pid)
    rec = _start(venv_dir, tmp_path, "recorder", bag, [], group=group)
    sim = _start(venv_dir, tmp_path, "winch_sim", bag, ["--ros-args", "-p", "duration:=60", "-p", "rate:=1",
                                                       "-p", "max_in_flight:=0", "-p", "wait_for_recorder:=true"],
                 group=group)
    sim.wait_for_text("starting", 120.0)
    wait_recorded(bag, 600, rec)
    return [first, rec, sim], group


def _more_sigints(procs: list[Proc], timeout: float = 30.0) -> None:
    """A SIGINT to each process still running every 20 ms until all have exited: the close and
    the interpreter's exit must not be interruptible (ros2 launch sends one more; an impatient
    user several)."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end and any(p.p.poll() is None for p in procs):
        time.sleep(0.02)  # the scenario, not a wait: one more SIGINT every 20 ms
        for p in procs:
            if p.p.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(p.pid, signal.SIGINT)


@pytest.mark.slow
def test_ctrl_c_to_the_process_group_then_a_second_sigint(tmp_path: Path, venv_dir: Path) -> None:
    bag = tmp_path / "bag"
    procs, group = _suite_in_one_group(tmp_path, venv_dir, bag)
    try:
        os.killpg(group, signal.SIGINT)  # the terminal's Ctrl-C
        _more_sigints(procs)  # what ros2 launch sends each process next, and more, until they exit
        codes = [p.wait(30.0) for p in procs]
    finally:
        for p in procs:
            p.kill()
    for p in procs:
        assert "Traceback" not in p.text() and "RCLError" not in p.text(), p.text()
    assert codes == [0, 0, 0], [p.text() for p in procs]
    by_topic = _bag_checks(bag)
    seqs = [m.sequence for m in by_topic["/winch_state"]]
    assert seqs == list(range(len(seqs))) and len(seqs) > 500


@pytest.mark.slow
def test_sigterm_leaves_a_complete_bag_and_no_traceback(tmp_path: Path, venv_dir: Path) -> None:
    bag = tmp_path / "bag"
    procs, group = _suite_in_one_group(tmp_path, venv_dir, bag)
    try:
        os.killpg(group, signal.SIGTERM)
        codes = [p.wait(30.0) for p in procs]
    finally:
        for p in procs:
            p.kill()
    for p in procs:
        assert "Traceback" not in p.text() and "RCLError" not in p.text(), p.text()
    assert codes == [0, 0, 0], [p.text() for p in procs]
    by_topic = _bag_checks(bag)
    assert len(by_topic["/winch_state"]) > 500


@pytest.mark.slow
def test_bringup_ctrl_c_twice(tmp_path: Path, venv_dir: Path) -> None:
    bag = tmp_path / "bag"
    p = Proc(venv_dir, tmp_path / "bringup.log", "bringup", "--duration", "60", "--rate", "1",
             "--max-in-flight", "0", "--bag", str(bag), "--no-table", group=0)
    try:
        p.wait_for_text("starting", 120.0)
        wait_recorded(bag, 600, p)
        os.killpg(p.pid, signal.SIGINT)
        _more_sigints([p])
        assert p.wait(30.0) == 128 + signal.SIGINT, p.text()
    finally:
        p.kill()
    assert "Traceback" not in p.text(), p.text()
    assert "[bringup] bag" in p.text()
    by_topic = _bag_checks(bag)
    seqs = [m.sequence for m in by_topic["/winch_state"]]
    assert seqs == list(range(len(seqs))) and len(seqs) > 500


def test_first_start_does_not_compile(venv_dir: Path) -> None:
    """scripts/setup.sh left the whole certifier kernel in numba's cache, and the compiled run of
    offline tracking (fastrun)."""
    out = subprocess.run(
        [str(venv_dir / "bin" / "python"), "-c",
         "from cdpr_monitor.nodes.certifier import warm_kernel; print('compiled', warm_kernel(offline=True)[1])"],
        capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert out.returncode == 0, out.stderr
    assert "compiled 0" in out.stdout, out.stdout + "(run scripts/setup.sh: it compiles the kernel)"


def test_winch_waits_for_a_ready_matched_living_certifier(rclpy_context: object) -> None:
    """What winch_sim's start waits for, without the real nodes: a subscriber is not enough (the
    recorder's was, before), nor a certifier whose winch_state subscription is not matched yet,
    nor one that is gone."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from cdpr_monitor.nodes.winch_sim import WinchSim

    sim = WinchSim(context=rclpy_context, parameter_overrides=[Parameter("start_delay", value=60.0),
                                                               Parameter("wait_for_recorder", value=True)])
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(sim)
    fakes: list[FakeNode] = []

    def spin_until(cond: Callable[[], bool], what: str) -> None:
        def step() -> bool:
            executor.spin_once(timeout_sec=0.02)
            return cond()
        wait_for(step, 60.0, what)

    try:
        assert "1 ready certifier(s) (have 0)" in sim.waiting_for()
        rec = FakeNode(rclpy_context, "fake_recorder", common.ROLE_RECORDER, {"winch_state": 1, "cable_state": 1},
                       False)
        fakes.append(rec)
        spin_until(lambda: "/fake_recorder" in sim.ready_nodes, "the recorder's ready message")
        assert "1 ready certifier(s) (have 0)" in sim.waiting_for()  # a recorder is not a certifier
        unmatched = FakeNode(rclpy_context, "fake_certifier", common.ROLE_CERTIFIER, {"winch_state": 0}, True)
        fakes.append(unmatched)
        spin_until(lambda: "/fake_certifier" in sim.ready_nodes, "the certifier's ready message")
        assert "1 ready certifier(s) (have 0)" in sim.waiting_for()  # its subscription is not matched
        unmatched.node.destroy_node()
        fakes.remove(unmatched)
        good = FakeNode(rclpy_context, "fake_certifier2", common.ROLE_CERTIFIER, {"winch_state": 1}, True)
        fakes.append(good)
        spin_until(lambda: sim.waiting_for() == "", "nothing to wait for")
        assert sim.started_at is None  # start_delay 60 s
        good.node.destroy_node()
        fakes.remove(good)
        spin_until(lambda: "1 ready certifier(s) (have 0)" in sim.waiting_for(), "the certifier gone")
    finally:
        for f in fakes:
            f.node.destroy_node()
        sim.destroy_node()


def test_warm_kernel_covers_the_five_cable_kernel(venv_dir: Path) -> None:
    """After warm_kernel (what the certifier runs at start and scripts/setup.sh runs once), a
    5-cable certification (II-E) compiles nothing: the first 5-cable configuration of a live
    run must not stall the certifier while numba compiles."""
    code = textwrap.dedent("""
        from cdpr_monitor import fastcert, params, runner
        from cdpr_monitor.nodes.certifier import warm_kernel
        warm_kernel()
        assert fastcert._kernel.signatures, "the kernel was not loaded"
        misses = sum(fastcert._kernel.stats.cache_misses.values())
        s = runner.build(params.load_case("params/case_paper_high_gain.yaml"))
        for seg in s.controller.segments(1.6):  # its first 5-cable stretch is at 1.554 s
            s.tracker.process(seg)
        after = sum(fastcert._kernel.stats.cache_misses.values())
        print("compiled during the run:", after - misses)
        assert after == misses
    """)
    out = subprocess.run([str(venv_dir / "bin" / "python"), "-c", code], capture_output=True, text=True,
                         timeout=600, env=dict(os.environ))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "compiled during the run: 0" in out.stdout
