"""Constructed near-degenerate cases: no certificate may be issued where none is true.

* two slack cables that become taut at the same instant (within ~1e-14 s, far below
  the tracker's epsilon): the tracker must report OVERCONSTRAINED or UNCERTAIN and
  certify no event; a positive control with the two instants 2e-6 s apart gets two
  certified, correct events;
* tangential contact of a slack cable (its margin touches +-1e-12 m at a minimum):
  no certified event when it never touches, no event-free FEASIBLE segment when it does;
* a 6-cable robot whose six cable lines all meet the z axis at the home pose (the
  rotation about z is a first-order motion: the geometric Jacobian and the wrench
  matrix are singular, exactly, every number a dyadic float): UNCERTAIN, and the same
  with the exit points moved by 1e-9 m (near-singular);
* reference points nearly coplanar (det 1e-6 of the scale): any certificate is sound;
  exactly coplanar ones are rejected;
* more than 6 cables requested: OVERCONSTRAINED; NaN / non-positive lengths rejected.

Ground truth is computed with the 50-digit oracle (test/oracles/mp_reference.py).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mpmath
import numpy as np
import pytest
import yaml
from mpmath import mp

from cdpr_monitor import runner
from cdpr_monitor.certify import Data, Status, certify_configuration
from cdpr_monitor.controller import WinchController
from cdpr_monitor.model import Model, ModelError
from cdpr_monitor.params import load_case, load_robot
from cdpr_monitor.tracker import Cause, TrackerSettings, initial_tracker
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_length, mp_solve_configuration, mp_translated_lengths

PARAMS = Path(__file__).resolve().parents[2] / "params"
DPS = 50
C345678 = (2, 3, 4, 5, 6, 7)
T_A = 0.005
DURATION = 0.001


def mpf(x: float) -> mpmath.mpf:
    return mpmath.mpf(float(x))


@pytest.fixture(scope="module")
def paper() -> dict:
    """The paper's robot at the pose (1, 0, 2), R = I, configuration 345678 with fixed
    lengths (50-digit pose; D_j = |A_j B_j| of the slack cables 1 and 2)."""
    case = load_case()
    model = Model.from_params(case.robot)
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    rho = mp_translated_lengths(robot, [1, 0, 2], DPS)
    with mp.workdps(DPS):
        rho[0] += 0.05
        rho[1] += 0.05
        sol = mp_solve_configuration(robot, C345678, rho, np.array([1.0, 0.0, 2.0]), np.eye(3), dps=DPS)
        dist = [mpf(rho[i]) - sol.margins[i] for i in range(robot["m"])]
    return {
        "case": case,
        "model": model,
        "robot": robot,
        "rho": np.array(rho),
        "sol": sol,
        "dist": dist,
        "x0": np.array([float(v) for v in sol.B_ref]),
        "settings": TrackerSettings.from_params(case.tracker),
    }


def _segment(rho0: np.ndarray, v0: np.ndarray, vc: np.ndarray) -> WinchSegment:
    return WinchSegment(0, 0.0, DURATION, T_A, rho0, v0, vc)


def _delta(v0: float, vc: float, s: object) -> mpmath.mpf:
    """Length change int_0^s V (m) of the first-order winch (50 digits)."""
    return mp_length(0.0, v0, vc, T_A, s, DPS)


def _crossing(rho0: float, v0: float, vc: float, dist: mpmath.mpf) -> mpmath.mpf:
    """Time at which rho0 + Delta(s) = dist (the pose is fixed: taut lengths constant)."""
    with mp.workdps(DPS):
        return mpmath.findroot(lambda s: mpf(rho0) + mp_length(0.0, v0, vc, T_A, s, DPS) - dist, (0.0, DURATION),
                               solver="anderson")


# -- two cables taut at the same instant ------------------------------------------------


@pytest.mark.parametrize("separation", [0.0, 2e-6])
def test_two_cables_taut_at_once(paper: dict, separation: float) -> None:
    """Cables 1 and 2 (slack, shortening) reach |A B| at s* (and s* + separation) while the
    six taut cables keep their lengths (so the pose is fixed and the instants are known)."""
    s_star = 4e-4
    v0, vc = 0.0, -0.2
    rho0 = paper["rho"].copy()
    for j, s in ((0, s_star), (1, s_star + separation)):
        with mp.workdps(DPS):
            rho0[j] = float(paper["dist"][j] - _delta(v0, vc, s))
    vel0 = np.zeros(8)
    cmd = np.zeros(8)
    cmd[:2] = vc
    seg = _segment(rho0, vel0, cmd)
    t0 = _crossing(rho0[0], v0, vc, paper["dist"][0])
    t1 = _crossing(rho0[1], v0, vc, paper["dist"][1])
    if separation == 0.0:
        assert abs(t0 - t1) < 1e-13  # simultaneous far below epsilon = 1e-9 s
    tracker = initial_tracker(paper["model"], paper["settings"], C345678, paper["x0"])
    rep = tracker.process(seg)
    print(f"\n[test_degenerate] separation {separation:g}: status {rep.status.name}, events {rep.events}, "
          f"reason {rep.reason!r}, mp instants {mpmath.nstr(t0, 15)}, {mpmath.nstr(t1, 15)}")
    if separation == 0.0:
        assert rep.status in (Status.OVERCONSTRAINED, Status.UNCERTAIN), rep
        assert not any(e.certified for e in rep.events), rep.events
        assert rep.verdict is None or rep.verdict.s_hi < float(t0)
    else:
        # positive control: resolved, first event certified with the right instant
        assert rep.events and rep.events[0].certified
        ev = rep.events[0]
        assert ev.cause == Cause.CABLE_BECAME_TAUT and ev.cable == 0 and ev.before == C345678
        with mp.workdps(DPS):
            assert mpf(ev.t_lower) <= t0 <= mpf(ev.t_upper)


# -- tangential contact -------------------------------------------------------------------


@pytest.mark.parametrize("gap", [1e-12, -1e-12, 1e-14, -1e-14, -1e-10])
def test_tangential_contact(paper: dict, gap: float) -> None:
    """Cable 1's velocity reverses at s* (V(s*) = 0): its margin has a minimum there,
    +gap. gap > 0: it never becomes taut, no event may be certified. gap < 0: it is taut
    on a short interval, the segment may not be certified event-free."""
    s_star = 5e-4
    v0 = -0.05
    with mp.workdps(DPS):
        e = mpmath.exp(-mpf(s_star) / T_A)
        vc = float(-v0 * e / (1 - e))
    rho0 = paper["rho"].copy()
    with mp.workdps(DPS):
        rho0[0] = float(paper["dist"][0] + gap - _delta(v0, vc, s_star))
        # the true minimum margin of the float data (V(s) = 0 at s_min)
        s_min = T_A * mpmath.log((mpf(v0) - mpf(vc)) / (-mpf(vc)))
        min_margin = mpf(rho0[0]) + _delta(v0, vc, s_min) - paper["dist"][0]
    assert (min_margin > 0) == (gap > 0) and abs(min_margin - gap) < 1e-14 + 1e-3 * abs(gap)
    vel0 = np.zeros(8)
    vel0[0] = v0
    cmd = np.zeros(8)
    cmd[0] = vc
    seg = _segment(rho0, vel0, cmd)
    tracker = initial_tracker(paper["model"], paper["settings"], C345678, paper["x0"])
    rep = tracker.process(seg)
    print(f"\n[test_degenerate] tangency gap {gap:g} (true min margin {mpmath.nstr(min_margin, 6)} m): "
          f"status {rep.status.name}, {len(rep.events)} events, reason {rep.reason[:120]!r}")
    if min_margin > 0:
        assert not any(ev.certified for ev in rep.events), rep.events
        if rep.status == Status.FEASIBLE:
            assert rep.taut == C345678
    else:
        assert not (rep.status == Status.FEASIBLE and not rep.events), rep
        with mp.workdps(DPS):
            first = mpmath.findroot(
                lambda s: mpf(rho0[0]) + _delta(v0, vc, s) - paper["dist"][0], (0.0, float(s_min)), solver="anderson"
            )
        for ev in rep.events[:1]:
            if ev.certified:
                assert mpf(ev.t_lower) <= first <= mpf(ev.t_upper)


@pytest.mark.parametrize(
    "gap",
    [
        1e-12,
        -1e-12,
        1e-14,
        -1e-14,
        -1e-10,
    ],
)
def test_tangential_contact_report_verdict_is_sound(paper: dict, gap: float) -> None:
    """Test (a) of test_soundness on the tangency case: the pose is fixed (taut lengths
    constant), so cable 1's exact margin is rho_1(s) - D_1; at every time of the report's
    FEASIBLE verdict (its interval, and the minimum s* if inside) it must lie in
    verdict.margins, and the 50-digit pose in verdict.box."""
    s_star = 5e-4
    v0 = -0.05
    with mp.workdps(DPS):
        e = mpmath.exp(-mpf(s_star) / T_A)
        vc = float(-v0 * e / (1 - e))
        rho0 = paper["rho"].copy()
        rho0[0] = float(paper["dist"][0] + gap - _delta(v0, vc, s_star))
        s_min = T_A * mpmath.log((mpf(v0) - mpf(vc)) / (-mpf(vc)))
    vel0 = np.zeros(8)
    vel0[0] = v0
    cmd = np.zeros(8)
    cmd[0] = vc
    tracker = initial_tracker(paper["model"], paper["settings"], C345678, paper["x0"])
    rep = tracker.process(_segment(rho0, vel0, cmd))
    v = rep.verdict
    if v is None or v.status != Status.FEASIBLE or v.taut != C345678:
        return
    rng = np.random.default_rng(1)
    times = [mpf(v.s_lo), mpf(v.s_hi)] + [mpf(v.s_lo + u * (v.s_hi - v.s_lo)) for u in rng.random(5)]
    if mpf(v.s_lo) <= s_min <= mpf(v.s_hi):
        times.append(s_min)
    sol = paper["sol"]
    for i in range(12):
        assert mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpf(v.box.hi[i])
    with mp.workdps(DPS):
        for s in times:
            g = mpf(rho0[0]) + _delta(v0, vc, s) - paper["dist"][0]
            assert mpf(v.margins.lo[0]) <= g <= mpf(v.margins.hi[0]), (
                f"verdict FEASIBLE on [{v.s_lo!r}, {v.s_hi!r}] (report {rep.status.name}): cable 1 margin at "
                f"s = {mpmath.nstr(s, 12)} is {mpmath.nstr(g, 6)} m, outside [{v.margins.lo[0]!r}, {v.margins.hi[0]!r}]"
            )


# -- a singular (lines meet one axis) and near-singular robot --------------------------

# Pythagorean quadruples (a, b, c, d): a^2 + b^2 + c^2 = d^2; u = (a, b, c) is a cable
# direction, b_i = p-relative attachment radially along (a, b): the line B_i + l u meets the
# z axis (l = -1/8); lengths |A_i B_i| = d exactly.
_LINES = [
    ((1, 2, 2, 3), 0.0),
    ((-2, 1, 2, 3), 0.0),
    ((-1, -2, 2, 3), 0.0),
    ((2, -1, 2, 3), 0.5),
    ((2, 3, 6, 7), 0.5),
    ((-3, -2, 6, 7), 0.5),
]
HOME = np.array([0.0, 0.0, 2.0])


def _singular_robot(shift: float, tmp_path: Path) -> tuple[Model, dict, np.ndarray]:
    exits, atts, lengths = [], [], []
    for (a, b, c, d), z in _LINES:
        bi = np.array([a / 8, b / 8, z])
        exits.append(HOME + bi + np.array([a, b, c], dtype=float))
        atts.append(bi)
        lengths.append(float(d))
    exits = np.array(exits)
    exits[0, 0] += shift
    exits[3, 1] -= shift
    doc = {
        "robot": {
            "name": "axis6",
            "source": "test construction",
            "gravity": [0.0, 0.0, -9.81],
            "platform_mass": 50.0,
            "centre_of_mass": [0.0, 0.0, 0.25],
            "reference_points": [1, 2, 3, 4],
            "cables": [
                {"exit_point": [float(v) for v in e], "attachment_point": [float(v) for v in b]}
                for e, b in zip(exits, atts)
            ],
        }
    }
    path = tmp_path / f"axis6_{shift:g}.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    model = Model.from_params(load_robot(path))
    rho = np.linalg.norm(exits - (HOME + np.array(atts)), axis=1)
    if shift == 0.0:
        assert list(rho) == lengths  # exact
    return model, load_robot_yaml(path), rho


@pytest.mark.parametrize("shift", [0.0, 1e-9])
def test_singular_wrench_configuration_not_certified(tmp_path: Path, shift: float) -> None:
    model, robot, rho = _singular_robot(shift, tmp_path)
    # the singularity is real: the wrench matrix (mpmath, at the home pose) has rank 5
    with mp.workdps(DPS):
        h = mpmath.matrix(6, 6)
        for i in range(6):
            bi = mpmath.matrix([mpf(v) for v in HOME]) + robot["b_mp"][i]
            u = robot["A_mp"][i] - bi
            mom = [bi[1] * u[2] - bi[2] * u[1], bi[2] * u[0] - bi[0] * u[2], bi[0] * u[1] - bi[1] * u[0]]
            for r in range(3):
                h[r, i], h[3 + r, i] = u[r], mom[r]
        sv = mpmath.svd_r(h, compute_uv=False)
        smallest = min(abs(sv[i]) for i in range(6))
    assert smallest < (1e-40 if shift == 0.0 else 1e-7), smallest
    x0 = np.concatenate([HOME + b for b in robot["b"][:4]])
    data = Data(model)
    seg = WinchSegment(0, 0.0, DURATION, T_A, rho, np.zeros(6), np.zeros(6))
    outcomes = []
    for s_lo, s_hi in ((0.0, 0.0), (0.0, DURATION), (2e-4, 2e-4 + 1e-9)):
        for guess in (x0, x0 + 1e-6, x0 + np.tile([1e-3, -1e-3, 0.0], 4)):
            v = certify_configuration(model, data, tuple(range(6)), seg, s_lo, s_hi, guess)
            outcomes.append(v.status.name)
            assert v.status != Status.FEASIBLE, (
                f"UNSOUND: singular configuration certified (shift {shift}): box {v.box}, tensions {v.tensions}"
            )
    print(f"\n[test_degenerate] lines-meet-an-axis robot, shift {shift:g}: {sorted(set(outcomes))}")


# -- nearly coplanar reference points ------------------------------------------------------


@pytest.mark.parametrize("offset", [3e-2, 3e-3, 1e-3, 1e-6])
def test_nearly_coplanar_reference_points_are_sound(paper: dict, tmp_path: Path, offset: float) -> None:
    """Reference point 4 moved to ``offset`` m from the plane of points 1, 2, 3 (the
    original is 0.19 m; Model accepts down to a relative det of 1e-9, the params loader's
    1e-3 test would reject the small ones): affine coefficients up to ~1/offset.  Every
    FEASIBLE verdict must contain the 50-digit solution; for the milder offsets at least
    one verdict is FEASIBLE (so that the check is exercised)."""
    robot_p = paper["case"].robot
    b = np.array(robot_p.attachment_points, dtype=float)
    normal = np.cross(b[1] - b[0], b[2] - b[0])
    normal /= np.linalg.norm(normal)
    b[3] = b[3] - normal * float(np.dot(b[3] - b[0], normal)) + offset * normal
    model = Model.from_params(dataclasses.replace(robot_p, attachment_points=b))
    assert float(np.max(np.abs(model.affine_mid))) > 0.1 / offset  # ill-conditioned parametrisation
    doc = yaml.safe_load((PARAMS / "cogiro.yaml").read_text())
    for i, c in enumerate(doc["robot"]["cables"]):
        c["attachment_point"] = [float(v) for v in b[i]]
    yml = tmp_path / "near_coplanar.yaml"
    yml.write_text(yaml.safe_dump(doc), encoding="utf-8")
    robot = load_robot_yaml(yml)
    p, rot = np.array([1.0, 0.0, 2.0]), np.eye(3)
    with mp.workdps(DPS):
        rho = []
        for i in range(8):
            d = robot["A_mp"][i] - mpmath.matrix([1, 0, 2]) - robot["b_mp"][i]
            rho.append(float(mpmath.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)))
    rho = np.array(rho)
    rho[:2] += 0.05
    cmd = np.full(8, 0.01)
    seg = WinchSegment(0, 0.0, DURATION, T_A, rho, np.zeros(8), cmd)
    x0 = np.concatenate([p + rot @ bb for bb in b[:4]])
    data = Data(model)
    outcomes = []
    for s_lo, s_hi in ((0.0, 0.0), (0.0, 1e-6), (0.0, DURATION)):
        v = certify_configuration(model, data, C345678, seg, s_lo, s_hi, x0)
        outcomes.append(v.status.name)
        if v.status != Status.FEASIBLE:
            continue
        for s in (s_lo, 0.5 * (s_lo + s_hi), s_hi):
            with mp.workdps(DPS):
                lengths = [mp_length(rho[i], 0.0, cmd[i], T_A, s, DPS) for i in range(8)]
                sol = mp_solve_configuration(robot, C345678, lengths, p, rot, dps=DPS)
            for i in range(12):
                assert mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpf(v.box.hi[i]), (offset, s_hi, i)
            for c in C345678:
                assert mpf(v.tensions.lo[c]) <= sol.tensions[c] <= mpf(v.tensions.hi[c]), (offset, s_hi, c)
            for c in (0, 1):
                assert mpf(v.margins.lo[c]) <= sol.margins[c] <= mpf(v.margins.hi[c]), (offset, s_hi, c)
    print(f"\n[test_degenerate] reference 4 at {offset:g} m from the plane of 1, 2, 3: {outcomes}")
    if offset >= 3e-3:
        assert "FEASIBLE" in outcomes


def test_coplanar_reference_points_rejected(paper: dict) -> None:
    robot_p = paper["case"].robot
    b = np.array(robot_p.attachment_points, dtype=float)
    b[3] = b[0] + 0.5 * (b[1] - b[0]) + 0.25 * (b[2] - b[0])  # in the plane of b1, b2, b3
    with pytest.raises(ModelError):
        Model.from_params(dataclasses.replace(robot_p, attachment_points=b))
    b[3] = b[0]  # coinciding
    with pytest.raises(ModelError):
        Model.from_params(dataclasses.replace(robot_p, attachment_points=b))


# -- more than 6 cables, bad lengths ----------------------------------------------------


@pytest.mark.parametrize("taut", [(0, 2, 3, 4, 5, 6, 7), tuple(range(8))])
def test_more_than_six_cables_overconstrained(paper: dict, taut: tuple[int, ...]) -> None:
    seg = _segment(paper["rho"], np.zeros(8), np.zeros(8))
    v = certify_configuration(paper["model"], Data(paper["model"]), taut, seg, 0.0, DURATION, paper["x0"])
    assert v.status == Status.OVERCONSTRAINED and v.box is None and v.tensions is None
    tracker = initial_tracker(paper["model"], paper["settings"], taut, paper["x0"])
    rep = tracker.process(seg)
    # declared at the start: refused (never certified), the tracker acquires instead (issue 19)
    ds = tracker.declared_start
    assert ds is not None and ds.refused and ds.status == Status.OVERCONSTRAINED and "overconstrained" in ds.reason
    assert rep.taut != taut and rep.events and rep.events[0].before == ()
    assert all(e.before != taut for e in rep.events)
    # in the course of a run (not declared): the segment is OVERCONSTRAINED, no configuration
    tracker = initial_tracker(paper["model"], paper["settings"], taut, paper["x0"])
    tracker._start_checked = True
    rep = tracker.process(seg)
    assert rep.status == Status.OVERCONSTRAINED and rep.taut is None and rep.verdict is None


def test_bad_lengths_rejected(paper: dict) -> None:
    model = paper["model"]
    case = paper["case"]
    traj = runner.build(case).trajectory
    for bad in (np.nan, np.inf, -1.0, 0.0):
        rho = paper["rho"].copy()
        rho[3] = bad
        with pytest.raises(ValueError):
            model.check_lengths(rho)
        with pytest.raises(ValueError):
            WinchController(model, case.controller, traj, rho, np.zeros(8))
    with pytest.raises(ValueError):
        model.check_lengths(paper["rho"][:7])
    seg = _segment(paper["rho"], np.zeros(8), np.zeros(8))
    for s_lo, s_hi in ((-1e-6, 1e-6), (5e-4, 1e-4), (0.0, 2 * DURATION)):
        with pytest.raises(ValueError):
            certify_configuration(model, Data(model), C345678, seg, s_lo, s_hi, paper["x0"])
    with pytest.raises(ValueError):
        certify_configuration(model, Data(model), C345678, _segment(paper["rho"][:7], np.zeros(7), np.zeros(7)),
                              0.0, DURATION, paper["x0"])


def _bad_cases() -> list:
    """NaN / infinite lengths, velocities, commands and a negated length, on a slack cable
    (cable 1) and a taut one (cable 4).  These once came out FEASIBLE (NaN compares as
    positive; equation (5) only sees rho**2); WinchSegment.check now rejects them."""
    out = []
    for field in ("length", "velocity", "commanded"):
        for cable, role in ((0, "slack"), (3, "taut")):
            for bad in [np.nan, np.inf, -np.inf] + (["negated"] if field == "length" else []):
                out.append(pytest.param(field, cable, bad, id=f"{field}-{role}-{bad}"))
    return out


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("field,cable,bad", _bad_cases())
def test_segment_with_bad_values_never_certified(paper: dict, field: str, cable: int, bad: object) -> None:
    """A segment with a NaN / infinite length, velocity or command, or a negative length,
    describes no robot: the certifier must raise ValueError (preferred) or at least not
    return FEASIBLE."""
    arrs = {"length": paper["rho"].copy(), "velocity": np.zeros(8), "commanded": np.zeros(8)}
    arrs[field][cable] = -arrs[field][cable] if bad == "negated" else bad
    try:
        seg = _segment(arrs["length"], arrs["velocity"], arrs["commanded"])
        v = certify_configuration(paper["model"], Data(paper["model"]), C345678, seg, 0.0, DURATION, paper["x0"])
    except (ValueError, ArithmeticError):
        return
    assert v.status != Status.FEASIBLE, (
        f"{field} {arrs[field][cable]} of cable {cable + 1} certified FEASIBLE: margins {v.margins}, "
        f"tensions {v.tensions}"
    )


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_tracker_never_certifies_a_nan_segment(paper: dict) -> None:
    rho = paper["rho"].copy()
    rho[0] = np.nan
    tracker = initial_tracker(paper["model"], paper["settings"], C345678, paper["x0"])
    try:
        rep = tracker.process(_segment(rho, np.zeros(8), np.zeros(8)))
    except ValueError:
        return
    assert rep.status != Status.FEASIBLE, rep
