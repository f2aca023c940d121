"""Certificates under measurement uncertainty (bounded winch segments).

A bounded segment says: the true rho0_i is in ``length[i] +- length_error[i]``, the true V0_i
in ``velocity[i] +- velocity_error[i]``, the true t_a in ``time_constant_range``; Vc exact.
Every certificate must hold for EVERY history consistent with those bounds.  Checked here
against the independent 50-digit oracle (test/oracles/mp_reference.py), fed histories drawn
inside the bounds (corners of the parameter box and random points in it):

* the winch enclosures of both backends (rho, V, V') contain every history's values, and at
  one time they are sharp (the box's range is reached at its corners);
* certified pose boxes, tensions and slack margins (both backends) contain the mp solution of
  every sampled history at sampled times; certified violations are real for every history;
* the tracker's configuration changes on bounded segments: every history's mp event time lies
  in the certified bracket, and its successor is feasible just after it;
* zero bounds are the exact segment (same packed floats, identical verdicts);
* invalid bounds are refused with a message naming the field.
"""

from __future__ import annotations

import math
from pathlib import Path

import mpmath
import numpy as np
import pytest
from mpmath import mp, mpf

from cdpr_monitor import certify, fastcert, runner, winch
from cdpr_monitor.certify import Data, Status, Verdict
from cdpr_monitor.kinematics import pose_from_unknowns
from cdpr_monitor.params import load_case
from cdpr_monitor.stream import StreamMonitor
from cdpr_monitor.verdict import Cause
from oracles.mp_reference import load_robot_yaml, mp_event_time, mp_solve_configuration

PARAMS = Path(__file__).resolve().parents[2] / "params"
DPS = 50
N_SEGMENTS = 100  # the first configuration changes are near t = 0.0934 s
INNER_PERIOD = 1e-3  # s, the paper case's inner loop
SPREAD = 0.05  # t_a within +-5 % (a 10 % range)
ERRORS = (1e-9, 1e-7, 1e-6)  # m; velocity error 2 e / dt_i (an encoder difference over one period)

reference = certify.certify_configuration_reference


def bounded(seg: winch.WinchSegment, e: float) -> winch.WinchSegment:
    return seg.with_bounds(e, 2.0 * e / INNER_PERIOD, SPREAD)


# -------------------------------------------------------------------- histories in the bounds


def histories(seg: winch.WinchSegment, rng: np.random.Generator, n_random: int) -> list[dict]:
    """Parameter sets (exact reals, as mpf) inside seg's bounds: the 8 corners (the same
    corner for every cable: rho0 low / high, V0 low / high, t_a min / max), one random corner
    per cable, then ``n_random`` uniform points."""
    m = seg.length.size
    le, ve = seg.errors()
    t_lo, t_hi = seg.time_constant_min, seg.time_constant_max
    picks: list[tuple[np.ndarray, np.ndarray, float]] = []
    for a in (-1.0, 1.0):
        for b in (-1.0, 1.0):
            for t in (0.0, 1.0):
                picks.append((np.full(m, a), np.full(m, b), t))
    picks.append((rng.choice([-1.0, 1.0], m), rng.choice([-1.0, 1.0], m), float(rng.integers(2))))
    for _ in range(n_random):
        picks.append((rng.uniform(-1, 1, m), rng.uniform(-1, 1, m), float(rng.uniform())))
    out = []
    with mp.workdps(DPS + 10):
        for a, b, u in picks:
            out.append({
                "rho0": [mpf(seg.length[i]) + mpf(float(a[i])) * mpf(le[i]) for i in range(m)],
                "V0": [mpf(seg.velocity[i]) + mpf(float(b[i])) * mpf(ve[i]) for i in range(m)],
                "Vc": [mpf(c) for c in seg.commanded],
                "t_a": mpf(t_lo) + mpf(u) * (mpf(t_hi) - mpf(t_lo)),
            })
    return out


