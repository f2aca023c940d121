"""The Krawczyk test over an interval of time around the moving centre z + v (s - s_m)
(``certify.krawczyk_moving``, the kernel's ``_krawczyk_moving``), on a platform moving at about
1 m/s: CoGiRo on the first leg of a waypoint plan (from (1, 0, 2) m to (0.4, 0.5, 2.3) m in 1.2 s,
quintic, from the paper's start state).

Around a fixed centre the box must hold the whole path of the segment (about 1 mm at that speed)
and contract onto itself, which fails beyond about 0.6 ms there (the step was halved to about
0.4 ms: three certifications per segment, docs/performance.md); around the moving centre only the
deviation from the tangent is boxed.  Checked:

* every segment of the fast stretch is certified FEASIBLE whole, in one certification;
* soundness against the references that share no code with cdpr_monitor (test/oracles): at
  sample times of those verdicts the 50-digit solution lies inside the pose box, tensions and
  slack margins, and the float solvers (6-subset enumeration, energy minimisation) find the
  verdict's taut set;
* the compiled kernel and the numpy reference agree (status, intersecting boxes and tensions of
  nearly equal widths), and the reference's contraction has |C| of spectral radius < 1 over the
  tested hull (what makes the pose unique in the whole box, not only near the centre).
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from cdpr_monitor import certify, fastcert, runner
from cdpr_monitor.certify import Data, Status
from cdpr_monitor.interval import Interval
from cdpr_monitor.kinematics import geometric_jacobian, geometric_jacobian_interval, geometric_residual_interval
from cdpr_monitor.params import load_case
from cdpr_monitor.winch import length_enclosure, velocity_enclosure
from helpers.cases import BENCH_PLAN, waypoint_case
from helpers.soundness import check_verdicts
from oracles.mp_reference import load_robot_yaml

PARAMS = pathlib.Path(__file__).resolve().parents[2] / "params"
DURATION = 0.7  # s
FAST = (0.4, 0.7)  # s: the stretch at about 1 m/s
N_ORACLE = 12  # fast segments checked against the 50-digit solution (plus the walk up to them)


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> runner.RunResult:
    folder = tmp_path_factory.mktemp("fast_leg")
    case = waypoint_case(folder, "fast_leg", BENCH_PLAN[:2])
    return runner.run_case(load_case(case), DURATION, keep=True)


def _fast(run: runner.RunResult) -> list[int]:
    return [i for i, seg in enumerate(run.segments) if FAST[0] <= seg.start < FAST[1]]


def test_fast_segments_certified_whole(run: runner.RunResult) -> None:
    fast = _fast(run)
    assert len(fast) == 300
    widths = []
    for i in fast:
        rep = run.reports[i]
        assert rep.status == Status.FEASIBLE and rep.work == 1, (i, rep.status, rep.work)
        v = rep.verdict
        assert v is not None and (v.s_lo, v.s_hi) == (0.0, run.segments[i].duration)
        widths.append(float(np.max(v.box.hi - v.box.lo)))
    # the platform moves about 1 mm per segment here: a fixed centre's box could not contract
    assert min(widths) > 5e-4, min(widths)


def test_fast_verdicts_against_the_oracles(run: runner.RunResult) -> None:
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    ok = [i for i, r in enumerate(run.reports) if r.verdict is not None and r.verdict.status == Status.FEASIBLE]
    fast = _fast(run)
    # the walk of the 50-digit solver reaches the fast stretch in steps of about 20 ms
    walk = [ok[int(k)] for k in np.linspace(0, ok.index(fast[0]), 20)]
    picked = [fast[int(k)] for k in np.linspace(0, len(fast) - 1, N_ORACLE)]
    indices = sorted(set(walk) | set(picked))

    def times(v: certify.Verdict) -> list[float]:
        return [v.s_lo, 0.5 * (v.s_lo + v.s_hi), v.s_hi]

    tally = check_verdicts(run, robot, indices, times, float_at=(1,))
    assert tally.mp == 3 * len(indices)
    assert tally.enumeration >= N_ORACLE and tally.energy >= N_ORACLE // 2, tally


def test_kernel_and_reference_agree_on_fast_segments(run: runner.RunResult) -> None:
    model = runner.build(load_case()).model
    data = Data(model)
    for i in _fast(run)[::30]:
        seg, v = run.segments[i], run.reports[i].verdict
        assert v is not None
        guess = v.z
        ref = certify.certify_configuration_reference(model, data, v.taut, seg, 0.0, seg.duration, guess)
        fast = fastcert.certify_configuration_fast(model, data, v.taut, seg, 0.0, seg.duration, guess)
        assert ref.status == fast.status == Status.FEASIBLE, (i, ref.reason, fast.reason)
        for a, b in ((ref.box, fast.box), (ref.tensions, fast.tensions)):
            assert np.all(np.maximum(a.lo, b.lo) <= np.minimum(a.hi, b.hi)), i
            wa, wb = a.hi - a.lo, b.hi - b.lo
            assert np.all(wa <= 1.01 * wb + 1e-12) and np.all(wb <= 1.01 * wa + 1e-12), (i, wa, wb)


def test_contraction_spectral_radius_below_one(run: runner.RunResult) -> None:
    model = runner.build(load_case()).model
    for i in _fast(run)[::60]:
        seg, v = run.segments[i], run.reports[i].verdict
        assert v is not None
        t = np.asarray(v.taut, dtype=np.intp)
        s_lo, s_hi = 0.0, seg.duration
        s_m = 0.5 * (s_lo + s_hi)
        rho, rho_m = length_enclosure(seg, s_lo, s_hi), length_enclosure(seg, s_m, s_m)
        z = v.z
        res_m = geometric_residual_interval(model, z, rho_m, t)
        rate = Interval(np.zeros(12), np.zeros(12))
        rate[6:12] = (rho[t] * velocity_enclosure(seg, s_lo, s_hi)[t]) * -2.0
        ds = Interval(np.nextafter(s_lo - s_m, -np.inf), np.nextafter(s_hi - s_m, np.inf))
        kr = certify.krawczyk_moving(res_m, rate, ds, z, geometric_jacobian(model, z, t),
                                     lambda b, t=t: geometric_jacobian_interval(model, b, t), 2.0)
        assert np.all(kr.box.lo <= z) and np.all(z <= kr.box.hi)
        radius = float(np.max(np.abs(np.linalg.eigvals(kr.contraction.mag()))))
        assert 0.0 < radius < 1.0, (i, radius)
        # the tested hull holds the box: its Jacobian encloses the box's
        jb = geometric_jacobian_interval(model, kr.box, t)
        assert np.all(kr.jac.lo <= jb.lo) and np.all(jb.hi <= kr.jac.hi)
