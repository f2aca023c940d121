"""The compiled II-E kernel (fewer than 6 taut cables: the combined system of 12 + n
unknowns, through the one ``fastcert._kernel``) against the numpy reference
(``certify.certify_configuration_reference``) and the independent 50-digit oracle.

Cases: cable 5 of the paper case is paid out at 3 m/s from just short of the length
where its tension in 345678 vanishes (as in test_soundness), so the tracker enters
the 5-cable configuration 34678; then 34678 and every other 5-cable configuration
are certified on random sub-intervals and single times of those segments, and a
walk of consecutive intervals with one warmed ``Data`` (the chord-Newton start from
the previous preconditioner) is compared call by call with the reference.
"""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import mpmath
import numpy as np
import pytest
from mpmath import mp

from cdpr_monitor import certify, fastcert, runner
from cdpr_monitor.certify import Data, Status
from cdpr_monitor.kinematics import inverse_kinematics, pose_from_unknowns, unknowns_from_pose
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import Cause, initial_tracker
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_lengths, mp_solve_configuration

PARAMS = Path(__file__).resolve().parents[2] / "params"
C6 = (2, 3, 4, 5, 6, 7)
C5 = (2, 3, 5, 6, 7)
D_ZERO = 0.248288649664602  # extra length of cable 5 at which its tension in 345678 is ~0
WIDTH_RATIO = 10.0
DPS = 50
reference = certify.certify_configuration_reference


def seg_dict(seg: WinchSegment) -> dict:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


@pytest.fixture(scope="module")
def setup() -> runner.Setup:
    return runner.build(load_case())


@pytest.fixture(scope="module")
def scenario(setup: runner.Setup) -> tuple[list[WinchSegment], np.ndarray]:
    """Three 1 ms segments; the tracker (compiled kernel) enters 34678 in the first."""
    model = setup.model
    p, rot = np.array([1.0, 0.0, 2.0]), np.eye(3)
    rho = inverse_kinematics(model, p, rot)
    rho[:2] += 0.05
    rho[4] += D_ZERO - 1.5e-3
    trk = initial_tracker(model, setup.tracker.settings, C6, unknowns_from_pose(model, p, rot))
    vel = np.zeros(8)
    vel[4] = 3.0
    segs, lengths = [], rho.copy()
    events = []
    for k in range(3):
        seg = WinchSegment(k, k * 1e-3, 1e-3, 0.005, lengths, vel, vel)
        rep = trk.process(seg)
        events += rep.events
        segs.append(seg)
        lengths = seg.length_at(1e-3)
    assert [(e.cause, e.after) for e in events] == [(Cause.TENSION_REACHED_ZERO, C5)], events
    assert trk.taut == C5 and trk.guess.shape == (17,)
    return segs, trk.guess.copy()


def _close(name: str, a: certify.Interval, b: certify.Interval, where: str) -> None:
    assert np.all(np.maximum(a.lo, b.lo) <= np.minimum(a.hi, b.hi)), f"{where}: {name} disjoint"
    wa, wb = a.hi - a.lo, b.hi - b.lo
    scale = np.maximum(np.abs(a.lo), np.abs(a.hi)) * 1e-14 + 1e-300
    ratio = (np.maximum(wa, wb) + scale) / (np.minimum(wa, wb) + scale)
    assert np.all(ratio <= WIDTH_RATIO), f"{where}: {name} widths differ by {ratio.max():.3g}x"


def _compare(vr: certify.Verdict, vf: certify.Verdict, where: str) -> bool:
    """Asserts agreement; returns False for a (tolerated) status mismatch."""
    assert {vr.status, vf.status} != {Status.FEASIBLE, Status.UNFEASIBLE}, where
    if vr.status != vf.status:
        return False
    assert vf.geometric == vr.geometric and vf.static == vr.static, where
    assert vf.violated == vr.violated and vf.straddling == vr.straddling, where
    assert (vf.box is None) == (vr.box is None), where
    if vr.box is None:
        return True
    assert vf.z is not None and vr.z is not None and vf.z.shape == vr.z.shape == (12 + len(vf.taut),)
    assert np.max(np.abs(vf.z - vr.z)) < 1e-9, where
    for name in ("box", "tensions", "margins"):
        _close(name, getattr(vr, name), getattr(vf, name), f"{where} {name}")
    assert vf.margins is not None and vf.tensions is not None
    assert vf.room == certify.decided_room(vf.margins, vf.tensions), where
    return True


@pytest.fixture(scope="module")
def cases(setup: runner.Setup, scenario: tuple[list[WinchSegment], np.ndarray]) -> list[tuple]:
    segs, guess = scenario
    rng = np.random.default_rng(20261215)
    out = []
    fives = list(combinations(range(8), 5))
    for seg in segs[1:]:
        for _ in range(12):
            a, b = np.sort(rng.uniform(0.0, seg.duration, 2))
            out.append((seg, C5, float(a), float(b), "random"))
            s = float(rng.uniform(0.0, seg.duration))
            out.append((seg, C5, s, s, "point"))
        for taut in fives[::4]:
            if taut != C5:
                a, b = np.sort(rng.uniform(0.0, seg.duration, 2))
                out.append((seg, taut, float(a), float(b), "other"))
    data_f, data_r = Data(setup.model), Data(setup.model)
    res = []
    for seg, taut, a, b, kind in out:
        vf = fastcert.certify_configuration_fast(setup.model, data_f, taut, seg, a, b, guess)
        vr = reference(setup.model, data_r, taut, seg, a, b, guess)
        res.append((seg, taut, a, b, kind, vr, vf))
    return res


