"""Winch model (section II-A): interval enclosures of cable lengths and velocities.

References are independent: :func:`oracles.mp_reference.mp_length` (50 digits) for
rho(s), and the first-order velocity ``V(s) = Vc + (V0 - Vc) exp(-s / t_a)``
evaluated here with mpmath at 50 digits. Bounds are compared exactly (``mpf(float)``).
"""

from __future__ import annotations

import itertools
import math

import mpmath
import numpy as np
import pytest
from mpmath import mp

from cdpr_monitor import runner
from cdpr_monitor.params import load_case
from cdpr_monitor.winch import WinchSegment, length_enclosure, velocity_enclosure
from oracles.mp_reference import load_robot_yaml, mp_length, mp_lengths

DPS = 50
PARAMS = __import__("pathlib").Path(__file__).resolve().parents[2] / "params"
COUNT = {"length": 0, "velocity": 0, "segments": 0}


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    print(f"\n[test_winch] checks: {COUNT}")


def mpf(x: float) -> mpmath.mpf:
    return mpmath.mpf(float(x))


def mp_velocity(v0: float, vc: float, t_a: float, s: float) -> mpmath.mpf:
    with mp.workdps(DPS):
        return mpf(vc) + (mpf(v0) - mpf(vc)) * mpmath.exp(-mpf(s) / mpf(t_a))


def seg_dict(seg: WinchSegment) -> dict:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


def check_segment(seg: WinchSegment, s_lo: float, s_hi: float, rng: np.random.Generator, samples: int = 5) -> None:
    """rho(s) and V(s) at random s of [s_lo, s_hi] (and its ends) lie in the enclosures."""
    rho = length_enclosure(seg, s_lo, s_hi)
    vel = velocity_enclosure(seg, s_lo, s_hi)
    assert rho.shape == seg.length.shape and vel.shape == seg.length.shape
    pts = [s_lo, s_hi] + [float(s_lo + u * (s_hi - s_lo)) for u in rng.random(samples)]
    pts = [min(max(s, s_lo), s_hi) for s in pts]
    with mp.workdps(DPS):
        for s in pts:
            exact = mp_lengths(seg_dict(seg), s, DPS)
            for i, e in enumerate(exact):
                COUNT["length"] += 1
                assert mpf(rho.lo[i]) <= e <= mpf(rho.hi[i]), (
                    f"cable {i} s={s!r} in [{s_lo!r}, {s_hi!r}]: rho={mpmath.nstr(e, 20)} not in "
                    f"[{rho.lo[i]!r}, {rho.hi[i]!r}] (V0={seg.velocity[i]!r}, Vc={seg.commanded[i]!r})"
                )
                ev = mp_velocity(seg.velocity[i], seg.commanded[i], seg.time_constant, s)
                COUNT["velocity"] += 1
                assert mpf(vel.lo[i]) <= ev <= mpf(vel.hi[i]), f"cable {i} s={s!r}: V not enclosed"


def random_segment(rng: np.random.Generator, kind: str, m: int = 8) -> WinchSegment:
    t_a = float(rng.choice([0.005, 0.001, 0.02, rng.uniform(1e-4, 0.05)]))
    duration = float(rng.choice([0.001, rng.uniform(1e-6, 0.01)]))
    rho0 = rng.uniform(0.5, 15.0, m)
    if kind == "monotone":
        sign = rng.choice([-1.0, 1.0], m)
        v0 = sign * rng.uniform(0.0, 1.0, m)
        vc = sign * rng.uniform(1e-3, 1.0, m)
    elif kind == "reversal":
        # V changes sign at s* = t_a ln(1 - V0 / Vc) inside the segment
        vc = rng.choice([-1.0, 1.0], m) * rng.uniform(0.05, 1.0, m)
        s_star = rng.uniform(0.05, 0.95, m) * duration
        v0 = vc * (1.0 - np.exp(s_star / t_a))
    else:  # "mixed": anything, including zero velocities and V0 == Vc
        v0 = rng.uniform(-1.0, 1.0, m)
        vc = rng.uniform(-1.0, 1.0, m)
        v0[0], vc[0] = 0.0, 0.0
        v0[1] = vc[1]
        vc[2] = 0.0
    return WinchSegment(int(rng.integers(0, 1000)), float(rng.uniform(0, 10)), duration, t_a, rho0, v0, vc)


