"""Kinematics in the 12-unknown parametrisation (section II-B) and the model constants.

Independent references: robot data read from the YAML files by
:func:`oracles.mp_reference.load_robot_yaml`; the exact affine coefficients ``l_k``
(``OB_k = sum_i l_ki OB_ri``, ``sum_i l_ki = 1``) solved here with mpmath ``lu_solve``
at 60 digits; equations (4), (5) and the statics ``H lambda = w`` re-written here in
mpmath. Because every residual is quadratic, central differences are EXACT for the
Jacobian (and second differences for the Hessian) in exact arithmetic: computed with
``mp.workprec(4000)`` they give the true derivatives of the mp residual.
"""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import mpmath
import numpy as np
import pytest
import yaml
from mpmath import mp

from cdpr_monitor.interval import Interval
from cdpr_monitor.kinematics import (
    attachment_points_world,
    distances_interval,
    geometric_hessian,
    geometric_jacobian,
    geometric_jacobian_interval,
    geometric_residual,
    geometric_residual_interval,
    inverse_kinematics,
    pose_from_unknowns,
    position_box,
    rotation_from_rpy,
    unknowns_from_pose,
)
from cdpr_monitor.model import PAIRS, Model
from cdpr_monitor.params import load_robot
from cdpr_monitor.statics import (
    combined_jacobian,
    combined_jacobian_interval,
    combined_residual,
    combined_residual_interval,
    gravity_wrench_interval,
    solve_tensions,
    wrench_matrix_interval,
)
from oracles.mp_reference import load_robot_yaml, pose_to_b1234

PARAMS = Path(__file__).resolve().parents[2] / "params"
DATA = Path(__file__).resolve().parents[1] / "data"
# virtual reference points: declared (all four), and chosen automatically (RoboCrane: planar
# platform, shared attachment points: cables 1, 2, 4 and a virtual point)
ROBOTS = ["cogiro.yaml", "robot_6cable.yaml", "robot_12cable.yaml", "robot_robocrane.yaml",
          str(DATA / "robot_cogiro_virtual_refs.yaml")]
EXACT = 4000  # bits: + - * of the values below are exact
DPS = 60
COUNT = {"n": 0}


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    print(f"\n[test_kinematics] enclosure / agreement checks: {COUNT['n']}")


def mpf(x: float) -> mpmath.mpf:
    return mpmath.mpf(float(x))


def encl(lo: float, hi: float, v: mpmath.mpf, what: str) -> None:
    COUNT["n"] += 1
    assert mpf(lo) <= v <= mpf(hi), f"{what}: {mpmath.nstr(v, 20)} not in [{lo!r}, {hi!r}]"


