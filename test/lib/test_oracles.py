"""Sanity tests of the independent reference solvers in ``test/oracles``.

The oracles import nothing from ``cdpr_monitor``; these tests check them against each
other (mpmath Newton vs. energy minimisation vs. enumeration) and against analytic
expectations. CoGiRo data: CASPR model library (SCDM/spatial_manipulators/CoGiRo),
after Gouttefarde et al., IEEE T-RO 31(2), 2015 -- see docs/data/cogiro.md.
"""

from __future__ import annotations

from pathlib import Path

import mpmath
import numpy as np
import pytest
from mpmath import mp

from oracles.mp_reference import (
    _combined_system,
    load_robot_yaml,
    mp_event_time,
    mp_length,
    mp_lengths,
    mp_solve_configuration,
    pose_to_b1234,
    rodrigues,
)
from oracles.quasi_static import (
    ACTIVE_TOL,
    equilibrium_by_energy,
    feasible_six_subsets,
    five_cable_equilibria,
)

COGIRO_YAML = """\
robot:
  name: CoGiRo
  gravity: [0, 0, -9.81]
  platform_mass: 91.058
  centre_of_mass: [-0.034, -0.013, 0.264]   # platform frame
  reference_points: [1, 2, 3, 4]           # one-based
  cables:
    - {exit_point: [-7.1775, -5.4361, 5.3911], attachment_point: [0.5032, -0.4928, 0.0]}
    - {exit_point: [-7.4594, -5.1504, 5.3999], attachment_point: [-0.5097, 0.3508, 0.9976]}
    - {exit_point: [-7.3911, 5.1940, 5.3976], attachment_point: [-0.5032, -0.2700, 0.0]}
    - {exit_point: [-7.1026, 5.4753, 5.4094], attachment_point: [0.4960, 0.3561, 0.9996]}
    - {exit_point: [7.2398, 5.3759, 5.4093], attachment_point: [-0.5032, 0.4928, 0.0]}
    - {exit_point: [7.5208, 5.0851, 5.4200], attachment_point: [0.4998, -0.3404, 0.9991]}
    - {exit_point: [7.4461, -5.2539, 5.3874], attachment_point: [0.5021, 0.2750, -0.0007]}
    - {exit_point: [7.1608, -5.5342, 5.3973], attachment_point: [-0.5045, -0.3463, 0.9976]}
"""

PARAMS_YAML = Path(__file__).resolve().parents[2] / "params" / "cogiro.yaml"
C345678 = (2, 3, 4, 5, 6, 7)
TINY = mpmath.mpf("1e-40")


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory) -> dict:
    path = tmp_path_factory.mktemp("robot") / "cogiro.yaml"
    path.write_text(COGIRO_YAML, encoding="utf-8")
    return load_robot_yaml(path)


def home_lengths(robot: dict) -> list[mpmath.mpf]:
    """Exact (50-digit) IK lengths at p=(1,0,2), R=I; cables 1, 2 given 5 cm more."""
    with mp.workdps(50):
        p = mpmath.matrix([1, 0, 2])
        rho = [mpmath.norm(robot["A_mp"][i] - p - robot["b_mp"][i]) for i in range(robot["m"])]
        rho[0] += mpmath.mpf("0.05")
        rho[1] += mpmath.mpf("0.05")
    return rho


def test_load_robot_yaml(robot: dict) -> None:
    assert robot["m"] == 8 and robot["ref"] == [0, 1, 2, 3]
    assert robot["A"].shape == (8, 3) and robot["b"].shape == (8, 3)
    assert robot["mass"] == 91.058 and list(robot["gravity"]) == [0.0, 0.0, -9.81]
    assert robot["A_mp"][0][0] == mpmath.mpf(-7.1775)


def test_params_yaml_matches_cogiro_md(robot: dict) -> None:
    other = load_robot_yaml(PARAMS_YAML)
    for key in ("A", "b", "com", "gravity"):
        np.testing.assert_array_equal(other[key], robot[key])
    assert other["mass"] == robot["mass"] and other["ref"] == robot["ref"]