def sub_intervals(rng: np.random.Generator, d: float) -> list[tuple[float, float]]:
    a = float(rng.uniform(0, d))
    b = float(rng.uniform(a, d))
    return [
        (0.0, d),  # the whole segment
        (0.0, 0.0),
        (d, d),
        (a, b),
        (a, min(d, a + 1e-12)),  # tiny
        (a, float(np.nextafter(a, d))),  # one ulp
        (0.0, min(d, 1e-10)),
        (max(0.0, d - 1e-9), d),
        (0.5 * d, d),
    ]


@pytest.mark.parametrize("kind", ["monotone", "reversal", "mixed"])
@pytest.mark.parametrize("seed", range(8))
def test_random_segments_enclose_mp_length(kind: str, seed: int) -> None:
    rng = np.random.default_rng(100 * seed + len(kind))
    seg = random_segment(rng, kind)
    for s_lo, s_hi in sub_intervals(rng, seg.duration):
        check_segment(seg, s_lo, s_hi, rng)


def test_reversal_interval_straddles_turning_point() -> None:
    """Sub-intervals around the instant where V = 0 (rho has an extremum there)."""
    rng = np.random.default_rng(3)
    t_a, d = 0.005, 0.001
    vc = np.array([0.3, -0.3, 1e-3, -1e-3, 0.8, -0.8, 0.05, -0.05])
    s_star = np.linspace(0.1, 0.9, 8) * d
    v0 = vc * (1.0 - np.exp(s_star / t_a))
    seg = WinchSegment(0, 0.0, d, t_a, rng.uniform(5, 10, 8), v0, vc)
    for i in range(8):
        for h in (1e-12, 1e-8, 1e-5):
            s_lo, s_hi = max(0.0, float(s_star[i]) - h), min(d, float(s_star[i]) + h)
            check_segment(seg, s_lo, s_hi, rng, samples=8)
    # the float velocity really changes sign in each cable's straddling interval
    for i in range(8):
        lo, hi = seg.velocity_at(0.0)[i], seg.velocity_at(d)[i]
        assert lo * hi < 0


def test_enclosures_are_tight() -> None:
    """Sound but useless enclosures would pass the tests above: bound the widths."""
    rng = np.random.default_rng(4)
    for kind in ("monotone", "reversal", "mixed"):
        seg = random_segment(rng, kind)
        d = seg.duration
        for s_lo, s_hi in [(0.0, d), (0.25 * d, 0.5 * d), (0.3 * d, 0.3 * d)]:
            rho = length_enclosure(seg, s_lo, s_hi)
            with mp.workdps(DPS):
                r0 = mp_lengths(seg_dict(seg), s_lo)
                r1 = mp_lengths(seg_dict(seg), s_hi)
            for i in range(8):
                # exact range is at most |V|max (s_hi - s_lo); allow that twice plus 1e-13 m
                vmax = max(abs(seg.velocity[i]), abs(seg.commanded[i]))
                assert rho.hi[i] - rho.lo[i] <= 2 * vmax * (s_hi - s_lo) + 1e-13 * max(1.0, float(rho.hi[i]))
                assert float(abs(r1[i] - r0[i])) <= rho.hi[i] - rho.lo[i] + 1e-300


def test_rejects_bad_offsets() -> None:
    rng = np.random.default_rng(5)
    seg = random_segment(rng, "monotone")
    with pytest.raises(ValueError):
        length_enclosure(seg, 0.5e-3, 0.1e-3)
    with pytest.raises(ValueError):
        length_enclosure(seg, -1e-6, 1e-6)
    with pytest.raises(ValueError):
        length_enclosure(seg, math.nan, 1e-6)


def test_mp_length_is_the_integral_of_the_velocity() -> None:
    """The model (and the oracle) integrate the first-order velocity exactly: an mpmath
    quadrature of V from 0 to s reproduces rho(s) - rho0 (checks the paper's eq. (3)
    correction, rho'(s) = V(s), rho(0) = rho0)."""
    with mp.workdps(40):
        for v0, vc, t_a, s in [(0.1, -0.7, 0.005, 0.001), (0.0, 0.3, 0.005, 0.0007), (-1.0, 1.0, 0.02, 0.01)]:

            def vel(u: mpmath.mpf, v0: float = v0, vc: float = vc, t_a: float = t_a) -> mpmath.mpf:
                return mpf(vc) + (mpf(v0) - mpf(vc)) * mpmath.exp(-u / mpf(t_a))  # u stays mpf

            integral = mpmath.quad(vel, [0, s])
            val = mp_length(7.25, v0, vc, t_a, s, 40) - mpf(7.25)
            assert abs(val - integral) < mpf(10) ** -30
            assert mp_length(7.25, v0, vc, t_a, 0.0) == mpf(7.25)


# -- the controller's segments ------------------------------------------------------------


