"""The slack margins' second order split along the winches' common time constant
(``certify._split_second_order``, the kernel's ``_split_second_order``): V_k'(s) = K_k eps(s) with
one factor eps for every cable, so the slack winch's acceleration and the pose's response to the
taut winches' are enclosed as one coefficient of eps.

CoGiRo leaving a hold (the first two legs of the 5 s waypoint plan of scripts/bench_forecast.py:
(1, 0, 2) m to (0.4, 0.5, 2.3) m in 1.2 s, held 0.5 s, then on towards (-0.3, 0.2, 1.8) m): at rest
the controller brings the slack cables within nanometres of taut, and as the platform sets off
their margins stay below a few micrometres while each winch accelerates.  Checked:

* every segment of the departure (1.80 to 1.95 s) is certified FEASIBLE whole, in one
  certification; without the split stage most of them are not (the numpy reference with the stage
  replaced by the identity), with it the reference agrees with the kernel;
* soundness against the references that share no code with cdpr_monitor (test/oracles): at sample
  times of those verdicts the 50-digit solution lies inside the pose box, tensions and slack
  margins, and the float solvers (6-subset enumeration, energy minimisation) find the verdict's
  taut set;
* :func:`cdpr_monitor.winch.acceleration_factors` and the kernel's twin: K eps(s) holds V'(s) of
  every cable at 50 digits, for exact and bounded segments.
"""

from __future__ import annotations

import pathlib

import mpmath
import numpy as np
import pytest
from mpmath import mp

from cdpr_monitor import certify, fastcert, runner, winch
from cdpr_monitor.certify import Data, Status
from cdpr_monitor.params import load_case
from helpers.cases import BENCH_PLAN, waypoint_case
from helpers.soundness import check_verdicts
from oracles.mp_reference import load_robot_yaml

PARAMS = pathlib.Path(__file__).resolve().parents[2] / "params"
DURATION = 1.95  # s
DEPARTURE = (1.80, 1.95)  # s: the platform sets off from the hold at 1.7 s
N_ORACLE = 10


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> runner.RunResult:
    folder = tmp_path_factory.mktemp("hold_departure")
    case = waypoint_case(folder, "hold_departure", BENCH_PLAN[:4])
    return runner.run_case(load_case(case), DURATION, keep=True)


def _departure(run: runner.RunResult) -> list[int]:
    return [i for i, seg in enumerate(run.segments) if DEPARTURE[0] <= seg.start < DEPARTURE[1]]


def test_departure_certified_whole(run: runner.RunResult, monkeypatch: pytest.MonkeyPatch) -> None:
    dep = _departure(run)
    assert len(dep) == 150
    for i in dep:
        rep = run.reports[i]
        assert rep.status == Status.FEASIBLE and rep.work == 1, (i, rep.status, rep.work, rep.reason)
    model = runner.build(load_case()).model
    data = Data(model)
    sample = dep[::10]
    with_split = []
    for i in sample:
        seg, v = run.segments[i], run.reports[i].verdict
        assert v is not None
        with_split.append(certify.certify_configuration_reference(model, data, v.taut, seg, 0.0, seg.duration, v.z))
    monkeypatch.setattr(certify, "_split_second_order", lambda *args: args[-1])
    without = [certify.certify_configuration_reference(model, data, run.reports[i].verdict.taut, run.segments[i],
                                                       0.0, run.segments[i].duration, run.reports[i].verdict.z)
               for i in sample]
    assert all(v.status == Status.FEASIBLE for v in with_split), [v.reason for v in with_split]
    assert sum(v.status != Status.FEASIBLE for v in without) > len(sample) // 2, [v.status for v in without]
    # the reference's margins are the kernel's (the same formulas; a few ulps apart)
    for i, v in zip(sample, with_split, strict=True):
        k = run.reports[i].verdict
        assert np.all(np.maximum(v.margins.lo, k.margins.lo) <= np.minimum(v.margins.hi, k.margins.hi)), i


def test_departure_verdicts_against_the_oracles(run: runner.RunResult) -> None:
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    ok = [i for i, r in enumerate(run.reports) if r.verdict is not None and r.verdict.status == Status.FEASIBLE]
    dep = _departure(run)
    walk = [ok[int(k)] for k in np.linspace(0, ok.index(dep[0]) - 1, 60)]  # steps of about 30 ms
    picked = [dep[int(k)] for k in np.linspace(0, len(dep) - 1, N_ORACLE)]

    def times(v: certify.Verdict) -> list[float]:
        return [v.s_lo, 0.5 * (v.s_lo + v.s_hi), v.s_hi]

    tally = check_verdicts(run, robot, sorted(set(walk) | set(picked)), times, float_at=(1,))
    assert tally.mp >= 3 * (len(set(walk)) + N_ORACLE) - 3
    assert tally.enumeration >= N_ORACLE, tally


def _mp_acceleration(seg: winch.WinchSegment, s: float, t_a: mpmath.mpf, v0: np.ndarray) -> list:
    return [(mpmath.mpf(float(c)) - mpmath.mpf(float(v))) * mpmath.exp(-mpmath.mpf(s) / t_a) / t_a
            for c, v in zip(seg.commanded, v0, strict=True)]


@pytest.mark.parametrize("bounded", [False, True])
def test_acceleration_factors_hold_v_prime(run: runner.RunResult, bounded: bool) -> None:
    rng = np.random.default_rng(7)
    m = 8
    for i in _departure(run)[::25]:
        seg = run.segments[i]
        if bounded:
            seg = seg.with_bounds(1e-9, 2e-6, 0.05)
        d = seg.duration
        for s_lo, s_hi in ((0.0, d), (0.3 * d, 0.7 * d), (0.5 * d, 0.5 * d)):
            k, eps = winch.acceleration_factors(seg, s_lo, s_hi)
            klo, khi = np.empty(m), np.empty(m)
            elo, ehi = fastcert._acceleration_factors(seg.packed, m, s_lo, s_hi, klo, khi)
            with mp.workdps(50):
                for _ in range(3):
                    s = float(rng.uniform(s_lo, s_hi))
                    if bounded:
                        t_a = mpmath.mpf(float(rng.uniform(0.95, 1.05) * seg.time_constant))
                        v0 = seg.velocity + rng.uniform(-2e-6, 2e-6, m)
                    else:
                        t_a, v0 = mpmath.mpf(float(seg.time_constant)), seg.velocity
                    e = mpmath.exp(-mpmath.mpf(s) / t_a) / t_a
                    assert mpmath.mpf(float(eps.lo)) <= e <= mpmath.mpf(float(eps.hi))
                    assert mpmath.mpf(elo) <= e <= mpmath.mpf(ehi)
                    for c, acc in enumerate(_mp_acceleration(seg, s, t_a, v0)):
                        kc = acc / e
                        assert mpmath.mpf(float(k.lo[c])) <= kc <= mpmath.mpf(float(k.hi[c])), (i, c)
                        assert mpmath.mpf(klo[c]) <= kc <= mpmath.mpf(khi[c]), (i, c)