def mp_rho(h: dict, s: object) -> list:
    with mp.workdps(DPS + 10):
        s = mpf(s)
        t = h["t_a"]
        return [r + c * s + (v - c) * (-t * mpmath.expm1(-s / t)) for r, v, c in zip(h["rho0"], h["V0"], h["Vc"])]


def mp_vel(h: dict, s: object) -> list:
    with mp.workdps(DPS + 10):
        e = mpmath.exp(-mpf(s) / h["t_a"])
        return [c + (v - c) * e for v, c in zip(h["V0"], h["Vc"])]


def mp_acc(h: dict, s: object) -> list:
    with mp.workdps(DPS + 10):
        t = h["t_a"]
        e = mpmath.exp(-mpf(s) / t)
        return [(c - v) * e / t for v, c in zip(h["V0"], h["Vc"])]


def inside(lo: float, x: object, hi: float) -> bool:
    with mp.workdps(DPS + 10):
        return mpf(lo) <= x <= mpf(hi)


# -------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def robot() -> dict:
    return load_robot_yaml(PARAMS / "cogiro.yaml")


@pytest.fixture(scope="module")
def run() -> tuple[runner.Setup, list]:
    """The paper's circle, exact segments, tracked over its first N_SEGMENTS (the
    configuration and pose guess before each segment are kept)."""
    st = runner.build(load_case())
    states = []
    for _ in range(N_SEGMENTS):
        seg = st.controller.next_segment()
        assert st.tracker.taut is not None
        taut, guess = st.tracker.taut, st.tracker.guess.copy()
        rep = st.tracker.process(seg)
        states.append((seg, taut, guess, rep))
    return st, states


# -------------------------------------------------------------------- zero bounds, bad bounds


def test_zero_bounds_are_the_exact_segment(run: tuple) -> None:
    st, states = run
    model = st.model
    for seg, taut, guess, _ in states[::23]:
        for z in (seg.with_bounds(0.0, 0.0, 0.0),
                  winch.WinchSegment(seg.sequence, seg.start, seg.duration, seg.time_constant, seg.length,
                                     seg.velocity, seg.commanded, np.zeros(8), np.zeros(8),
                                     (seg.time_constant, seg.time_constant))):
            assert not z.bounded and z.length_error is None and z.time_constant_range is None
            assert z.packed.tobytes() == seg.packed.tobytes()
            for lo, hi in ((0.0, seg.duration), (0.3e-3, 0.3e-3)):
                for fn in (reference, fastcert.certify_configuration_fast):
                    a = fn(model, Data(model), taut, seg, lo, hi, guess)
                    b = fn(model, Data(model), taut, z, lo, hi, guess)
                    assert (a.status, a.reason, a.violated, a.straddling) == (b.status, b.reason, b.violated,
                                                                              b.straddling)
                    for x, y in ((a.box, b.box), (a.tensions, b.tensions), (a.margins, b.margins)):
                        assert x is not None and y is not None
                        assert x.lo.tobytes() == y.lo.tobytes() and x.hi.tobytes() == y.hi.tobytes()
    # a bounded segment with all errors zero but a time-constant range is bounded
    seg = states[0][0]
    assert seg.with_bounds(0.0, 0.0, SPREAD).bounded
    assert seg.with_bounds(1e-9).packed.size == fastcert.bounds_layout(8)[-1]


