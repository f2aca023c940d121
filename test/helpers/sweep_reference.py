"""The sweep tests' shared parts (test_sweep.py, test_sweep_kinds.py): the robots, the report of a
sweep, and :class:`OracleReference`, the independent oracle of test/oracles/quasi_static.py
behind the sweep's reference interface. ROS-free."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cdpr_tools import sweep
from oracles import quasi_static as qs

PARAMS = Path(__file__).resolve().parents[2] / "params"
ROBOTS = [PARAMS / "cogiro.yaml", PARAMS / "robot_6cable.yaml"]


def report(title: str, res: sweep.SweepResult, wall: float) -> None:
    """Print a sweep's lines and figures under ``title``."""
    print(f"\n[test_sweep] {title} ({wall:.1f} s wall)")
    for line in res.lines:
        print("  " + line)
    print("  " + res.summary().replace("\n", "\n  "))


class OracleReference:
    """The independent oracle of test/oracles/quasi_static.py behind the sweep's reference
    interface (equilibrium, solve, feasible_six_subsets)."""

    def __init__(self, robot: Mapping[str, Any]) -> None:
        self.robot = dict(robot)
        self.own = sweep.Reference(robot)  # only to build Solution objects (margins, tensions arrays)
        self.active_tol = qs.ACTIVE_TOL  # m: |rho - |AB|| below it is taut (the oracle's own)

    def _solution(self, taut: Sequence[int], rho: np.ndarray, p: np.ndarray, R: np.ndarray,
                  tensions: Mapping[int, float]) -> sweep.Solution:
        t = np.zeros(self.robot["m"])
        for c, v in tensions.items():
            t[c] = v
        marg = qs.margins(self.robot, rho, p, R)
        marg[list(taut)] = 0.0
        return sweep.Solution(tuple(sorted(taut)), p, R, t, marg, 0.0)

    def equilibrium(self, rho: np.ndarray, p0: np.ndarray, R0: np.ndarray,
                    active_tol: float | None = None) -> sweep.Solution:
        p, R, taut, tensions = qs.equilibrium_by_energy(self.robot, rho, p0, R0,
                                                        active_tol=active_tol or qs.ACTIVE_TOL)
        return self._solution(tuple(taut), rho, p, R, tensions)

    def solve(self, taut: tuple[int, ...], rho: np.ndarray, p0: np.ndarray, R0: np.ndarray) -> sweep.Solution | None:
        rho = np.asarray(rho, dtype=float)
        if len(taut) == 6:
            sol = qs.newton_pose(self.robot, taut, rho, p0, R0)
            if sol is None:
                return None
            p, R = sol
            tau, resid = qs.tensions_for(self.robot, p, R, taut)
            if resid > 1e-6:
                return None
            return self._solution(taut, rho, p, R, dict(zip(taut, (float(x) for x in tau))))
        tau0, _ = qs.tensions_for(self.robot, p0, R0, taut)
        B0 = qs.attachment_points(self.robot, p0, R0)
        lam0 = tau0 / np.linalg.norm(self.robot["A"][list(taut)] - B0[list(taut)], axis=1)
        out = qs._combined_newton(self.robot, taut, rho, np.array(p0, dtype=float), np.array(R0, dtype=float), lam0)
        if out is None:
            return None
        p, R, lam = out
        B = qs.attachment_points(self.robot, p, R)
        tau = lam * np.linalg.norm(self.robot["A"][list(taut)] - B[list(taut)], axis=1)
        return self._solution(taut, rho, p, R, dict(zip(taut, (float(x) for x in tau))))

    def feasible_six_subsets(self, rho: np.ndarray, p0: np.ndarray, R0: np.ndarray) -> list[tuple[int, ...]]:
        return [sub for sub, *_ in qs.feasible_six_subsets(self.robot, rho, p0, R0)]
