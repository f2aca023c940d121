"""cdpr_monitor.joint_input without DDS: JointState samples and velocity commands of a
ros2_control robot -> bounded WinchSegments, against the paper case's simulated winches.

The truth is the controller's exact segments (``runner.build(case).controller``); the inputs are
what ``joint_input.encode`` makes of them (quantised encoder positions, velocities, commands);
every produced segment's bounds must contain the true start state, and every true length of
the segment must lie within what the bounded model allows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdpr_monitor import joint_input as ji
from cdpr_monitor import params, runner
from cdpr_monitor.winch import WinchSegment

N_SEG = 120  # 0.12 s: the first configuration change (0.0934 s) is inside
JOINTS = tuple(f"winch_{i + 1}" for i in range(8))
SCALE = 0.0625  # m/rad, a drum radius that is a power of two: commands convert exactly


@pytest.fixture(scope="module")
def truth() -> list[WinchSegment]:
    """The exact segments of the paper case, plus one more (its start = the last one's end)."""
    setup = runner.build(params.load_case(None))
    return list(setup.controller.segments((N_SEG + 1) * setup.controller.inner_period))


def _settings(**kw: object) -> ji.JointInputSettings:
    base: dict[str, object] = {"length_scale": SCALE, "length_offset": 0.0, "counts_per_revolution": 2.0**20,
                               "time_constant_range": (0.0045, 0.0055)}
    base.update(kw)
    return ji.JointInputSettings.create(JOINTS, 0.005, **base)  # type: ignore[arg-type]


def _feed(conv: ji.JointStateConverter, truth: list[WinchSegment], sim: ji.JointInputSettings,
          n: int = N_SEG + 1, *, velocities: bool = True, permute: bool = False, extra: bool = False,
          inputs: list | None = None) -> tuple[list[WinchSegment], list[ji.Fault]]:
    """What a ros2_control robot would publish for ``truth`` (the command of each outer update
    received before the sample of that update), fed to ``conv``."""
    rng = np.random.default_rng(7)
    segs, faults = [], []
    for k, seg in enumerate(truth[:n]):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k % 10 == 0:
            f = conv.command(enc.command.tolist())
            if f is not None:
                faults.append(f)
        names, pos, vel = list(sim.joints), enc.position.tolist(), enc.velocity.tolist()
        if extra:
            names, pos, vel = ["gripper", *names], [0.3, *pos], [0.0, *vel]
        if permute:
            p = rng.permutation(len(names))
            names, pos, vel = [names[i] for i in p], [pos[i] for i in p], [vel[i] for i in p]
        if inputs is not None:
            inputs.append((names, pos, vel))
        out = conv.joint_state(k * 1_000_000, names, pos, vel if velocities else [])
        faults.extend(out.faults)
        if out.segment is not None:
            segs.append(out.segment)
    return segs, faults


def _model_range(seg: WinchSegment, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest rho(s) of the bounded model (rho is linear in rho0 and V0 and
    monotone in psi, hence in t_a: its extremes are at the corners)."""
    le, ve = seg.errors()
    vals = []
    for t in (seg.time_constant_min, seg.time_constant_max):
        psi = s - t * (-math.expm1(-s / t))
        for v in (seg.velocity - ve, seg.velocity + ve):
            vals.append(v * s + (seg.commanded - v) * psi)
    arr = np.stack(vals)
    return seg.length - le + arr.min(axis=0), seg.length + le + arr.max(axis=0)


def _check_contains(segs: list[WinchSegment], truth: list[WinchSegment]) -> None:
    for seg in segs:
        true = truth[seg.sequence]
        assert seg.bounded
        le, ve = seg.errors()
        assert np.all(np.abs(true.length - seg.length) <= le), seg.sequence
        assert np.all(np.abs(true.velocity - seg.velocity) <= ve), seg.sequence
        assert np.array_equal(seg.commanded, true.commanded), seg.sequence
        assert seg.time_constant_min <= true.time_constant <= seg.time_constant_max
        assert abs(seg.start - true.start) < 1e-15 and abs(seg.duration - true.duration) < 1e-15
        for frac in (0.0, 0.25, 0.5, 0.75, 1.0):
            lo, hi = _model_range(seg, frac * seg.duration)
            rho = true.length_at(frac * true.duration)
            slack = 1e-15 * np.abs(rho)  # the float evaluation of both sides
            assert np.all(lo - slack <= rho) and np.all(rho <= hi + slack), (seg.sequence, frac)


def test_true_lengths_inside_the_produced_bounds(truth: list[WinchSegment]) -> None:
    sim = _settings()
    conv = ji.JointStateConverter(sim)
    segs, faults = _feed(conv, truth, sim)
    assert faults == []
    assert [s.sequence for s in segs] == list(range(N_SEG))
    _check_contains(segs, truth)
    quantum = SCALE * 2 * math.pi / 2**20
    le = segs[5].errors()[0]
    assert np.all(le >= quantum) and np.all(le < 1.01 * quantum)  # one count, plus a rounding margin
    assert segs[5].time_constant_range == (0.0045, 0.0055)


@pytest.mark.parametrize("cpr", [2.0**12, 2.0**16, 3600.0])
def test_quantisation(truth: list[WinchSegment], cpr: float) -> None:
    """Lengths are whole encoder counts; a coarse encoder widens the bounds and still contains
    the truth; a ceiling encoder (the count above) is covered by the one-count error too."""
    sim = _settings(counts_per_revolution=cpr)
    segs, faults = _feed(ji.JointStateConverter(sim), truth, sim)
    assert faults == [] and len(segs) == N_SEG
    _check_contains(segs, truth)
    per_count = 2 * math.pi / cpr
    counts = segs[3].length / SCALE / per_count
    assert np.allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    assert np.all(segs[3].errors()[0] >= SCALE * per_count)
    for seg in segs:  # the count above the truth (ceil): within the one-count error too
        true = truth[seg.sequence]
        ceil = np.ceil(true.length / SCALE / per_count) * per_count * SCALE
        assert np.all(np.abs(ceil - true.length) <= seg.errors()[0])
    # half a count would not do: the truncation error exceeds it somewhere
    err = max(float(np.max(np.abs(truth[s.sequence].length - s.length))) for s in segs)
    assert err > 0.5 * SCALE * per_count


def test_joint_order_and_extra_joints_do_not_matter(truth: list[WinchSegment]) -> None:
    sim = _settings()
    plain, _ = _feed(ji.JointStateConverter(sim), truth, sim, 40)
    mixed, faults = _feed(ji.JointStateConverter(sim), truth, sim, 40, permute=True, extra=True)
    assert faults == [] and len(plain) == len(mixed) == 39
    for a, b in zip(plain, mixed, strict=True):
        assert np.array_equal(a.packed, b.packed) and np.array_equal(a.errors()[0], b.errors()[0])


def test_command_joint_order_is_the_controllers(truth: list[WinchSegment]) -> None:
    """The velocity controller lists its joints in another order (and one more joint)."""
    order = ("gripper", *reversed(JOINTS))
    sim = _settings(command_joints=order)
    segs, faults = _feed(ji.JointStateConverter(sim), truth, sim, 30)
    assert faults == [] and len(segs) == 29
    _check_contains(segs, truth)
    enc = ji.encode(sim, truth[0].length, truth[0].velocity, truth[0].commanded)
    assert enc.command[0] == 0.0 and enc.command[1] == truth[0].commanded[7] / SCALE


def _run_with(truth: list[WinchSegment], sim: ji.JointInputSettings, change: object, n: int = 30
              ) -> tuple[list[WinchSegment], list[ji.Fault]]:
    """Feed the samples, letting ``change(k, names, pos, vel)`` alter sample k (return None to
    leave it, or the sample to send)."""
    conv = ji.JointStateConverter(sim)
    segs, faults = [], []
    for k, seg in enumerate(truth[:n]):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k % 10 == 0:
            f = conv.command(enc.command.tolist())
            assert f is None
        sample = (k * 1_000_000, list(sim.joints), enc.position.tolist(), enc.velocity.tolist())
        sample = change(k, *sample) or sample  # type: ignore[operator]
        out = conv.joint_state(*sample)
        faults.extend(out.faults)
        if out.segment is not None:
            segs.append(out.segment)
    return segs, faults


@pytest.mark.parametrize("fault", ["missing", "nan_position", "nan_velocity", "short_position", "short_velocity",
                                   "repeated_name"])
def test_bad_sample_leaves_a_gap(truth: list[WinchSegment], fault: str) -> None:
    sim = _settings()

    def change(k: int, stamp: int, names: list, pos: list, vel: list) -> tuple | None:
        if k != 12:
            return None
        if fault == "missing":
            return stamp, names[:3] + names[4:], pos[:3] + pos[4:], vel[:3] + vel[4:]
        if fault == "nan_position":
            pos[5] = math.nan
        elif fault == "nan_velocity":
            vel[2] = math.inf
        elif fault == "short_position":
            pos = pos[:-1]
        elif fault == "short_velocity":
            vel = vel[:-1]
        else:
            names = [names[0], *names[:-1]]
        return stamp, names, pos, vel

    segs, faults = _run_with(truth, sim, change)
    assert [s.sequence for s in segs] == [*range(11), *range(13, 29)]  # 11 and 12 need sample 12
    assert [f.kind for f in faults] == [ji.SAMPLE] and faults[0].sample == 12
    want = {"missing": "winch_4 missing", "nan_position": "position of winch_6 not finite",
            "nan_velocity": "velocity of winch_3 not finite", "short_position": "7 positions for 8 names",
            "short_velocity": "7 velocities for 8 names", "repeated_name": "joint names repeat"}[fault]
    assert want in faults[0].message and "segments 11..12 skipped" in faults[0].message
    _check_contains(segs, truth)


def test_non_monotonic_stamps_are_ignored(truth: list[WinchSegment]) -> None:
    sim = _settings()
    conv = ji.JointStateConverter(sim)
    segs, kinds = [], []
    order = [0, 1, 2, 2, 3, 1, 4, 5]  # a repeated sample, then one from the past
    for k in order:
        seg = truth[k]
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k == 0:
            conv.command(enc.command.tolist())
        out = conv.joint_state(k * 1_000_000, sim.joints, enc.position.tolist(), enc.velocity.tolist())
        kinds += [f.kind for f in out.faults]
        if out.segment is not None:
            segs.append(out.segment)
    assert kinds == [ji.STAMP, ji.STAMP]
    assert [s.sequence for s in segs] == [0, 1, 2, 3, 4] and conv.samples == 6
    _check_contains(segs, truth)


def test_command_of_the_wrong_size_keeps_the_previous_one(truth: list[WinchSegment]) -> None:
    sim = _settings()
    conv = ji.JointStateConverter(sim)
    segs, faults = [], []
    for k, seg in enumerate(truth[:25]):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k % 10 == 0:
            assert conv.command(enc.command.tolist()) is None
        if k == 14:  # a wrong-size command between two outer updates: refused
            f = conv.command([1.0] * 7)
            assert f is not None and f.kind == ji.COMMAND and "7 values" in f.message and "stays in force" in f.message
        out = conv.joint_state(k * 1_000_000, sim.joints, enc.position.tolist(), enc.velocity.tolist())
        faults.extend(out.faults)
        segs.extend([out.segment] if out.segment is not None else [])
    assert faults == [] and len(segs) == 24
    _check_contains(segs, truth)  # segments 14.. still have the true command


def test_non_finite_command_and_no_command(truth: list[WinchSegment]) -> None:
    sim = _settings()
    conv = ji.JointStateConverter(sim)
    segs, faults = [], []
    for k, seg in enumerate(truth[:25]):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k == 10:  # no command before: segments 0..9 skipped
            cmd = enc.command.copy()
            cmd[3] = math.nan
            f = conv.command(cmd.tolist())
            assert f is not None and "winch_4" in f.message
        if k == 20:
            assert conv.command(enc.command.tolist()) is None
        out = conv.joint_state(k * 1_000_000, sim.joints, enc.position.tolist(), enc.velocity.tolist())
        faults.extend(out.faults)
        segs.extend([out.segment] if out.segment is not None else [])
    assert [f.sample for f in faults if f.kind == ji.NO_COMMAND] == list(range(20))
    assert [s.sequence for s in segs] == list(range(20, 24))
    _check_contains(segs, truth)


def test_estimated_velocity_contains_the_truth(truth: list[WinchSegment]) -> None:
    """Without velocities in the JointState, V is estimated under the model from two lengths."""
    sim = _settings(counts_per_revolution=2.0**22)
    segs, faults = _feed(ji.JointStateConverter(sim), truth, sim, velocities=False)
    assert [(f.kind, f.sample) for f in faults] == [(ji.NO_VELOCITY, 0)]
    assert [s.sequence for s in segs] == list(range(1, N_SEG))
    _check_contains(segs, truth)
    ve = segs[50].errors()[1]
    assert np.all(ve > 0) and np.all(ve < 1e-2)  # about 2 length errors / dt
    est = ji.JointStateConverter(_settings(counts_per_revolution=2.0**22, velocity_source="estimate"))
    segs2, _ = _feed(est, truth, sim)  # velocities in the message, not used
    assert all(np.array_equal(a.packed, b.packed) for a, b in zip(segs, segs2, strict=True))
    need = ji.JointStateConverter(_settings(velocity_source="joint_states"))
    _, faults3 = _feed(need, truth, sim, 5, velocities=False)
    assert {f.kind for f in faults3} == {ji.SAMPLE} and "no velocity" in faults3[0].message


def test_inconsistent_segments_are_refused(truth: list[WinchSegment]) -> None:
    """A wrong time constant, or a command attributed to the segment after the one it drove,
    is contradicted by the next sample: the segment is refused, not emitted."""
    sim = _settings()
    wrong_ta = ji.JointStateConverter(ji.JointInputSettings.create(
        JOINTS, 0.05, length_scale=SCALE, counts_per_revolution=2.0**20))
    segs, faults = _feed(wrong_ta, truth, sim, 40)
    assert faults and all(f.kind == ji.INCONSISTENT for f in faults)
    assert len(segs) + len(faults) == 39 and "outside what the model allows" in faults[0].message

    conv = ji.JointStateConverter(sim)
    refused, got = [], []
    for k, seg in enumerate(truth[:40]):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        out = conv.joint_state(k * 1_000_000, sim.joints, enc.position.tolist(), enc.velocity.tolist())
        if k % 10 == 0:  # the outer update's command arrives after its sample: one segment late
            conv.command(enc.command.tolist())
        refused += [f.sample for f in out.faults if f.kind == ji.INCONSISTENT]
        got += [out.segment.sequence] if out.segment is not None else []
    assert {10, 20, 30} <= set(refused)  # the segments that ran with the new command


def test_long_segment_refused_with_max_duration(truth: list[WinchSegment]) -> None:
    """A sample lost upstream (the broadcaster skipped it): with max_duration the 2 ms segment
    is refused (a command may have changed inside it), not certified as one."""
    sim = _settings()
    conv = ji.JointStateConverter(_settings(max_duration=0.0015))
    segs, faults = [], []
    for k, seg in enumerate(truth[:25]):
        enc = ji.encode(sim, seg.length, seg.velocity, seg.commanded)
        if k % 10 == 0:
            conv.command(enc.command.tolist())
        if k == 10:
            continue  # never received
        out = conv.joint_state(k * 1_000_000, sim.joints, enc.position.tolist(), enc.velocity.tolist())
        faults.extend(out.faults)
        segs.extend([out.segment] if out.segment is not None else [])
    assert [(f.kind, f.sample) for f in faults] == [(ji.DURATION, 9)] and "0.002 s between" in faults[0].message
    assert [s.sequence for s in segs] == [*range(9), *range(10, 23)]  # sample 11 took number 10


def test_zero_stamps_are_named(truth: list[WinchSegment]) -> None:
    sim = _settings()
    conv = ji.JointStateConverter(sim)
    enc = ji.encode(sim, truth[0].length, truth[0].velocity, truth[0].commanded)
    conv.joint_state(0, sim.joints, enc.position.tolist())
    out = conv.joint_state(0, sim.joints, enc.position.tolist())
    assert out.faults[0].kind == ji.STAMP and "are the JointStates stamped?" in out.faults[0].message


def test_exact_mode_passes_the_floats_through(truth: list[WinchSegment]) -> None:
    sim = _settings(counts_per_revolution=0.0)
    conv = ji.JointStateConverter(_settings(counts_per_revolution=0.0, bounds=False, time_constant_range=None))
    segs, faults = _feed(conv, truth, sim)
    assert faults == [] and len(segs) == N_SEG
    for seg in segs:
        true = truth[seg.sequence]
        assert not seg.bounded
        assert np.array_equal(seg.packed, true.packed)  # power-of-two scale, no offset: bit-identical
        assert abs(seg.start - true.start) < 1e-15


def test_offset_and_negative_scale(truth: list[WinchSegment]) -> None:
    sim = _settings(length_offset=[2.0 + 0.1 * i for i in range(8)], length_scale=-0.05,
                    calibration_error=1e-6, velocity_error=1e-4)
    segs, faults = _feed(ji.JointStateConverter(sim), truth, sim, 30)
    assert len(segs) == 29
    assert faults == []
    for seg in segs:  # not a power-of-two scale: commands equal to rounding
        true = truth[seg.sequence]
        assert np.allclose(seg.commanded, true.commanded, rtol=1e-15, atol=0)
        le, ve = seg.errors()
        assert np.all(np.abs(true.length - seg.length) <= le) and np.all(le > 1e-6)
        assert np.all(np.abs(true.velocity - seg.velocity) <= ve) and np.all(ve >= 1e-4)


@pytest.mark.parametrize(("kw", "text"), [
    ({"joints": []}, "joints: give"),
    ({"joints": ["a", "a"]}, "distinct"),
    ({"length_scale": [1.0, 2.0]}, "length_scale: 2 values for 3 joints"),
    ({"length_scale": 0.0}, "non-zero"),
    ({"counts_per_revolution": -1.0}, ">= 0"),
    ({"calibration_error": math.nan}, "finite"),
    ({"command_joints": ["a", "b"]}, "no command for joint(s) c"),
    ({"time_constant": 0.0}, "actuator_time_constant"),
    ({"time_constant_range": (0.006, 0.007)}, "contain"),
    ({"velocity_source": "guess"}, "velocity_source"),
    ({"max_duration": -1.0}, "max_segment_duration"),
])
def test_bad_settings(kw: dict, text: str) -> None:
    args: dict = {"joints": ["a", "b", "c"], "time_constant": 0.005, **kw}
    with pytest.raises(ji.JointInputError, match=None) as err:
        ji.JointInputSettings.create(**args)
    assert text in str(err.value)