@pytest.mark.parametrize("change, message", [
    ({"length_error": [-1e-6] + [0.0] * 7}, r"length_error of cable\(s\) \[1\] is not finite and >= 0"),
    ({"velocity_error": [0.0] * 7 + [math.nan]}, r"velocity_error of cable\(s\) \[8\] is not finite and >= 0"),
    ({"length_error": [1e-6] * 3}, r"length_error has 3 values, the robot 8 cables"),
    ({"time_constant_range": (0.006, 0.007)}, r"time constant range \[0.006, 0.007\] s must be finite, "
                                              r"positive and contain time_constant 0.005 s"),
    ({"time_constant_range": (0.0, 0.007)}, r"time constant range"),
    ({"time_constant_range": (0.004, math.inf)}, r"time constant range"),
    ({"length_error": [100.0] * 8}, r"length - length_error of cable\(s\) \[1, 2, 3, 4, 5, 6, 7, 8\] is not positive"),
])
def test_invalid_bounds_are_refused(run: tuple, change: dict, message: str) -> None:
    st, states = run
    seg = states[5][0]
    kw = {"length_error": None, "velocity_error": None, "time_constant_range": None, **change}
    bad = winch.WinchSegment(seg.sequence, seg.start, seg.duration, 0.005, seg.length, seg.velocity,
                             seg.commanded, **kw)
    with pytest.raises(ValueError, match=message):
        bad.check(8)
    model = st.model
    for fn in (reference, fastcert.certify_configuration_fast):
        with pytest.raises(ValueError, match=message):
            fn(model, Data(model), states[5][1], bad, 0.0, 0.0, states[5][2])
    with pytest.raises(ValueError, match=message):
        st.tracker.process(bad)
    why = StreamMonitor(8).validate(bad)
    assert why.startswith(f"segment {seg.sequence}: ") and ("error" in why or "time constant" in why), why


def test_kernel_refuses_bounds_of_another_size(run: tuple) -> None:
    st, states = run
    seg, taut, guess, _ = states[5]
    bad = winch.WinchSegment(seg.sequence, seg.start, seg.duration, seg.time_constant, seg.length, seg.velocity,
                             seg.commanded, [1e-6] * 3, None, None)
    with pytest.raises(ValueError, match="measurement bounds for"):
        fastcert.certify_configuration_fast(st.model, Data(st.model), taut, bad, 0.0, 0.0, guess, validate=False)


# -------------------------------------------------------------------- winch enclosures


def _kernel_enclosures(seg: winch.WinchSegment, s_lo: float, s_hi: float) -> tuple:
    m = seg.length.size
    rlo, rhi, vlo, vhi, alo, ahi = (np.empty(m) for _ in range(6))
    fastcert._winch_enclosure(seg.packed, m, s_lo, s_hi, rlo, rhi, vlo, vhi)
    fastcert._acceleration_into(seg.packed, m, s_lo, s_hi, alo, ahi)
    return (rlo, rhi), (vlo, vhi), (alo, ahi)


def test_bounded_winch_enclosures_hold_every_history(run: tuple) -> None:
    """rho, V and V' over [s_lo, s_hi] (both backends) contain the values of every sampled
    history at many times; at one time the enclosure is the box's range (its corners) up to
    rounding; exact segments are unchanged in the kernel."""
    st, states = run
    rng = np.random.default_rng(13)
    checked = 0
    for k in (0, 3, 40, 90, 93, 99):
        seg0 = states[k][0]
        for e in (*ERRORS, 1e-5):
            seg = bounded(seg0, e)
            hs = histories(seg, rng, 3)
            d = seg.duration
            for s_lo, s_hi in ((0.0, d), (0.0, 0.0), tuple(sorted(rng.uniform(0, d, 2))), (0.4 * d, 0.4 * d)):
                s_lo, s_hi = float(s_lo), float(s_hi)
                rho_n = winch.length_enclosure(seg, s_lo, s_hi)
                vel_n = winch.velocity_enclosure(seg, s_lo, s_hi)
                acc_n = winch.acceleration_enclosure(seg, s_lo, s_hi)
                rho_k, vel_k, acc_k = _kernel_enclosures(seg, s_lo, s_hi)
                times = {s_lo, s_hi, *(float(x) for x in rng.uniform(s_lo, s_hi, 3))}
                for h in hs:
                    for s in times:
                        for name, vals, encs in (
                            ("rho", mp_rho(h, s), (rho_n, rho_k)),
                            ("V", mp_vel(h, s), (vel_n, vel_k)),
                            ("V'", mp_acc(h, s), (acc_n, acc_k)),
                        ):
                            for enc in encs:
                                lo, hi = (enc.lo, enc.hi) if hasattr(enc, "lo") else enc
                                for i in range(8):
                                    assert inside(lo[i], vals[i], hi[i]), (k, e, s_lo, s_hi, s, name, i)
                                    checked += 1
                if s_lo == s_hi:  # sharp: the corners reach the range
                    corners = [mp_rho(h, s_lo) for h in hs[:8]]
                    with mp.workdps(DPS):
                        for i in range(8):
                            spread = float(max(c[i] for c in corners) - min(c[i] for c in corners))
                            for lo, hi in ((rho_n.lo, rho_n.hi), rho_k):
                                assert hi[i] - lo[i] <= spread * (1 + 1e-6) + 8 * np.spacing(hi[i]), (k, e, i)
    assert checked > 10000
    # the kernel's exact path is the one of before (same floats as the kernel's own exact function)
    seg = states[90][0]
    m = 8
    r0, v0, vc, ta, _ = fastcert.segment_layout(m)
    spk = seg.packed
    a = [np.empty(m) for _ in range(4)]
    fastcert._length_enclosure(spk[r0:r0 + m], spk[v0:v0 + m], spk[vc:vc + m], spk[ta], 0.0, 1e-3, *a)
    b = _kernel_enclosures(seg, 0.0, 1e-3)
    assert all(np.array_equal(x, y) for x, y in zip(a, (*b[0], *b[1])))


