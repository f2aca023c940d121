"""The 50-digit oracle loop of the soundness tests (test_soundness.py on the paper's circle,
test_trajectory_soundness.py on waypoints and a CSV table), written once: at sample times of
FEASIBLE verdicts the 50-digit solution of the verdict's configuration (test/oracles, no code
shared with cdpr_monitor) lies inside its pose box, tensions and slack margins, and the float
quasi-static solvers (6-subset enumeration, energy minimisation) find its taut set; the
50-digit time of a certified change.  ROS-free."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import mpmath
import numpy as np
from mpmath import mp

from cdpr_monitor import runner
from cdpr_monitor.params import configuration_label
from cdpr_monitor.tracker import Cause
from cdpr_monitor.verdict import Status, Verdict
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import mp_event_time, mp_lengths, mp_solve_configuration
from oracles.quasi_static import equilibrium_by_energy, feasible_six_subsets

DPS = 50  # digits of the oracle's arithmetic

Count = Callable[[str], None]


def _no_count(_: str) -> None:
    return None


def mpf(x: float) -> mpmath.mpf:
    return mpmath.mpf(float(x))


def seg_dict(seg: WinchSegment) -> dict:
    """A segment as the oracle's winch model reads it."""
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


class Walker:
    """50-digit solutions along increasing times, each warm-started from the previous one
    (from the pose (1, 0, 2) m, R = I)."""

    def __init__(self, robot: dict) -> None:
        self.robot = robot
        self.p: object = np.array([1.0, 0.0, 2.0])
        self.R: object = np.eye(3)

    def solve(self, taut: tuple[int, ...], seg: WinchSegment, s: object) -> Any:
        """The 50-digit solution of configuration ``taut`` at segment-local time ``s`` (s)."""
        rho = mp_lengths(seg_dict(seg), s, DPS)
        res = mp_solve_configuration(self.robot, taut, rho, self.p, self.R, dps=DPS)
        self.p, self.R = res.p, res.R
        return res

    def pose_float(self) -> tuple[np.ndarray, np.ndarray]:
        p = np.array([float(v) for v in self.p])  # type: ignore[attr-defined]
        r = np.array([[float(self.R[i, j]) for j in range(3)] for i in range(3)])  # type: ignore[index]
        return p, r


def check_verdict_contains(v: Verdict, sol: Any, where: str, count: Count = _no_count) -> None:
    """The mp solution (of v's configuration at one time of v's interval) is inside v: pose box,
    the taut cables' tensions (> 0, margins 0), the slack cables' margins (> 0, tensions 0)."""
    assert v.box is not None and v.tensions is not None and v.margins is not None
    m = len(sol.margins)
    for i in range(12):
        count("box coordinate")
        assert mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpf(v.box.hi[i]), (
            f"{where}: pose coordinate {i} = {mpmath.nstr(sol.B_ref[i], 20)} outside "
            f"[{v.box.lo[i]!r}, {v.box.hi[i]!r}]"
        )
    for c in range(m):
        if c in v.taut:
            count("tension")
            t = sol.tensions[c]
            assert t > 0, f"{where}: cable {c + 1} has tension {t} <= 0 in a FEASIBLE configuration"
            assert mpf(v.tensions.lo[c]) <= t <= mpf(v.tensions.hi[c]), (
                f"{where}: tension of cable {c + 1} = {mpmath.nstr(t, 20)} N outside "
                f"[{v.tensions.lo[c]!r}, {v.tensions.hi[c]!r}]"
            )
            assert v.margins.lo[c] == 0.0 == v.margins.hi[c]
            assert abs(sol.margins[c]) < mpf(1e-40)
        else:
            count("margin")
            g = sol.margins[c]
            assert g > 0, f"{where}: slack cable {c + 1} has margin {g} <= 0 in a FEASIBLE configuration"
            assert mpf(v.margins.lo[c]) <= g <= mpf(v.margins.hi[c]), (
                f"{where}: margin of cable {c + 1} = {mpmath.nstr(g, 20)} m outside "
                f"[{v.margins.lo[c]!r}, {v.margins.hi[c]!r}]"
            )
            assert v.tensions.lo[c] == 0.0 == v.tensions.hi[c]


def sample_segments(run: runner.RunResult, n: int, around: Sequence[int] = (-1, 0, 1)) -> list[int]:
    """About ``n`` report indices with FEASIBLE verdicts: the segments at offsets ``around`` of
    every segment with an event, the rest evenly spread over the run."""
    ok = [i for i, r in enumerate(run.reports) if r.verdict is not None and r.verdict.status == Status.FEASIBLE]
    with_events = [i for i, r in enumerate(run.reports) if r.events]
    chosen = {j for i in with_events for j in (i + d for d in around) if j in ok}
    rest = [i for i in ok if i not in chosen]
    need = max(0, n - len(chosen))
    chosen |= {rest[int(k)] for k in np.linspace(0, len(rest) - 1, need)}
    return sorted(chosen)