@pytest.mark.parametrize(
    "rho0,V0,Vc,t_a,s",
    [(8.1, 0.0, -1.0, 0.005, 0.0123), (10.0, 0.3, -0.2, 0.02, 0.001), (9.5, -0.1, 0.4, 0.005, 1.0)],
)
def test_mp_length_matches_integral_of_velocity(rho0: float, V0: float, Vc: float, t_a: float, s: float) -> None:
    with mp.workdps(50):
        V0m, Vcm = mpmath.mpf(V0), mpmath.mpf(Vc)  # exact reals: no float subtraction
        integral = mpmath.quad(lambda u: Vcm + (V0m - Vcm) * mpmath.exp(-u / t_a), [0, min(s, 5 * t_a), s])
        assert abs(mp_length(rho0, V0, Vc, t_a, s) - (rho0 + integral)) < TINY
        assert mp_length(rho0, V0, Vc, t_a, 0) == mpmath.mpf(rho0)


def test_mp_solve_home_345678(robot: dict) -> None:
    rho = home_lengths(robot)
    res = mp_solve_configuration(robot, C345678, rho, [1.02, -0.03, 1.98], np.eye(3))
    res_c = mp_solve_configuration(robot, C345678, rho, [1.0, 0.0, 2.0], np.eye(3), method="combined")
    print("\nhome 345678 tensions (N):", {i + 1: mpmath.nstr(t, 15) for i, t in res.tensions.items()})
    with mp.workdps(50):
        assert mpmath.norm(res.p - mpmath.matrix([1, 0, 2])) < TINY
        assert mpmath.mnorm(res.R - mpmath.eye(3), 1) < TINY
        assert res.residual < TINY and res.iterations <= 10
        assert all(t > 0 for t in res.tensions.values())
        assert abs(res.margins[0] - mpmath.mpf("0.05")) < TINY
        assert abs(res.margins[1] - mpmath.mpf("0.05")) < TINY
        assert all(abs(res.margins[i]) < TINY for i in C345678)
        # combined (pose + tension) Newton gives the same solution
        assert mpmath.norm(res_c.p - res.p) < TINY
        assert max(abs(res_c.tensions[i] - res.tensions[i]) for i in C345678) < TINY
        # B1..B4 conversion
        b12 = pose_to_b1234(robot, res.p, res.R)
        assert abs(b12[3] - (1 + robot["b_mp"][1][0])) < TINY


def test_combined_jacobian_matches_finite_differences(robot: dict) -> None:
    taut = (2, 3, 4, 6, 7)
    rho = home_lengths(robot)
    with mp.workdps(40):
        p = mpmath.matrix([1.01, 0.02, 1.97])
        R = mpmath.matrix([[0.998, -0.05, 0.0], [0.05, 0.998, 0.0], [0.0, 0.0, 1.0]])
        lam = mpmath.matrix([80.0, 70.0, 10.0, 90.0, 75.0])
        rt = [rho[i] for i in taut]
        _, J = _combined_system(robot, taut, rt, p, R, lam)
        h = mpmath.mpf("1e-15")
        for k in range(11):
            e = mpmath.matrix(11, 1)
            e[k] = h

            def shifted(sign: int, e: mpmath.matrix = e) -> mpmath.matrix:
                de = sign * e
                return _combined_system(robot, taut, rt, p + de[0:3, 0], rodrigues(de[3:6, 0]) * R, lam + de[6:11, 0])[
                    0
                ]

            col = (shifted(1) - shifted(-1)) / (2 * h)
            assert mpmath.norm(col - J[:, k]) < mpmath.mpf("1e-20")


def test_energy_and_enumeration_agree_with_mp_at_home(robot: dict) -> None:
    rho_mp = home_lengths(robot)
    rho = np.array([float(x) for x in rho_mp])
    ref = mp_solve_configuration(robot, C345678, rho_mp, [1.0, 0.0, 2.0], np.eye(3))
    p, R, taut, tens = equilibrium_by_energy(robot, rho, np.array([1.01, 0.0, 2.01]), np.eye(3))
    assert taut == frozenset(C345678)
    assert np.linalg.norm(p - ref.p_float()) < 1e-6
    assert np.abs(R - ref.R_float()).max() < 1e-6
    assert max(abs(tens[i] - float(ref.tensions[i])) for i in C345678) < 1e-3
    subsets = feasible_six_subsets(robot, rho, np.array([1.0, 0.0, 2.0]), np.eye(3))
    assert [s[0] for s in subsets] == [C345678]
    sub, p6, R6, t6, marg = subsets[0]
    assert np.linalg.norm(p6 - ref.p_float()) < 1e-9
    assert max(abs(t6[i] - float(ref.tensions[i])) for i in C345678) < 1e-6
    assert abs(marg[0] - 0.05) < 1e-9 and abs(marg[1] - 0.05) < 1e-9
    assert ACTIVE_TOL == 1e-7