# -------------------------------------------------------------------- certificates


def _mp_check(robot: dict, v: Verdict, h: dict, s: float, model) -> None:
    """v (FEASIBLE or NEAR_TAUT with a box, or UNFEASIBLE) holds for history h at s."""
    assert v.z is not None and v.box is not None
    p, rot = pose_from_unknowns(model, v.z)
    sol = mp_solve_configuration(robot, v.taut, mp_rho(h, s), p, rot, dps=DPS)
    where = f"{v.status.name} {v.taut} [{v.s_lo!r}, {v.s_hi!r}] at s = {s!r}"
    with mp.workdps(DPS):
        for i in range(12):
            assert mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpf(v.box.hi[i]), (where, "box", i)
        if v.status == Status.UNFEASIBLE:
            for j in v.violated:
                value = sol.tensions[j] if j in v.taut else sol.margins[j]
                assert value < 0, (where, "violated", j, value)
            return
        assert v.tensions is not None and v.margins is not None
        for j in range(8):
            if j in v.taut:
                t = sol.tensions[j]
                assert mpf(v.tensions.lo[j]) <= t <= mpf(v.tensions.hi[j]), (where, "tension", j)
                if v.status == Status.FEASIBLE:
                    assert t > 0
            else:
                g = sol.margins[j]
                assert mpf(v.margins.lo[j]) <= g <= mpf(v.margins.hi[j]), (where, "margin", j)
                if v.status == Status.FEASIBLE:
                    assert g > 0


def test_bounded_certificates_hold_every_history(run: tuple, robot: dict) -> None:
    """Both backends on bounded segments (random sub-intervals, points, the event segment,
    a wrong configuration): every certified box / tension / margin / violation holds for
    every sampled history; the backends never disagree decisively and their boxes meet."""
    st, states = run
    model = st.model
    rng = np.random.default_rng(2026)
    statuses: dict[str, int] = {}
    solves = 0
    for k in (2, 30, 60, 92, 93, 95):
        seg0, taut, guess, _ = states[k]
        for e in ERRORS:
            seg = bounded(seg0, e)
            d = seg.duration
            a, b = sorted(float(x) for x in rng.uniform(0, d, 2))
            for lo, hi in ((0.0, d), (a, b), (a, a)):
                vr = reference(model, Data(model), taut, seg, lo, hi, guess)
                vf = fastcert.certify_configuration_fast(model, Data(model), taut, seg, lo, hi, guess)
                statuses[vf.status.name] = statuses.get(vf.status.name, 0) + 1
                decisive = {vr.status, vf.status}
                assert decisive != {Status.FEASIBLE, Status.UNFEASIBLE}, (k, e, lo, hi)
                if vr.box is not None and vf.box is not None:
                    assert np.all(np.maximum(vr.box.lo, vf.box.lo) <= np.minimum(vr.box.hi, vf.box.hi))
                hs = histories(seg, rng, 1)
                picks = [hs[0], hs[7], hs[8], hs[9]]
                for v in (vf, vr):
                    if v.box is None or v.status == Status.UNCERTAIN:
                        continue
                    for h in picks[:2] if v is vr else picks:
                        for s in {lo, hi, 0.5 * (lo + hi)}:
                            _mp_check(robot, v, h, s, model)
                            solves += 1
    assert statuses.get("FEASIBLE", 0) >= 10 and solves >= 60, (statuses, solves)