@dataclass
class OracleTally:
    """What :func:`check_verdicts` checked: mp solutions inside verdicts, 6-subset enumerations,
    energy minimisations, float checks skipped near a change, and the times where several
    6-subsets are feasible (report index, subsets)."""

    mp: int = 0
    enumeration: int = 0
    energy: int = 0
    skipped_float: int = 0
    several_subsets: list[tuple[int, list]] = field(default_factory=list)


def check_verdicts(run: runner.RunResult, robot: dict, indices: Sequence[int],
                   times: Callable[[Verdict], list[float]], float_at: Sequence[int],
                   count: Count = _no_count) -> OracleTally:
    """The oracle loop: for each report index, at each time ``times(verdict)`` (segment-local, s,
    increasing), the walked 50-digit solution is inside the verdict; at the times whose position
    is in ``float_at`` the float solvers, started 1 mm off the previous pose, agree: 6-subset
    enumeration (6-cable verdicts, smallest slack margin above 1e-8 m) lists the verdict's set,
    energy minimisation (also every tension above 1 N: farther from a change than the float
    solvers resolve) finds it."""
    tally = OracleTally()
    walker = Walker(robot)
    for k in indices:
        rep, seg = run.reports[k], run.segments[k]
        v = rep.verdict
        assert v is not None
        for j, s in enumerate(times(v)):
            sol = walker.solve(v.taut, seg, s)
            where = f"segment {k} (t = {seg.start + s:.9f} s, CC {configuration_label(v.taut)})"
            check_verdict_contains(v, sol, where, count)
            count("mp solutions in verdicts")
            tally.mp += 1
            if j not in float_at:
                continue
            rho_f = [float(x) for x in mp_lengths(seg_dict(seg), s, DPS)]
            min_margin = min(float(sol.margins[c]) for c in range(len(rho_f)) if c not in v.taut)
            min_tension = min(float(t) for t in sol.tensions.values())
            p0, r0 = walker.pose_float()
            p0 = p0 + np.array([1e-3, -1e-3, 1e-3])  # do not start on the answer
            subsets: list = []
            if len(v.taut) == 6 and min_margin > 1e-8:
                subsets = [sub for sub, *_ in feasible_six_subsets(robot, rho_f, p0, r0)]
                count("six-subset enumeration")
                tally.enumeration += 1
                assert v.taut in subsets, f"{where}: enumeration finds {subsets}"
            if min_margin < 1e-8 or min_tension < 1.0:
                tally.skipped_float += 1  # closer to a change than the float solvers can resolve
                continue
            # the energy solver's activity tolerance must be below the smallest slack margin
            _, _, taut_e, _ = equilibrium_by_energy(robot, rho_f, p0, r0, active_tol=min(1e-7, 0.1 * min_margin))
            count("energy minimisation")
            tally.energy += 1
            assert tuple(sorted(taut_e)) == v.taut, (
                f"{where}: energy minimisation finds CC {configuration_label(taut_e)} "
                f"(smallest slack margin {min_margin:.3g} m)"
            )
            if len(subsets) > 1:
                tally.several_subsets.append((k, subsets))
    return tally


def event_segment(run: runner.RunResult, ev: Any) -> int:
    """The index of the report that holds the event ``ev``."""
    for k, r in enumerate(run.reports):
        if ev in r.events:
            return k
    raise AssertionError(f"event {ev} not in any report")


def mp_event(run: runner.RunResult, robot: dict, ev: Any) -> tuple[int, mpmath.mpf, Walker]:
    """(report index, the 50-digit event time (segment-local, s) of ev's 'before' configuration,
    the walker), searched within 1 us of ev's enclosure; the walker walks the 'before'
    configuration from the start of the event's segment."""
    k = event_segment(run, ev)
    seg = run.segments[k]
    kind = "taut" if ev.cause == Cause.CABLE_BECAME_TAUT else "zero_tension"
    with mp.workdps(DPS):
        lo_local = max(mpf(0), mpf(ev.t_lower) - mpf(seg.start) - mpf(1e-6))
        hi_local = min(mpf(seg.duration), mpf(ev.t_upper) - mpf(seg.start) + mpf(1e-6))
    walker = Walker(robot)
    assert run.reports[k - 1].verdict is not None
    walker.solve(ev.before, seg, 0.0)
    walker.solve(ev.before, seg, lo_local)
    t = mp_event_time(
        robot, ev.before, seg_dict(seg), ev.cable, kind, lo_local, hi_local, walker.p, walker.R, dps=DPS
    )
    return k, t, walker
