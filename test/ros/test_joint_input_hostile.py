"""joint_input against hostile and lossy input (issue 19 item 6a): every bad command is refused
with a reason and the converter (and the node) keeps going; JointState samples lost between two
stamps are counted and no segment spans a loss (the winch model holds one command per segment).

The library part runs without DDS; the last test runs the node in its own process against a
publisher of bad commands and samples and reads its /diagnostics.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from cdpr_monitor import joint_input as ji
from cdpr_monitor import params, runner
from cdpr_monitor.winch import WinchSegment

JOINTS = tuple(f"winch_{i + 1}" for i in range(8))
SCALE = 0.0625
PERIOD = 0.001  # s, the paper case's inner period (the simulated broadcaster's)


@pytest.fixture(scope="module")
def truth() -> list[WinchSegment]:
    setup = runner.build(params.load_case(None))
    return list(setup.controller.segments(61 * setup.controller.inner_period))


def _settings(**kw: object) -> ji.JointInputSettings:
    base: dict[str, object] = {"length_scale": SCALE, "counts_per_revolution": 2.0**20,
                               "time_constant_range": (0.0045, 0.0055), "sample_period": PERIOD,
                               "max_speed": 10.0}
    base.update(kw)
    return ji.JointInputSettings.create(JOINTS, 0.005, **base)  # type: ignore[arg-type]


def _run(conv: ji.JointStateConverter, truth: list[WinchSegment], n: int, *, bad: dict[int, object] | None = None,
         skip: set[int] | None = None, velocities: bool = True) -> tuple[list[ji.Output], list[ji.Fault]]:
    """Feed ``n`` samples of ``truth`` (a command every 10th, ``bad[k]`` sent as a command right
    after the good one of sample k, samples in ``skip`` never received)."""
    sim = _settings()
    outs, faults = [], []
    for k, seg in enumerate(truth[:n]):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k % 10 == 0:
            assert conv.command(enc.command.tolist()) is None
        if bad and k in bad:
            f = conv.command(bad[k])  # type: ignore[arg-type]
            assert f is not None and f.kind == ji.COMMAND, (k, bad[k])
            faults.append(f)
        if skip and k in skip:
            continue
        out = conv.joint_state(round(seg.start * 1e9), sim.joints, enc.position.tolist(),
                               enc.velocity.tolist() if velocities else [])
        outs.append(out)
        faults.extend(out.faults)
    return outs, faults


def test_nan_command_keeps_the_completed_segments_command_count(truth: list[WinchSegment]) -> None:
    """Today: the segment completed by the sample after a NaN command came with command_count
    -1, which the node packs as uint32 (struct.error: the node died)."""
    conv = ji.JointStateConverter(_settings())
    nan = [math.nan] * 8
    outs, faults = _run(conv, truth, 30, bad={15: nan})
    assert "not finite" in faults[0].message and "winch_1" in faults[0].message
    segs = [o for o in outs if o.segment is not None]
    assert all(o.command_count >= 0 for o in segs), [(o.segment.sequence, o.command_count) for o in segs]
    # the segment from sample 14 ran with the command before the NaN one: it is complete, count 2
    by_seq = {o.segment.sequence: o.command_count for o in segs}  # type: ignore[union-attr]
    assert by_seq[14] == 2 and 15 not in by_seq and by_seq[20] == 3


@pytest.mark.parametrize(("command", "text"), [
    ([math.inf] * 8, "not finite"),
    ([-math.inf, 0, 0, 0, 0, 0, 0, 0], "not finite for joint(s) winch_1"),
    ([0.0] * 7, "7 values"),
    ([], "0 values"),
    ([0.0] * 9, "9 values"),
    ([1e300, 0, 0, 0, 0, 0, 0, 0], "above max_cable_speed 10 m/s"),
    ([0, 0, 0, 0, 0, 0, 0, 200.0], "winch_8 200 rad/s is a cable speed of 12.5 m/s"),
    ([0, 0, 0, 1.7e308, 0, 0, 0, 0], "winch_4"),
])
def test_every_bad_command_is_refused_with_a_reason(truth: list[WinchSegment], command: list[float],
                                                    text: str) -> None:
    conv = ji.JointStateConverter(_settings(length_scale=SCALE if command != [0, 0, 0, 1.7e308, 0, 0, 0, 0] else 2.0))
    if command == [0, 0, 0, 1.7e308, 0, 0, 0, 0]:  # 2 * 1.7e308 overflows to inf
        f = conv.command(command)
        assert f is not None and text in f.message and not conv.has_command
        return
    outs, faults = _run(conv, truth, 30, bad={15: command})
    assert faults and text in faults[0].message, faults[0].message
    sizes_ok = len(command) == 8
    segs = sorted(o.segment.sequence for o in outs if o.segment is not None)  # type: ignore[union-attr]
    if sizes_ok:  # no valid command from sample 15 to the next good one (20): 15..19 skipped
        assert segs == [*range(15), *range(20, 29)]
        assert [f.sample for f in faults if f.kind == ji.NO_COMMAND] == list(range(15, 20))
    else:  # refused, the previous one stays in force
        assert segs == list(range(29))


def test_lost_samples_are_counted_and_no_segment_spans_them(truth: list[WinchSegment]) -> None:
    """Samples 11..13 never arrive (lost in DDS): the segment 10 -> 14 is refused, 3 samples
    counted lost; the default max_duration is 1.5 x the sample period."""
    st = _settings()
    assert st.max_duration == pytest.approx(1.5 * PERIOD)
    conv = ji.JointStateConverter(st)
    outs, faults = _run(conv, truth, 40, skip={11, 12, 13, 30})
    assert conv.samples_lost == 4
    dur = [f for f in faults if f.kind == ji.DURATION]
    assert [f.sample for f in dur] == [10, 26], dur  # sample 14 took number 11, sample 31 number 27
    assert "about 3 sample(s) of 0.001 s lost" in dur[0].message
    assert "about 1 sample(s)" in dur[1].message
    segs = [o.segment for o in outs if o.segment is not None]
    assert all(s.duration <= 1.5 * PERIOD for s in segs)  # type: ignore[union-attr]
    assert [s.sequence for s in segs] == [*range(10), *range(11, 26), *range(27, 35)]  # type: ignore[union-attr]


def test_no_velocity_estimate_across_a_loss(truth: list[WinchSegment]) -> None:
    """Without velocities in the JointStates the velocity at a sample is estimated from the
    previous one and the command between: not across lost samples (the command may have
    changed); the segment from the sample after the loss waits for the next estimate."""
    conv = ji.JointStateConverter(_settings(counts_per_revolution=2.0**22))
    outs, faults = _run(conv, truth, 30, skip={15}, velocities=False)
    assert conv.samples_lost == 1
    kinds = [(f.kind, f.sample) for f in faults]
    assert (ji.DURATION, 14) in kinds and (ji.NO_VELOCITY, 15) in kinds, kinds
    segs = [o.segment.sequence for o in outs if o.segment is not None]  # type: ignore[union-attr]
    assert 14 not in segs and 15 not in segs and 16 in segs


def test_no_limit_and_explicit_limit() -> None:
    assert _settings(sample_period=0.0).max_duration == 0.0  # nothing known: no limit
    assert _settings(max_duration=0.01).max_duration == 0.01
    assert _settings(max_duration=0.0).max_duration == 0.0  # explicitly none
    with pytest.raises(ji.JointInputError, match="sample_period"):
        _settings(sample_period=-1.0)
    with pytest.raises(ji.JointInputError, match="max_cable_speed"):
        _settings(max_speed=math.nan)


def test_out_of_range_positions_are_refused(truth: list[WinchSegment]) -> None:
    conv = ji.JointStateConverter(_settings(length_scale=4.0))
    conv.command([0.0] * 8)
    out = conv.joint_state(0, JOINTS, [1e308] + [0.0] * 7, [0.0] * 8)
    assert out.faults[0].kind == ji.SAMPLE and "winch_1 out of range" in out.faults[0].message
    out = conv.joint_state(1_000_000, JOINTS, [0.0] * 8, [0.0] * 7 + [1e308])
    assert out.faults[0].kind == ji.SAMPLE and "velocity of winch_8 out of range" in out.faults[0].message


# --------------------------------------------------------------------------- the node, a hostile publisher


@pytest.mark.ros
@pytest.mark.slow
def test_node_survives_a_hostile_publisher(venv_dir: Path, tmp_path: Path) -> None:
    """joint_input in its own process (today it exits 1 on the first NaN command): NaN, inf,
    huge, empty and wrong-size commands and lossy, NaN and huge JointStates; it keeps running,
    /diagnostics counts every refused command, the lost samples, and it still converts good
    input afterwards (segments on winch_state)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from cdpr_monitor.nodes import common
    from cdpr_msgs.msg import WinchState

    log = open(tmp_path / "joint_input.log", "w")  # noqa: SIM115
    proc = subprocess.Popen([str(venv_dir / "bin" / "cdpr-run"), "joint_input", "--ros-args",
                             "-p", "wait_for_certifiers:=0", "-p", "diagnostics_period:=0.2",
                             "-p", "bounds:=false", "-p", "counts_per_revolution:=[0.0]"],
                            stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ), start_new_session=True)
    ctx = Context()
    rclpy.init(context=ctx)
    node = Node("hostile_robot", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    diags: list[dict[str, str]] = []
    winch: list[WinchState] = []

    def on_diag(msg: DiagnosticArray) -> None:
        for s in msg.status:
            if "joint input" in s.name:
                diags.append({kv.key: kv.value for kv in s.values} | {"_message": s.message})

    qos = common.stream_qos()
    node.create_subscription(DiagnosticArray, common.TOPIC_DIAGNOSTICS, on_diag, qos)
    node.create_subscription(WinchState, common.TOPIC_WINCH_STATE, winch.append, qos)
    js_pub = node.create_publisher(JointState, common.TOPIC_JOINT_STATES, qos)
    cmd_pub = node.create_publisher(Float64MultiArray, common.TOPIC_COMMANDS, qos)

    def spin_until(cond, timeout: float, what: str) -> None:  # type: ignore[no-untyped-def]
        t_end = time.monotonic() + timeout
        while not cond():
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > t_end:
                log.flush()
                raise AssertionError(f"timed out after {timeout} s waiting for {what}; log: "
                                     + (tmp_path / "joint_input.log").read_text()[-3000:])

    try:
        spin_until(lambda: diags and js_pub.get_subscription_count() and cmd_pub.get_subscription_count()
                   and node.count_publishers(common.TOPIC_WINCH_STATE), 120.0, "joint_input up and matched")
        sim = _settings(counts_per_revolution=0.0)
        setup = runner.build(params.load_case(None))
        segs = list(setup.controller.segments(0.1))
        bad_commands = [[math.nan] * 8, [math.inf] * 8, [1e300] * 8, [], [0.0] * 3, [-math.inf] + [0.0] * 7]
        sent = 0
        for k, seg in enumerate(segs[:81]):
            enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
            if k % 10 == 0:
                cmd_pub.publish(Float64MultiArray(data=enc.command.tolist()))
            if k in (12, 22, 32, 42, 52, 62):
                cmd_pub.publish(Float64MultiArray(data=bad_commands[(k - 12) // 10]))
            if k in (45, 46, 47):
                continue  # lost
            pos = enc.position.tolist()
            if k == 55:
                pos[2] = math.nan
            if k == 56:
                pos[3] = math.inf
            msg = JointState(name=list(sim.joints), position=pos, velocity=enc.velocity.tolist())
            msg.header.stamp = common.stamp(seg.start)
            js_pub.publish(msg)
            sent += 1
            time.sleep(0.002)  # the scenario, not a wait: a sample stream at about 500 Hz
            ex.spin_once(timeout_sec=0.0)
        spin_until(lambda: diags and int(diags[-1].get("samples_received", 0)) == sent
                   and int(diags[-1].get("faults_command", 0)) == 6, 60.0, "every sample and fault counted")
        assert proc.poll() is None, "joint_input exited"
        d = diags[-1]
        assert d["samples_lost"] == "3", d
        assert d["faults_sample"] == "2", d
        assert int(d["faults_duration"]) >= 1, d
        assert d["max_segment_duration_s"] == "0.0015", d
        spin_until(lambda: len(winch) > 30, 30.0, "segments of the good input")
        assert all(m.segment_duration <= 0.0015 for m in winch)
        # after the last bad command (k = 62) the good command of k = 70 is in force again
        spin_until(lambda: any(m.sequence >= 75 for m in winch), 30.0, "segments after the bad commands")
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        alive = proc.poll() is None
        if alive:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10)
        log.close()
    assert alive
    text = (tmp_path / "joint_input.log").read_text()
    assert "command not finite for joint(s) winch_1" in text, text[-3000:]  # logged (the first of a kind at once)
    assert "Traceback" not in text, text[-3000:]