@pytest.mark.parametrize("bounds, certified", [
    ((1e-11, 2e-8, 1e-4), 2),  # both first changes certified
    ((1e-9, 2e-6, 0.05), 1),  # the first change's successor is no longer decided (docs/soundness.md)
    ((1e-7, 2e-4, 0.05), 0),  # neither: the segments around them UNCERTAIN
])
def test_bounded_tracker_events_hold_every_history(run: tuple, robot: dict, bounds: tuple, certified: int) -> None:
    """The tracker on bounded segments over the first configuration changes: the changes it
    certifies hold for every history (each one's mp event time lies in the bracket, its
    successor is feasible at the bracket's end); every FEASIBLE segment verdict holds for
    sampled histories; at 1e-11 m both changes are still certified."""
    st, states = run
    # a tracker in the state before segment 85, fed the same segments with bounds
    trk = runner.build(load_case()).tracker
    seg85, taut85, guess85, _ = states[85]
    trk.taut, trk.guess = taut85, guess85.copy()
    rng = np.random.default_rng(5)
    events = []
    for seg0, _, guess, _ in states[85:100]:
        seg = seg0.with_bounds(*bounds)
        rep = trk.process(seg)
        assert rep.status == Status.FEASIBLE or certified < 2, rep.reason
        events += [(seg, guess, ev) for ev in rep.events if ev.certified]
        v = rep.verdict
        if rep.status == Status.FEASIBLE and v is not None and v.box is not None and not rep.events:
            h = histories(seg, rng, 0)[int(rng.integers(9))]
            _mp_check(robot, v, h, float(rng.uniform(v.s_lo, v.s_hi)), st.model)
    assert len(events) >= certified, [ev.reason for _, _, ev in events]
    for seg, guess, ev in events:
        assert ev.cause == Cause.CABLE_BECAME_TAUT
        lo, hi = ev.t_lower - seg.start, ev.t_upper - seg.start
        assert lo >= 0.0  # (else the bracket starts in the previous segment: another history)
        for h in histories(seg, rng, 2):  # the 8 corners, a per-cable corner, 2 random points
            p, rot = pose_from_unknowns(st.model, guess)
            start = mp_solve_configuration(robot, ev.before, mp_rho(h, max(0.0, lo)), p, rot, dps=DPS)
            t = mp_event_time(robot, ev.before, h, ev.cable, "taut", max(0.0, lo), min(seg.duration, hi),
                              start.p, start.R, dps=DPS)
            with mp.workdps(DPS):
                assert mpf(ev.t_lower) <= mpf(seg.start) + t <= mpf(ev.t_upper), (ev, t)
            print(f"\n[test_measured] event {ev.before} -> {ev.after}: mp t = {mpmath.nstr(mpf(seg.start) + t, 15)} s "
                  f"in [{ev.t_lower:.12f}, {ev.t_upper:.12f}]")
            after = mp_solve_configuration(robot, ev.after, mp_rho(h, ev.t_successor - seg.start), start.p,
                                           start.R, dps=DPS)
            with mp.workdps(DPS):
                assert all(after.tensions[c] > 0 for c in ev.after)
                assert all(after.margins[c] > 0 for c in range(8) if c not in ev.after)


# -------------------------------------------------------------------- the sweep, bounded