class Ref:
    """Exact reference data of one robot (independent of cdpr_monitor)."""

    def __init__(self, name: str, ref: list | None = None) -> None:
        self.robot = load_robot_yaml(PARAMS / name)
        r = self.robot
        self.m = r["m"]
        if ref is not None:  # the certifier's automatic choice (the definition of its unknowns)
            r["ref"] = ref
        self.ref = r["ref"]
        # the reference points, platform frame: attachment points or virtual points
        self.bref = [r["b_mp"][i] if isinstance(i, int) else mpmath.matrix([mpf(v) for v in i])
                     for i in self.ref]
        with mp.workdps(DPS):
            basis = mpmath.matrix(4, 4)
            for c in range(4):
                for k in range(3):
                    basis[k, c] = self.bref[c][k]
                basis[3, c] = 1
            self.l = []
            for k in range(self.m):
                rhs = mpmath.matrix([r["b_mp"][k][0], r["b_mp"][k][1], r["b_mp"][k][2], 1])
                same = [i for i in range(4) if list(r["b_mp"][k]) == list(self.bref[i])]
                if same:  # exactly the unit vector (lu_solve would leave ~1e-64 residues)
                    self.l.append([mpmath.mpf(int(i == same[0])) for i in range(4)])
                    continue
                sol = mpmath.lu_solve(basis, rhs)
                self.l.append([sol[i] for i in range(4)])
            sol = mpmath.lu_solve(basis, mpmath.matrix([r["com_mp"][0], r["com_mp"][1], r["com_mp"][2], 1]))
            self.n = [sol[i] for i in range(4)]
            sol = mpmath.lu_solve(basis, mpmath.matrix([0, 0, 0, 1]))
            self.o = [sol[i] for i in range(4)]
        with mp.workprec(EXACT):
            self.d2 = []
            for i, j in PAIRS:
                bi, bj = self.bref[i], self.bref[j]
                self.d2.append(sum((bi[k] - bj[k]) ** 2 for k in range(3)))
            self.mg = [r["mass_mp"] * r["gravity_mp"][k] for k in range(3)]

    def point(self, coeffs: list, x: list) -> list:
        """sum_i c_i x_i for x (12,) mp values -> 3 mp values."""
        return [sum(coeffs[i] * x[3 * i + k] for i in range(4)) for k in range(3)]

    def residual(self, x: list, rho: list, taut: tuple[int, ...], lam: list | None = None) -> list:
        """Equations (4), (5) [and H lambda - w] at mp x (12,), mp rho (m,)."""
        out = []
        for (i, j), d2 in zip(PAIRS, self.d2):
            out.append(sum((x[3 * i + k] - x[3 * j + k]) ** 2 for k in range(3)) - d2)
        a = self.robot["A_mp"]
        bs = {k: self.point(self.l[k], x) for k in taut}
        for k in taut:
            out.append(sum((bs[k][c] - a[k][c]) ** 2 for c in range(3)) - rho[k] ** 2)
        if lam is not None:
            c = self.point(self.n, x)
            f = [sum(lam[j] * (a[k][q] - bs[k][q]) for j, k in enumerate(taut)) for q in range(3)]
            mom = [mpmath.mpf(0)] * 3
            for j, k in enumerate(taut):
                cr = _cross(bs[k], a[k])
                mom = [mom[q] + lam[j] * cr[q] for q in range(3)]
            mgc = _cross(self.mg, c)
            out += [f[q] + self.mg[q] for q in range(3)] + [mom[q] - mgc[q] for q in range(3)]
        return out

    def jacobian(self, z: list, rho: list, taut: tuple[int, ...], combined: bool) -> list[list]:
        """Exact Jacobian by central differences (exact for quadratic residuals)."""
        h = mpmath.mpf(2) ** -20
        cols = []
        for q in range(len(z)):
            zp, zm = list(z), list(z)
            zp[q] += h
            zm[q] -= h
            fp = self.residual(zp[:12], rho, taut, zp[12:] if combined else None)
            fm = self.residual(zm[:12], rho, taut, zm[12:] if combined else None)
            cols.append([(a - b) / (2 * h) for a, b in zip(fp, fm)])
        return [[cols[q][r] for q in range(len(z))] for r in range(len(cols[0]))]


def _cross(a: list, b: list) -> list:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> tuple[Model, Ref]:
    model = Model.from_params(load_robot(PARAMS / request.param))
    raw = load_robot_yaml(PARAMS / request.param)
    ref = None
    if "reference_points" not in yaml.safe_load((PARAMS / request.param).read_text())["robot"]:
        # automatic choice: the cables the model names, its virtual points as numbers
        ref = [r if r is not None else [float(v) for v in model.reference_points[i]]
               for i, r in enumerate(model.reference)]
        assert raw["ref"] == [0, 1, 2, 3]  # the oracle's default, not usable here
    return model, Ref(request.param, ref)