@pytest.fixture(scope="module")
def controller_segments() -> list[WinchSegment]:
    setup = runner.build(load_case())
    return list(setup.controller.segments(0.25))


def test_controller_segments_enclosed(controller_segments: list[WinchSegment]) -> None:
    rng = np.random.default_rng(6)
    for seg in controller_segments[::10] + controller_segments[85:100]:
        COUNT["segments"] += 1
        d = seg.duration
        for s_lo, s_hi in [(0.0, d), sub_intervals(rng, d)[3], sub_intervals(rng, d)[4]]:
            check_segment(seg, s_lo, s_hi, rng, samples=3)


def test_controller_segments_are_continuous(controller_segments: list[WinchSegment]) -> None:
    """End state of segment k (exact model: mp_length at its duration) = start state of
    k + 1 up to the float rounding of the hand-over (a few ulps), and no time gap."""
    worst_len = mpmath.mpf(0)
    worst_vel = mpmath.mpf(0)
    worst_t = mpmath.mpf(0)
    segs = controller_segments
    for a, b in itertools.pairwise(segs):
        assert b.sequence == a.sequence + 1
        with mp.workdps(DPS):
            gap = mpf(a.start) + mpf(a.duration) - mpf(b.start)
            worst_t = max(worst_t, abs(gap))
            assert abs(gap) <= 4 * mpf(np.spacing(b.start)), f"time gap {gap} between {a.sequence} and {b.sequence}"
            end = mp_lengths(seg_dict(a), a.duration)
            for i in range(len(end)):
                dl = abs(end[i] - mpf(b.length[i]))
                worst_len = max(worst_len, dl)
                assert dl <= 8 * mpf(np.spacing(b.length[i])), f"length jump {dl} m, cable {i}, seg {b.sequence}"
                ev = mp_velocity(a.velocity[i], a.commanded[i], a.time_constant, a.duration)
                dv = abs(ev - mpf(b.velocity[i]))
                worst_vel = max(worst_vel, dv)
                assert dv <= 8 * mpf(np.spacing(max(abs(b.velocity[i]), 1e-300))) + mpf(1e-18)
    print(
        f"\n[test_winch] continuity over {len(segs)} segments: max |time gap| {mpmath.nstr(worst_t, 3)} s, "
        f"max length jump {mpmath.nstr(worst_len, 3)} m, max velocity jump {mpmath.nstr(worst_vel, 3)} m/s"
    )
    # the segments tile [0, 0.25] s
    assert segs[0].start == 0.0 and abs(segs[-1].end - 0.25) < 1e-12


def test_controller_commands_follow_the_p_law(controller_segments: list[WinchSegment]) -> None:
    """Vc = K (rho_c - rho_m) at every outer step, rho_c the inverse-kinematics lengths
    (computed here from the robot YAML with mpmath) of the circle pose at t + dt_h;
    Vc is held between outer steps (independent re-derivation of section II-A)."""
    case = load_case()
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    gain = float(case.controller.gain)
    n_inner = int(case.controller.inner_per_outer)
    dt_h = float(case.controller.inner_period) * n_inner
    for seg in controller_segments:
        k = seg.sequence
        if k % n_inner:
            prev = controller_segments[k - 1]
            assert np.array_equal(seg.commanded, prev.commanded)
            continue
        with mp.workdps(DPS):
            t = mpf(seg.start) + mpf(dt_h)
            a = 2 * mpmath.pi * t / 20
            p = mpmath.matrix([mpmath.cos(a), mpmath.sin(a), 2])
            for i in range(robot["m"]):
                d = robot["A_mp"][i] - p - robot["b_mp"][i]
                rho_c = mpmath.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
                expect = gain * (rho_c - mpf(seg.length[i]))
                assert abs(mpf(seg.commanded[i]) - expect) <= mpf(1e-11), (k, i)


class _Turning:
    """The case's trajectory, its orientation turning about the vertical (a new rotation
    at every outer step, as the sweep's random trajectories have)."""

    def __init__(self, base: object) -> None:
        self.base = base

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        from cdpr_monitor.kinematics import rotation_from_rpy

        p, rot = self.base.pose(t)  # type: ignore[attr-defined]
        return p, rotation_from_rpy(np.array([0.0, 0.0, 0.2 * math.sin(t)])) @ rot