def test_five_cable_configuration(robot: dict) -> None:
    """Cable 6 given 0.3 m more: the energy minimum is the 5-cable configuration 34578."""
    rho_mp = home_lengths(robot)
    with mp.workdps(50):
        rho_mp[5] += mpmath.mpf("0.3")
    rho = np.array([float(x) for x in rho_mp])
    p, R, taut, tens = equilibrium_by_energy(robot, rho, np.array([1.0, 0.0, 2.0]), np.eye(3))
    assert taut == frozenset({2, 3, 4, 6, 7})
    res = mp_solve_configuration(robot, sorted(taut), rho_mp, p, R)
    assert res.residual < TINY and res.iterations <= 10
    assert all(t > 0 for t in res.tensions.values())
    assert all(res.margins[i] > 0 for i in (0, 1, 5))
    assert np.linalg.norm(p - res.p_float()) < 1e-6
    assert max(abs(tens[i] - float(res.tensions[i])) for i in taut) < 1e-2
    five = five_cable_equilibria(robot, rho, p, R)
    assert [f[0] for f in five] == [(2, 3, 4, 6, 7)]
    assert np.linalg.norm(five[0][1] - res.p_float()) < 1e-9


def test_event_time_cable_becomes_taut(robot: dict) -> None:
    """Cable 1 wound in (V0 = 0, Vc = -1 m/s, t_a = 5 ms), others fixed: pose is constant.

    Cable 1 becomes taut when s - t_a (1 - exp(-s/t_a)) = 0.05 m / (1 m/s).
    """
    rho0 = home_lengths(robot)
    V0 = [0.0] * 8
    Vc = [0.0] * 8
    Vc[0] = -1.0
    t_a = 0.005
    seg = {"rho0": rho0, "V0": V0, "Vc": Vc, "t_a": t_a}
    t = mp_event_time(robot, C345678, seg, 0, "taut", 0.04, 0.07, [1.0, 0.0, 2.0], np.eye(3))
    with mp.workdps(50):
        s = mpmath.mpf("0.055")
        for _ in range(40):  # contraction factor exp(-11)
            s = mpmath.mpf("0.05") + t_a * (1 - mpmath.exp(-s / t_a))
        assert abs(t - s) < mpmath.mpf("1e-30")
        assert 0.0549 < t < 0.0551


def test_event_time_zero_tension(robot: dict) -> None:
    """Cable 5 paid out at 0.1 m/s in 345678: its tension vanishes near s = 2.48 s.

    At that instant the 5-cable configuration 34678 has the same pose, with cable 5 at
    exactly its length; just after it the energy minimum is 34678.
    """
    rho0 = home_lengths(robot)
    V = [0.0] * 8
    V[4] = 0.1
    seg = {"rho0": rho0, "V0": V, "Vc": V, "t_a": 0.005}
    t = mp_event_time(robot, C345678, seg, 4, "zero_tension", 2.0, 3.0, [1.0, 0.0, 2.0], np.eye(3))
    assert 2.0 < t < 3.0
    rho_t = mp_lengths(seg, t)
    six = mp_solve_configuration(robot, C345678, rho_t, [1.0, 0.0, 2.0], np.eye(3))
    five = mp_solve_configuration(robot, (2, 3, 5, 6, 7), rho_t, six.p, six.R)
    with mp.workdps(50):
        assert abs(six.tensions[4]) < mpmath.mpf("1e-25")
        assert mpmath.norm(five.p - six.p) < mpmath.mpf("1e-25")
        assert abs(five.margins[4]) < mpmath.mpf("1e-25")
    for ds, expected in ((-0.05, frozenset(C345678)), (0.05, frozenset({2, 3, 5, 6, 7}))):
        rho = np.array([float(x) for x in mp_lengths(seg, t + ds)])
        _, _, taut, _ = equilibrium_by_energy(robot, rho, six.p_float(), six.R_float())
        assert taut == expected


def test_solver_raises_on_impossible_lengths(robot: dict) -> None:
    rho = [1.0] * 8  # far too short to reach the platform
    with pytest.raises(RuntimeError):
        mp_solve_configuration(robot, C345678, rho, [1.0, 0.0, 2.0], np.eye(3), max_iter=30)
