"""The compiled certifier kernel (cdpr_monitor.fastcert) against the numpy reference
(cdpr_monitor.certify) and against the independent 50-digit oracle (test/oracles).

Cases come from a real run of the paper's case: the tracker (driven by the fast kernel)
over the first N_SEGMENTS winch segments, which include the configuration changes near
t = 0.0934 s.  For each segment its configuration is certified on random sub-intervals,
at single points (s_lo == s_hi), on short intervals around the changes, and with wrong
configurations.  Checks:

* agreement: the two verdicts never disagree decisively (FEASIBLE vs UNFEASIBLE), the
  statuses are equal on all but a few cases, the boxes / tensions / margins of both
  intersect and neither is more than WIDTH_RATIO times wider than the other;
* soundness: at random times of certified intervals the mpmath solution (lengths from
  the 50-digit winch formula) lies inside the fast kernel's box, tensions and margins;
* the building blocks: bit-level nextafter, the exp enclosure, the winch enclosure.
"""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import mpmath
import numpy as np
import pytest
from mpmath import mp

from cdpr_monitor import certify, fastcert, runner, tracker, winch
from cdpr_monitor.certify import Data, Status, Verdict
from cdpr_monitor.interval import exp_scalar
from cdpr_monitor.kinematics import pose_from_unknowns
from cdpr_monitor.params import load_case
from oracles.mp_reference import load_robot_yaml, mp_lengths, mp_solve_configuration

PARAMS = Path(__file__).resolve().parents[2] / "params"
N_SEGMENTS = 130  # 0.13 s: the first configuration changes are near 0.0934 s
N_CASES = 200
N_MP = 24
N_WRONG = 40
WIDTH_RATIO = 10.0
DPS = 50
DECISIVE = (Status.FEASIBLE, Status.UNFEASIBLE)

# the pure numpy reference, also once certify.py dispatches to the kernel
reference = getattr(certify, "certify_configuration_reference", certify.certify_configuration)


def seg_dict(seg: winch.WinchSegment) -> dict:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


class Case:
    def __init__(self, seg: winch.WinchSegment, taut: tuple[int, ...], s_lo: float, s_hi: float,
                 guess: np.ndarray, kind: str) -> None:
        self.seg, self.taut, self.s_lo, self.s_hi, self.guess, self.kind = seg, taut, s_lo, s_hi, guess, kind

    def __repr__(self) -> str:
        return f"{self.kind} seg {self.seg.sequence} {self.taut} [{self.s_lo!r}, {self.s_hi!r}]"


@pytest.fixture(scope="module")
def setup() -> runner.Setup:
    return runner.build(load_case())