def _reference_segments(
    case_file: str, duration: float, turning: bool = False
) -> list[tuple[int, float, float, bytes]]:
    """The controller of section II-A written out plainly with numpy (the implementation
    the compiled end-state loop replaced): (sequence, start, duration, packed bytes) of
    every segment."""
    from cdpr_monitor.kinematics import inverse_kinematics

    case = load_case(PARAMS / case_file)
    setup = runner.build(case)  # the model, trajectory and start state of the case
    ctl = setup.controller
    model = setup.model
    traj = _Turning(setup.trajectory) if turning else setup.trajectory
    gain = float(case.controller.gain)
    t_a = float(case.controller.actuator_time_constant)
    period = float(case.controller.inner_period)
    per = int(case.controller.inner_per_outer)
    p0, rot0 = traj.pose(0.0)
    length = inverse_kinematics(model, p0, rot0) + np.asarray(case.initial_state.extra_length)
    velocity = np.array(case.initial_state.actuator_velocity, dtype=np.float64)
    commanded = np.zeros(model.n_cables)
    out = []
    for k in range(round(duration / period)):
        start = k * period
        if k % per == 0:
            p, rot = traj.pose(start + period * per)
            commanded = gain * (inverse_kinematics(model, p, rot) - length)
        dur = (k + 1) * period - start
        out.append((k, start, dur, np.concatenate([length, velocity, commanded, [t_a]]).tobytes()))
        u = dur / t_a
        psi = t_a * (u - (-math.expm1(-u)))
        dv = commanded - velocity
        length = length + velocity * dur + dv * psi
        velocity = commanded - dv * math.exp(-dur / t_a)
    assert ctl.inner_period == period
    return out


@pytest.mark.parametrize(
    ("case_file", "duration", "turning"),
    [("paper_case.yaml", 20.0, False), ("case_paper_high_gain.yaml", 2.0, False), ("paper_case.yaml", 1.0, True)],
)
def test_controller_segments_bit_identical_to_the_plain_simulation(
    case_file: str, duration: float, turning: bool
) -> None:
    """The controller's segments (compiled end-state loop, packed arrays handed over
    without a copy, the rotated attachment points kept while the orientation holds) are
    the plain numpy simulation's, bit for bit, over the whole run."""
    from cdpr_monitor.controller import WinchController

    ref = _reference_segments(case_file, duration, turning)
    case = load_case(PARAMS / case_file)
    setup = runner.build(case)
    ctl = setup.controller
    if turning:
        from cdpr_monitor.kinematics import inverse_kinematics

        traj = _Turning(setup.trajectory)
        rho0 = inverse_kinematics(setup.model, *traj.pose(0.0)) + np.asarray(case.initial_state.extra_length)
        ctl = WinchController(setup.model, case.controller, traj, rho0, case.initial_state.actuator_velocity)
    got = ctl.segments(duration)
    n = 0
    for seg, (k, start, dur, packed) in zip(got, ref, strict=True):
        assert (seg.sequence, seg.start, seg.duration) == (k, start, dur)
        assert seg.packed.tobytes() == packed, f"segment {k} differs"
        assert not seg.packed.flags.writeable and not seg.length.flags.writeable
        assert not seg.bounded and seg.time_constant == seg.packed[-1]
        n += 1
    assert n == len(ref) > 0


def test_from_packed_is_the_constructor_without_copy() -> None:
    """WinchSegment.from_packed gives the segment the constructor gives (every field),
    keeps the array it is handed, and refuses a writable or malformed one."""
    import dataclasses

    rng = np.random.default_rng(3)
    m = 8
    rho0, v0, vc = rng.uniform(5, 10, m), rng.normal(0, 0.1, m), rng.normal(0, 0.1, m)
    packed = np.concatenate([rho0, v0, vc, [0.05]])
    packed.setflags(write=False)
    fast = WinchSegment.from_packed(7, 1.5, 1e-3, 0.05, packed, m)
    slow = WinchSegment(7, 1.5, 1e-3, 0.05, rho0, v0, vc)
    for f in dataclasses.fields(WinchSegment):
        a, b = getattr(fast, f.name), getattr(slow, f.name)
        if isinstance(b, np.ndarray):
            assert a.tobytes() == b.tobytes() and not a.flags.writeable, f.name
        else:
            assert a == b, f.name
    assert fast.packed is packed and fast.bounded == slow.bounded and fast.end == slow.end
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.start = 0.0  # type: ignore[misc]
    writable = packed.copy()
    for bad in (writable, packed[:-1], packed.astype(np.float32)):
        if bad is not writable:
            bad.setflags(write=False)
        with pytest.raises(ValueError, match="read-only float64"):
            WinchSegment.from_packed(7, 1.5, 1e-3, 0.05, bad, m)
    with pytest.raises(ValueError, match="time constant"):
        WinchSegment.from_packed(7, 1.5, 1e-3, 0.06, packed, m)