def test_compiled_combined_agrees_with_reference(cases: list[tuple]) -> None:
    mismatches = [c[:5] for c in cases if not _compare(c[5], c[6], repr(c[:5]))]
    feasible = [c for c in cases if c[6].status == Status.FEASIBLE]
    assert len(feasible) >= 20
    assert any(c[6].status == Status.UNFEASIBLE for c in cases)
    assert len(mismatches) <= 2, mismatches


def test_warmed_chord_newton_agrees(setup: runner.Setup, scenario: tuple[list[WinchSegment], np.ndarray]) -> None:
    """Consecutive 50 us intervals with one warmed Data each: from the second call on
    the compiled kernel starts from the previous preconditioner (chord iterations)."""
    segs, guess = scenario
    data_f, data_r = Data(setup.model), Data(setup.model)
    zf, zr = guess.copy(), guess.copy()
    chord = 0
    for seg in segs[1:]:
        for k in range(20):
            a, b = k * 5e-5, (k + 1) * 5e-5
            warmed = C5 in data_f.preconditioners
            vf = fastcert.certify_configuration_fast(setup.model, data_f, C5, seg, a, b, zf)
            vr = reference(setup.model, data_r, C5, seg, a, b, zr)
            assert vf.status == vr.status == Status.FEASIBLE, (seg.sequence, k, vf.reason, vr.reason)
            assert _compare(vr, vf, f"walk seg {seg.sequence} step {k}")
            assert vf.z is not None and vr.z is not None
            zf, zr = vf.z, vr.z
            chord += warmed
            assert data_f.preconditioners[C5].shape == (17, 17)
    assert chord >= 38
    # the chord iterations themselves converge here (the kernel reports it in codes[C_CHORD])
    y = data_f.preconditioners[C5]
    codes, _ = fastcert._kernel(
        data_f.model_pack, segs[2].packed, 8, np.array(C5), 0.0, 5e-5, zf, 2.0, 0, y, True,
        np.empty((17, 17)), 0.0,
    )
    assert codes[fastcert.C_FAILURE] == 0 and codes[fastcert.C_CHORD] == 1


def test_compiled_combined_holds_the_mp_solution(setup: runner.Setup, cases: list[tuple]) -> None:
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    rng = np.random.default_rng(5)
    feasible = [c for c in cases if c[6].status == Status.FEASIBLE]
    checked = 0
    for seg, taut, a, b, _, _, vf in feasible[:: max(1, len(feasible) // 10)]:
        for s in {a, float(rng.uniform(a, b)) if b > a else a, b}:
            p, rot = pose_from_unknowns(setup.model, vf.z[:12])
            sol = mp_solve_configuration(robot, taut, mp_lengths(seg_dict(seg), s, DPS), p, rot, dps=DPS)
            with mp.workdps(DPS):
                for i in range(12):
                    assert mpmath.mpf(vf.box.lo[i]) <= sol.B_ref[i] <= mpmath.mpf(vf.box.hi[i]), (taut, s, i)
                for c in range(8):
                    if c in taut:
                        t = sol.tensions[c]
                        assert t > 0 and mpmath.mpf(vf.tensions.lo[c]) <= t <= mpmath.mpf(vf.tensions.hi[c])
                    else:
                        g = sol.margins[c]
                        assert g > 0 and mpmath.mpf(vf.margins.lo[c]) <= g <= mpmath.mpf(vf.margins.hi[c])
            checked += 1
    assert checked >= 10


def test_compiled_combined_unfeasible_is_right(setup: runner.Setup, cases: list[tuple]) -> None:
    """A certified violation of the compiled II-E kernel is a real one (mp solution)."""
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    bad = [c for c in cases if c[6].status == Status.UNFEASIBLE and c[6].box is not None]
    assert bad
    for seg, taut, a, b, _, _, vf in bad[:: max(1, len(bad) // 6)]:
        s = 0.5 * (a + b)
        p, rot = pose_from_unknowns(setup.model, vf.z[:12])
        sol = mp_solve_configuration(robot, taut, mp_lengths(seg_dict(seg), s, DPS), p, rot, dps=DPS)
        with mp.workdps(DPS):
            for i in range(12):
                assert mpmath.mpf(vf.box.lo[i]) <= sol.B_ref[i] <= mpmath.mpf(vf.box.hi[i]), (taut, i)
            for c in vf.violated:
                assert (sol.tensions[c] if c in taut else sol.margins[c]) < 0, (taut, c)