@pytest.fixture(scope="module")
def cases(setup: runner.Setup) -> list[Case]:
    """Tracker run (fast kernel) and the cases drawn from it."""
    rng = np.random.default_rng(20261212)
    trk = setup.tracker
    states: list[tuple[winch.WinchSegment, tuple[int, ...], np.ndarray, tracker.SegmentReport]] = []
    assert trk.settings.backend == "compiled"
    for _ in range(N_SEGMENTS):
        seg = setup.controller.next_segment()
        assert trk.taut is not None
        before, guess = trk.taut, trk.guess.copy()
        rep = trk.process(seg)
        states.append((seg, before, guess, rep))
    events = [(seg, ev) for seg, _, _, rep in states for ev in rep.events]
    assert events, "the run should have configuration changes"
    assert all(ev.certified for _, ev in events)
    out: list[Case] = []
    m = setup.model.n_cables
    for k, (seg, taut, guess, _) in enumerate(states):
        d = seg.duration
        if len(taut) != 6:
            continue
        if k % 2 == 0 or 88 <= k <= 98:
            a, b = np.sort(rng.uniform(0.0, d, 2))
            out.append(Case(seg, taut, float(a), float(b), guess, "random"))
        if k % 3 == 0:
            s = float(rng.uniform(0.0, d))
            out.append(Case(seg, taut, s, s, guess, "point"))
    # around every change: short intervals and points on both sides, both configurations
    for seg, ev in events:
        t_ev = 0.5 * (ev.t_lower + ev.t_upper) - seg.start
        guess = next(g for s2, _, g, _ in states if s2 is seg)
        for taut in (ev.before, ev.after):
            if len(taut) != 6:
                continue
            for w in (1e-9, 1e-7, 1e-5, 1e-4):
                lo, hi = max(0.0, t_ev - w), min(seg.duration, t_ev + w)
                out.append(Case(seg, taut, lo, hi, guess, "event"))
                out.append(Case(seg, taut, lo, lo, guess, "event point"))
                out.append(Case(seg, taut, hi, hi, guess, "event point"))
                out.append(Case(seg, taut, lo, t_ev - 0.5 * w if t_ev - 0.5 * w > lo else lo, guess, "event"))
    # wrong configurations (must not come out FEASIBLE)
    subsets = list(combinations(range(m), 6))
    n_wrong = 0
    while len(out) < N_CASES or n_wrong < N_WRONG:
        n_wrong += 1
        seg, taut, guess, _ = states[int(rng.integers(len(states)))]
        wrong = subsets[int(rng.integers(len(subsets)))]
        if wrong == taut:
            continue
        a, b = np.sort(rng.uniform(0.0, seg.duration, 2))
        out.append(Case(seg, wrong, float(a), float(b) if rng.uniform() < 0.7 else float(a), guess, "wrong"))
    return out


@pytest.fixture(scope="module")
def verdicts(setup: runner.Setup, cases: list[Case]) -> list[tuple[Case, Verdict, Verdict]]:
    model = setup.model
    out = []
    for c in cases:
        vr = reference(model, Data(model), c.taut, c.seg, c.s_lo, c.s_hi, c.guess)
        vf = fastcert.certify_configuration_fast(model, Data(model), c.taut, c.seg, c.s_lo, c.s_hi, c.guess)
        out.append((c, vr, vf))
    return out


def _check_close(name: str, a, b, where: str) -> None:
    lo = np.maximum(a.lo, b.lo)
    hi = np.minimum(a.hi, b.hi)
    assert np.all(lo <= hi), f"{where}: {name} of reference and fast do not intersect"
    wa = a.hi - a.lo
    wb = b.hi - b.lo
    # exact zeros (dominant margins, slack tensions) on both sides, else a width ratio
    scale = np.maximum(np.abs(a.lo), np.abs(a.hi)) * 1e-14 + 1e-300
    ratio = (np.maximum(wa, wb) + scale) / (np.minimum(wa, wb) + scale)
    assert np.all(ratio <= WIDTH_RATIO), f"{where}: {name} widths differ by {ratio.max():.3g}x"


def test_cases_cover_the_run(cases: list[Case], verdicts: list) -> None:
    kinds = {c.kind for c in cases}
    assert {"random", "point", "event", "event point", "wrong"} <= kinds
    assert len(cases) >= N_CASES
    st = [vf.status for _, _, vf in verdicts]
    assert st.count(Status.FEASIBLE) >= 50
    assert st.count(Status.UNFEASIBLE) >= 10
    assert st.count(Status.UNCERTAIN) >= 1