def random_pose(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    p = np.array([rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(1.2, 2.8)])
    rot = rotation_from_rpy(rng.uniform(-0.3, 0.3, 3))
    return p, rot


def configs(m: int, rng: np.random.Generator, sizes: tuple[int, ...] = (6, 5, 3)) -> list[tuple[int, ...]]:
    out = []
    for n in sizes:
        allc = list(combinations(range(m), n))
        out += [allc[i] for i in rng.choice(len(allc), size=min(3, len(allc)), replace=False)]
    return out


def mp_vec(a: np.ndarray) -> list:
    return [mpf(v) for v in np.ravel(a)]


# -- model constants -------------------------------------------------------------------


def test_affine_coefficients_enclose_exact(robot: tuple[Model, Ref]) -> None:
    model, ref = robot
    assert model.reference == tuple(i if isinstance(i, int) else None for i in ref.ref)
    for i in range(4):
        assert [mpf(v) for v in model.reference_points[i]] == list(ref.bref[i])
    for k in range(model.n_cables):
        same = [i for i in range(4) if list(ref.robot["b_mp"][k]) == list(ref.bref[i])]
        if same:  # attached at a reference point: the exact unit row (shared points too)
            e = np.eye(4)[same[0]]
            assert np.array_equal(model.affine.lo[k], e) and np.array_equal(model.affine.hi[k], e)
            continue
        for i in range(4):
            encl(model.affine.lo[k, i], model.affine.hi[k, i], ref.l[k][i], f"l[{k},{i}]")
    for i in range(4):
        encl(model.com_affine.lo[i], model.com_affine.hi[i], ref.n[i], f"n[{i}]")
        encl(model.origin_affine.lo[i], model.origin_affine.hi[i], ref.o[i], f"o[{i}]")
    for r in range(6):
        encl(model.d2.lo[r], model.d2.hi[r], ref.d2[r], f"d2[{r}]")
    for q in range(3):
        encl(model.weight.lo[q], model.weight.hi[q], ref.mg[q], f"Mg[{q}]")
    # not uselessly wide
    assert np.all(model.affine.width() < 1e-12)


def test_exact_coefficients_reproduce_attachment_points(robot: tuple[Model, Ref]) -> None:
    """sum_i l*_ki b_ri = b_k and sum_i l*_ki = 1 (sanity of the reference itself), and the
    library's interval coefficients contain, for a world pose, the exact B_k."""
    model, ref = robot
    r = ref.robot
    with mp.workdps(DPS):
        for k in range(ref.m):
            bk = [sum(ref.l[k][i] * ref.bref[i][c] for i in range(4)) for c in range(3)]
            assert max(abs(bk[c] - r["b_mp"][k][c]) for c in range(3)) < mpf(1e-50)
            assert abs(sum(ref.l[k]) - 1) < mpf(1e-50)
    rng = np.random.default_rng(2)
    for _ in range(5):
        p, rot = random_pose(rng)
        x = unknowns_from_pose(model, p, rot)
        box = model.attachment_box(Interval(x))
        with mp.workprec(EXACT):
            xm = mp_vec(x)
            for k in range(ref.m):
                bk = ref.point(ref.l[k], xm)
                for c in range(3):
                    encl(box.lo[k, c], box.hi[k, c], bk[c], f"B_{k}[{c}]")
            org = ref.point(ref.o, xm)
            pb = position_box(model, Interval(x))
            for c in range(3):
                encl(pb.lo[c], pb.hi[c], org[c], "origin")
                # and it is the platform origin (x came from a rigid pose): float agreement
                assert abs(float(org[c]) - p[c]) < 1e-12


# -- float kinematics vs the oracle ---------------------------------------------------


def test_inverse_kinematics_vs_mp(robot: tuple[Model, Ref]) -> None:
    model, ref = robot
    r = ref.robot
    rng = np.random.default_rng(3)
    for _ in range(20):
        p, rot = random_pose(rng)
        rho = inverse_kinematics(model, p, rot)
        b_world = attachment_points_world(model, p, rot)
        with mp.workdps(DPS):
            pm = mpmath.matrix(mp_vec(p))
            rm = mpmath.matrix([[mpf(v) for v in row] for row in rot])
            for i in range(ref.m):
                bi = pm + rm * r["b_mp"][i]
                exact = mpmath.norm(r["A_mp"][i] - bi)
                COUNT["n"] += 1
                assert abs(mpf(rho[i]) - exact) <= 4e-16 * exact
                assert max(abs(mpf(b_world[i, c]) - bi[c]) for c in range(3)) < 1e-14
            xb = pose_to_b1234(r, pm, rm)
        x = unknowns_from_pose(model, p, rot)
        assert np.max(np.abs(x - np.array([float(v) for v in xb]))) < 1e-14
        p2, rot2 = pose_from_unknowns(model, x)
        assert np.max(np.abs(p2 - p)) < 1e-12 and np.max(np.abs(rot2 - rot)) < 1e-12


def test_geometric_residual_vanishes_at_ik_lengths(robot: tuple[Model, Ref]) -> None:
    model, ref = robot
    rng = np.random.default_rng(4)
    p, rot = random_pose(rng)
    x = unknowns_from_pose(model, p, rot)
    rho = inverse_kinematics(model, p, rot)
    taut = np.arange(model.n_cables)
    res = geometric_residual(model, x, rho, taut)
    assert np.max(np.abs(res)) < 1e-12 * 100


# -- derivatives --------------------------------------------------------------------


def _fd_jacobian(fun, z: np.ndarray, h: float) -> np.ndarray:
    cols = []
    for q in range(len(z)):
        e = np.zeros_like(z)
        e[q] = h
        cols.append((fun(z + e) - fun(z - e)) / (2 * h))
    return np.array(cols).T


def test_float_jacobians_vs_finite_differences(robot: tuple[Model, Ref]) -> None:
    model, _ = robot
    rng = np.random.default_rng(5)
    for taut_t in configs(model.n_cables, rng):
        taut = np.array(taut_t)
        p, rot = random_pose(rng)
        x = unknowns_from_pose(model, p, rot) + rng.normal(scale=1e-3, size=12)
        rho = inverse_kinematics(model, p, rot)
        jac = geometric_jacobian(model, x, taut)
        fd = _fd_jacobian(lambda z, t=taut, r=rho: geometric_residual(model, z, r, t), x, 1e-4)
        assert jac.shape == (6 + len(taut), 12)
        np.testing.assert_allclose(jac, fd, rtol=0, atol=1e-8 * max(1.0, np.abs(jac).max()))
        lam = rng.uniform(10.0, 200.0, len(taut))
        z = np.concatenate([x, lam])
        cj = combined_jacobian(model, z, taut)
        fdc = _fd_jacobian(lambda v, t=taut, r=rho: combined_residual(model, v, r, t), z, 1e-4)
        assert cj.shape == (12 + len(taut), 12 + len(taut))
        np.testing.assert_allclose(cj, fdc, rtol=0, atol=1e-7 * max(1.0, np.abs(cj).max()))
        COUNT["n"] += jac.size + cj.size


def test_hessian_vs_second_differences(robot: tuple[Model, Ref]) -> None:
    model, _ = robot
    rng = np.random.default_rng(6)
    for taut_t in configs(model.n_cables, rng, sizes=(6, 4)):
        taut = np.array(taut_t)
        p, rot = random_pose(rng)
        x = unknowns_from_pose(model, p, rot)
        rho = inverse_kinematics(model, p, rot)
        hes = geometric_hessian(model, taut)
        h = 1e-3
        eye = np.eye(12) * h
        f0 = geometric_residual(model, x, rho, taut)
        fi = [geometric_residual(model, x + eye[i], rho, taut) for i in range(12)]
        sd = np.zeros_like(hes)
        for i in range(12):
            for j in range(12):
                fij = geometric_residual(model, x + eye[i] + eye[j], rho, taut)
                sd[:, i, j] = (fij - fi[i] - fi[j] + f0) / h**2
        np.testing.assert_allclose(hes, sd, rtol=0, atol=1e-6)
        assert np.allclose(hes, np.transpose(hes, (0, 2, 1)))
        # the Jacobian is affine: J(x + d) - J(x) = H d
        d = rng.normal(scale=0.1, size=12)
        dj = geometric_jacobian(model, x + d, taut) - geometric_jacobian(model, x, taut)
        np.testing.assert_allclose(dj, hes @ d, rtol=0, atol=1e-12)
        COUNT["n"] += hes.size


# -- interval versions contain the exact values -------------------------------------


def _pick(rng: np.random.Generator, iv: Interval) -> np.ndarray:
    u = rng.random(iv.lo.shape)
    return np.clip(iv.lo + u * (iv.hi - iv.lo), iv.lo, iv.hi)


@pytest.mark.parametrize("rad", [0.0, 1e-9, 1e-4])
def test_interval_residuals_and_jacobians_enclose_exact(robot: tuple[Model, Ref], rad: float) -> None:
    model, ref = robot
    rng = np.random.default_rng(7 + int(rad * 1e9))
    for taut_t in configs(model.n_cables, rng, sizes=(6, 5))[:4]:
        taut = np.array(taut_t)
        n = len(taut)
        p, rot = random_pose(rng)
        x = unknowns_from_pose(model, p, rot) + rng.normal(scale=1e-4, size=12)
        rho0 = inverse_kinematics(model, p, rot)
        rho = Interval.from_mid_rad(rho0, np.full(model.n_cables, max(rad, 1e-12)))
        lam = rng.uniform(10.0, 200.0, n)
        z = np.concatenate([x, lam])
        box = Interval.from_mid_rad(z, np.abs(z) * rad)
        res_g = geometric_residual_interval(model, x, rho, taut)
        res_c = combined_residual_interval(model, z, rho, taut)
        jg = geometric_jacobian_interval(model, box[:12], taut)
        jc = combined_jacobian_interval(model, box, taut)
        dist = distances_interval(model, box[:12], np.arange(model.n_cables))
        hw = wrench_matrix_interval(model, box[:12], taut)
        ww = gravity_wrench_interval(model, box[:12])
        for _ in range(2):
            rp = _pick(rng, rho)
            zp = _pick(rng, box)
            with mp.workprec(EXACT):
                rm, xm, zm = mp_vec(rp), mp_vec(x), mp_vec(zp)
                lm = mp_vec(lam)
                fg = ref.residual(xm, rm, taut_t)
                fc = ref.residual(xm, rm, taut_t, lm)
                for i, v in enumerate(fg):
                    encl(res_g.lo[i], res_g.hi[i], v, f"geometric residual {i}")
                for i, v in enumerate(fc):
                    encl(res_c.lo[i], res_c.hi[i], v, f"combined residual {i}")
                jge = ref.jacobian(zm[:12], rm, taut_t, combined=False)
                jce = ref.jacobian(zm, rm, taut_t, combined=True)
                for i in range(6 + n):
                    for j in range(12):
                        encl(jg.lo[i, j], jg.hi[i, j], jge[i][j], f"J_geo[{i},{j}]")
                for i in range(12 + n):
                    for j in range(12 + n):
                        encl(jc.lo[i, j], jc.hi[i, j], jce[i][j], f"J_comb[{i},{j}]")
                a = ref.robot["A_mp"]
                for k in range(ref.m):
                    bk = ref.point(ref.l[k], zm[:12])
                    dk2 = sum((a[k][c] - bk[c]) ** 2 for c in range(3))
                    with mp.workdps(DPS):
                        encl(dist.lo[k], dist.hi[k], mpmath.sqrt(dk2), f"|A_{k} B_{k}|")
                c = ref.point(ref.n, zm[:12])
                mgc = _cross(ref.mg, c)
                for q in range(3):
                    encl(ww.lo[q], ww.hi[q], -ref.mg[q], "w force")
                    encl(ww.lo[3 + q], ww.hi[3 + q], mgc[q], "w moment")
                for j, k in enumerate(taut_t):
                    bk = ref.point(ref.l[k], zm[:12])
                    cr = _cross(bk, a[k])
                    for q in range(3):
                        encl(hw.lo[q, j], hw.hi[q, j], a[k][q] - bk[q], "H force")
                        encl(hw.lo[3 + q, j], hw.hi[3 + q, j], cr[q], "H moment")


@pytest.mark.parametrize("method", ["gauss", "krawczyk"])
def test_solve_tensions_encloses_exact(robot: tuple[Model, Ref], method: str) -> None:
    model, ref = robot
    rng = np.random.default_rng(8)
    a = ref.robot["A_mp"]
    for taut_t in configs(model.n_cables, rng, sizes=(6,)):
        taut = np.array(taut_t)
        p, rot = random_pose(rng)
        x = unknowns_from_pose(model, p, rot)
        for rad in (0.0, 1e-8):
            box = Interval.from_mid_rad(x, np.full(12, rad))
            lam = solve_tensions(model, box, taut, method)
            xp = _pick(rng, box)
            with mp.workdps(DPS):
                xm = mp_vec(xp)
                h = mpmath.matrix(6, 6)
                for j, k in enumerate(taut_t):
                    bk = ref.point(ref.l[k], xm)
                    cr = _cross(bk, a[k])
                    for q in range(3):
                        h[q, j] = a[k][q] - bk[q]
                        h[3 + q, j] = cr[q]
                c = ref.point(ref.n, xm)
                mgc = _cross(ref.mg, c)
                w = mpmath.matrix([-ref.mg[0], -ref.mg[1], -ref.mg[2], mgc[0], mgc[1], mgc[2]])
                sol = mpmath.lu_solve(h, w)
                for j in range(6):
                    encl(lam.lo[j], lam.hi[j], sol[j], f"lambda[{j}] ({method})")
    with pytest.raises(ValueError):
        solve_tensions(model, Interval(x), np.arange(5), method)


def test_quaternion_from_rotation_every_branch() -> None:
    """Against scipy's conversion, on random rotations and on half turns about each axis
    (trace <= 0: the three diagonal branches); the quaternion's sign is free."""
    from scipy.spatial.transform import Rotation

    from cdpr_monitor.kinematics import quaternion_from_rotation, quaternion_of

    rng = np.random.default_rng(5)
    mats = list(Rotation.random(200, random_state=rng).as_matrix())
    for axis in np.eye(3):
        for angle in (np.pi, 0.97 * np.pi):
            mats.append(Rotation.from_rotvec(angle * (axis + 0.01 * rng.standard_normal(3))).as_matrix())
    branches = set()
    for rot in mats:
        q = np.array(quaternion_from_rotation(rot))
        ref = Rotation.from_matrix(rot).as_quat()
        assert abs(np.linalg.norm(q) - 1.0) < 1e-15
        assert min(np.abs(q - ref).max(), np.abs(q + ref).max()) < 1e-12, rot
        assert quaternion_of(*rot.ravel().tolist()) == tuple(q)
        tr = np.trace(rot)
        branches.add("trace" if tr > 0 else int(np.argmax(np.diag(rot))))
    assert branches == {"trace", 0, 1, 2}