@pytest.mark.slow
def test_sweep_with_random_bounds_has_no_disagreement() -> None:
    """The soundness sweep fed measured segments (random bounds per run, values moved inside
    them) and checked for the simulated history and two corner histories per sample."""
    from cdpr_tools import sweep

    robots = [PARAMS / "cogiro.yaml", PARAMS / "robot_6cable.yaml"]
    res = sweep.run_sweep(robots, 3, 0.05, seed=4, samples_per_segment=3, slack_range=(0.0001, 0.002),
                          bounds="random")
    print("\n[test_measured] " + "\n  ".join(res.lines) + "\n  " + res.summary().replace("\n", "\n  "))
    assert res.runs == 3 and all("bounds: length" in line for line in res.lines if line.startswith("run "))
    assert res.checked_segments >= 50 and res.samples >= 9 * 50
    assert not res.disagreements, res.summary()
    assert not res.solver_failures, res.summary()
    assert len(res.undecidable) <= res.samples // 20, res.summary()


def test_sweep_bounds_are_honoured() -> None:
    """Bounds.measure keeps the truth inside the measured bounds; the corners lie on them."""
    from cdpr_tools import sweep

    st = runner.build(load_case())
    seg = st.controller.next_segment()
    rng = np.random.default_rng(3)
    for b in (sweep.Bounds(1e-6, 2e-3, 0.05), sweep.Bounds.random(rng, 1e-3), sweep.Bounds(0.0, 0.0, 0.0)):
        meas = b.measure(seg, rng)
        le, ve = meas.errors()
        assert np.all(np.abs(meas.length - seg.length) <= le) and np.all(np.abs(meas.velocity - seg.velocity) <= ve)
        assert meas.time_constant_min <= seg.time_constant <= meas.time_constant_max
        assert meas.bounded == bool(b.length_error or b.velocity_error or b.time_constant_spread)
        for c in b.corners(meas, rng):
            assert np.all(np.abs(np.abs(c.length - meas.length) - le) <= 4 * np.spacing(meas.length))
            assert c.time_constant in (meas.time_constant_min, meas.time_constant_max)
    assert sweep.Bounds.parse("random") is None
    assert sweep.Bounds.parse("1e-7,2e-4,0.05") == sweep.Bounds(1e-7, 2e-4, 0.05)
    with pytest.raises(ValueError, match="expected LE,VE,SPREAD"):
        sweep.Bounds.parse("1e-7,-1,0")


# -------------------------------------------------------------------- the measured table, bench --bounds


def test_measured_table_prints_its_parts() -> None:
    from cdpr_tools import measured_table

    lines: list[str] = []
    assert measured_table.main(["--duration", "0.1", "--errors", "0,1e-9"], out=lines.append) == 0
    text = "\n".join(lines)
    assert "| exact | exact | exact | 100.0 % |" in text
    assert "| 0 | 0 | +-5 % |" in text and "| 1e-09 | 2e-06 | +-5 % |" in text  # e_V = 2 e / 1 ms
    assert "The exact run's configuration changes" in text and "Undecidable cables" in text
    assert "1: 345678 -> 235678 at 0.0934 s | certified," in text


def test_bench_bounds_option(capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from cdpr_monitor import cli

    assert cli.main(["bench", "--duration", "0.01", "--bounds", "1e-9,2e-6,0.05", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["bounds"] == [1e-9, 2e-6, 0.05] and out["segments"] == 10
    for bad in ("1e-9,2e-6", "-1,0,0", "0,0,1.5", "a,b,c"):
        with pytest.raises(SystemExit, match="--bounds"):
            cli.main(["bench", "--duration", "0.01", f"--bounds={bad}"])


def test_stream_accepts_bounded_segments(run: tuple) -> None:
    """The stream validates bounded segments (no refusal any more) and checks their continuity
    with the widened tolerances."""
    _, states = run
    mon = StreamMonitor(8)
    prev = bounded(states[10][0], 1e-6)
    nxt = bounded(states[11][0], 1e-6)
    assert mon.validate(prev) == "" and mon.validate(nxt) == ""
    assert mon.discontinuity(prev, nxt) == ""