def test_fast_agrees_with_reference(verdicts: list) -> None:
    mismatches = []
    for c, vr, vf in verdicts:
        where = repr(c)
        assert {vr.status, vf.status} != set(DECISIVE), f"{where}: reference {vr.status!r}, fast {vf.status!r}"
        if vr.status != vf.status:
            mismatches.append(where)
            continue
        assert vf.taut == vr.taut and vf.s_lo == vr.s_lo and vf.s_hi == vr.s_hi
        assert vf.geometric == vr.geometric and vf.static == vr.static, where
        assert vf.violated == vr.violated and vf.straddling == vr.straddling, where
        assert vf.reason == vr.reason and vf.failure == vr.failure, where
        assert (vf.box is None) == (vr.box is None), where
        if (vr.z is None) != (vf.z is None):
            mismatches.append(where)
        if vr.box is None:
            continue
        assert vf.z is not None and vr.z is not None
        assert np.max(np.abs(vf.z - vr.z)) < 1e-9, where
        for name in ("box", "tensions", "margins"):
            _check_close(name, getattr(vr, name), getattr(vf, name), f"{where} {name}")
        # the kernel's Verdict.room is certify.decided_room of its own enclosures
        assert vf.margins is not None and vf.tensions is not None
        assert vf.room == certify.decided_room(vf.margins, vf.tensions), where
        assert vr.margins is not None and vr.tensions is not None
        assert vr.room == certify.decided_room(vr.margins, vr.tensions), where
    assert len(mismatches) <= max(2, len(verdicts) // 50), mismatches


def test_wrong_configurations_are_not_feasible(verdicts: list) -> None:
    wrong = [(c, vr, vf) for c, vr, vf in verdicts if c.kind == "wrong"]
    assert len(wrong) >= 20
    for c, vr, vf in wrong:
        assert vf.status != Status.FEASIBLE or vr.status == Status.FEASIBLE, repr(c)


def test_fast_verdicts_hold_the_mp_solution(setup: runner.Setup, verdicts: list) -> None:
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    rng = np.random.default_rng(7)
    feasible = [(c, vf) for c, _, vf in verdicts if vf.status == Status.FEASIBLE]
    picks = [feasible[int(k)] for k in np.linspace(0, len(feasible) - 1, N_MP)]
    picks += [(c, vf) for c, _, vf in verdicts if c.kind.startswith("event") and vf.status == Status.FEASIBLE][:8]
    checked = 0
    for c, vf in picks:
        assert vf.box is not None and vf.tensions is not None and vf.margins is not None and vf.z is not None
        s = float(rng.uniform(c.s_lo, c.s_hi)) if c.s_hi > c.s_lo else c.s_lo
        for s_eval in {c.s_lo, s, c.s_hi}:
            rho = mp_lengths(seg_dict(c.seg), s_eval, DPS)
            p, rot = pose_from_unknowns(setup.model, vf.z)
            sol = mp_solve_configuration(robot, c.taut, rho, p, rot, dps=DPS)
            with mp.workdps(DPS):
                for i in range(12):
                    assert mpmath.mpf(vf.box.lo[i]) <= sol.B_ref[i] <= mpmath.mpf(vf.box.hi[i]), (c, i)
                for j in range(setup.model.n_cables):
                    if j in c.taut:
                        t = sol.tensions[j]
                        assert mpmath.mpf(vf.tensions.lo[j]) <= t <= mpmath.mpf(vf.tensions.hi[j]), (c, j)
                    else:
                        g = sol.margins[j]
                        assert mpmath.mpf(vf.margins.lo[j]) <= g <= mpmath.mpf(vf.margins.hi[j]), (c, j)
            checked += 1
    assert checked >= N_MP


def test_unfeasible_verdicts_are_right(setup: runner.Setup, verdicts: list) -> None:
    """A certified violation of the fast kernel is a real one (mp solution of the same
    configuration at the middle of the interval)."""
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    bad = [(c, vf) for c, _, vf in verdicts if vf.status == Status.UNFEASIBLE and vf.box is not None]
    for c, vf in bad[:: max(1, len(bad) // 8)]:
        assert vf.z is not None and vf.box is not None
        s = 0.5 * (c.s_lo + c.s_hi)
        rho = mp_lengths(seg_dict(c.seg), s, DPS)
        p, rot = pose_from_unknowns(setup.model, vf.z)
        sol = mp_solve_configuration(robot, c.taut, rho, p, rot, dps=DPS)
        with mp.workdps(DPS):
            for i in range(12):
                assert mpmath.mpf(vf.box.lo[i]) <= sol.B_ref[i] <= mpmath.mpf(vf.box.hi[i]), (c, i)
            for j in vf.violated:
                value = sol.tensions[j] if j in c.taut else sol.margins[j]
                assert value < 0, (c, j, value)


def test_nextafter_is_bit_exact() -> None:
    tiny = 5e-324
    x = np.array([0.0, -0.0, tiny, -tiny, 2.2250738585072014e-308, -2.2250738585072014e-308,
                  1.0, -1.0, 1e308, -1e308, np.finfo(float).max, -np.finfo(float).max, 0.1, -3.7e-200, -np.inf])
    x = np.concatenate([x, np.random.default_rng(1).standard_normal(1000) * 10.0 ** np.arange(-20, 20, 0.04)])
    lo, hi = fastcert.nextafter_check(x)
    with np.errstate(over="ignore"):
        assert np.array_equal(hi, np.nextafter(x, np.inf))
        assert np.array_equal(lo, np.nextafter(x, -np.inf))
    lo, hi = fastcert.nextafter_check(np.array([np.inf]))
    assert hi[0] == np.inf and lo[0] == np.finfo(float).max


def test_exp_enclosure_is_rigorous() -> None:
    rng = np.random.default_rng(3)
    xs = np.concatenate([[0.0, -0.5, 0.5, -1.0, 1.0, -0.2, 3.0, -700.0], rng.uniform(-40, 5, 300)])
    with mp.workdps(40):
        for x in xs:
            lo, hi = fastcert._exp_enclosure(float(x))
            e = mpmath.exp(mpmath.mpf(float(x)))
            assert mpmath.mpf(lo) <= e <= mpmath.mpf(hi), x
            rlo, rhi = exp_scalar(float(x))  # the same method in Python
            assert max(lo, rlo) <= min(hi, rhi)
            assert hi - lo <= 2.0 * (rhi - rlo) + 1e-300, x
            if abs(x) <= 0.5:
                assert hi - lo <= 32 * np.spacing(float(e)), x


def test_length_enclosure_matches_winch(setup: runner.Setup, cases: list[Case]) -> None:
    m = setup.model.n_cables
    for c in cases[:: max(1, len(cases) // 60)]:
        spk = c.seg.packed
        r0, v0, vc, ta, _ = fastcert.segment_layout(m)
        rlo, rhi, vlo, vhi = (np.empty(m) for _ in range(4))
        fastcert._length_enclosure(spk[r0 : r0 + m], spk[v0 : v0 + m], spk[vc : vc + m], spk[ta], c.s_lo, c.s_hi,
                                   rlo, rhi, vlo, vhi)
        ref = winch.length_enclosure(c.seg, c.s_lo, c.s_hi)
        vref = winch.velocity_enclosure(c.seg, c.s_lo, c.s_hi)
        assert np.all(np.maximum(rlo, ref.lo) <= np.minimum(rhi, ref.hi))
        assert np.all(rhi - rlo <= 4 * (ref.hi - ref.lo) + 1e-15)
        assert np.all(np.maximum(vlo, vref.lo) <= np.minimum(vhi, vref.hi))
        with mp.workdps(DPS):
            for s in (c.s_lo, 0.5 * (c.s_lo + c.s_hi), c.s_hi):
                for i, r in enumerate(mp_lengths(seg_dict(c.seg), s, DPS)):
                    assert mpmath.mpf(rlo[i]) <= r <= mpmath.mpf(rhi[i])


def test_other_sizes_go_to_the_reference(setup: runner.Setup, cases: list[Case]) -> None:
    c = cases[0]
    five = c.taut[:5]
    vr = reference(setup.model, Data(setup.model), five, c.seg, c.s_lo, c.s_hi, c.guess)
    vf = fastcert.certify_configuration_fast(setup.model, Data(setup.model), five, c.seg, c.s_lo, c.s_hi, c.guess)
    assert vf.status == vr.status and vf.reason == vr.reason
    data = Data(setup.model)
    fastcert.certify_configuration_fast(setup.model, data, c.taut, c.seg, c.s_lo, c.s_hi, c.guess)
    assert data.certifications == 1
    with pytest.raises(ValueError):
        fastcert.certify_configuration_fast(setup.model, data, c.taut, c.seg, 0.5, 0.4, c.guess)
    with pytest.raises(ValueError):
        fastcert.certify_configuration_fast(setup.model, data, c.taut, c.seg, c.s_lo, c.s_hi, c.guess, method="lu")


def test_krawczyk_statics_agree(setup: runner.Setup, verdicts: list) -> None:
    """method="krawczyk" (linear.krawczyk_solve) on the certified cases."""
    n = 0
    for c, _, _ in verdicts[::3]:
        vr = reference(setup.model, Data(setup.model), c.taut, c.seg, c.s_lo, c.s_hi, c.guess, 2.0, "krawczyk")
        vf = fastcert.certify_configuration_fast(setup.model, Data(setup.model), c.taut, c.seg, c.s_lo, c.s_hi, c.guess,
                                                 2.0, "krawczyk")
        assert vf.status == vr.status and vf.reason == vr.reason and vf.failure == vr.failure, repr(c)
        assert vf.violated == vr.violated and vf.straddling == vr.straddling, repr(c)
        if vr.box is not None and vf.box is not None:
            n += 1
            for name in ("box", "tensions", "margins"):
                _check_close(name, getattr(vr, name), getattr(vf, name), f"{c!r} {name}")
    assert n >= 30


@pytest.mark.parametrize("robot_file", ["robot_6cable.yaml", "robot_12cable.yaml", "cogiro.yaml"])
def test_other_robots_agree(robot_file: str) -> None:
    """m = 6 (no slack cable), m = 12, and synthetic segments with moving winches."""
    from cdpr_monitor.kinematics import inverse_kinematics, unknowns_from_pose
    from cdpr_monitor.model import Model
    from cdpr_monitor.params import load_robot

    model = Model.from_params(load_robot(PARAMS / robot_file))
    m = model.n_cables
    rng = np.random.default_rng(11)
    subsets = list(combinations(range(m), 6))
    n_decisive = 0
    mismatches = []
    for trial in range(30):
        p = np.array([0.0, 0.0, 2.0]) + rng.uniform(-0.5, 0.5, 3)
        rot = np.eye(3)
        rho0 = inverse_kinematics(model, p, rot) + np.where(rng.uniform(size=m) < 0.3, rng.uniform(0, 0.02, m), 0.0)
        seg = winch.WinchSegment(
            sequence=trial, start=0.0, duration=1e-3, time_constant=5e-3, length=rho0,
            velocity=rng.uniform(-0.05, 0.05, m), commanded=rng.uniform(-0.1, 0.1, m),
        )
        guess = unknowns_from_pose(model, p, rot)
        taut = subsets[int(rng.integers(len(subsets)))]
        a, b = np.sort(rng.uniform(0.0, 1e-3, 2))
        for s_lo, s_hi in ((float(a), float(b)), (float(a), float(a)), (0.0, 1e-3)):
            vr = reference(model, Data(model), taut, seg, s_lo, s_hi, guess)
            vf = fastcert.certify_configuration_fast(model, Data(model), taut, seg, s_lo, s_hi, guess)
            where = f"{robot_file} trial {trial} {taut} [{s_lo}, {s_hi}]"
            assert {vr.status, vf.status} != set(DECISIVE), where
            if vr.status != vf.status:
                mismatches.append(where)
                continue
            n_decisive += vr.status in DECISIVE
            assert vf.violated == vr.violated and vf.straddling == vr.straddling, where
            assert vf.reason == vr.reason and vf.failure == vr.failure, where
            if vr.box is not None and vf.box is not None:
                for name in ("box", "tensions", "margins"):
                    _check_close(name, getattr(vr, name), getattr(vf, name), f"{where} {name}")
    print(f"\n{robot_file}: {n_decisive} decisive, status mismatches {mismatches}")
    assert n_decisive >= 10
    assert len(mismatches) <= 2, mismatches
