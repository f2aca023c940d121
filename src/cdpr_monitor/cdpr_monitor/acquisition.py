"""What an acquisition's uniqueness covers, and the wider search for other branches.

:meth:`cdpr_monitor.tracker.Tracker.acquire` certifies every candidate configuration
(6 cables, then 5) at one instant from the pose guess and accepts one when exactly one
is FEASIBLE.  That is a statement about a region, made explicit here:

* **the pose box** ``X_C``: the certificate of the accepted configuration C (its pose is
  the unique solution of C's system there, paper II-C);
* **the uniqueness radius** r (m): within ``+- r`` of C's approximate pose in every one
  of the 12 unknowns (the world coordinates of the 4 reference points) no other
  candidate configuration has a feasible pose, proven by interval tests over that box
  (:func:`excluded_within`), and, for 6 cables, C itself has no other pose there (the
  Krawczyk test over the box, :func:`unique_in_box`).  In pose terms the box holds every
  pose with ``|dp|_inf + rho_max * theta <= r``: translations of the platform origin up
  to r at the same orientation, or rotations about it by up to ``r / rho_max`` rad at
  the same position, ``rho_max`` the largest distance of a reference point from the
  platform origin.  r is the largest of ``r0, r0/10, ..., r0/10^6`` (r0 =
  ``successor_radius``, 1 mm) for which every test passes, 0 if none does;
* beyond that box nothing is claimed: the geometric systems have other solutions
  (assembly modes, other *branches*: on CoGiRo at the paper's start, feasible
  equilibria rotated by 100-180 degrees exist; ``test/lib/test_acquisition.py``).  The
  **wide search** (``acquisition_search: wide``) also starts Newton from the pose
  guess rotated about the vertical through the platform origin by multiples of
  ``acquisition_yaw_step`` degrees; every distinct FEASIBLE solution found with a
  proper orientation is a :class:`Branch`; more than one is reported as ambiguity
  (nothing acquired).  It is a search: finding one branch does not prove that there
  is no other.

**At rest** (docs/algorithm.md, "Acquisition at rest"): when the platform rests, the slack
cables are at their lengths to within what double precision resolves, no candidate is
FEASIBLE and several can be certified NEAR_TAUT (pose certified, tensions > 0, the
undecided slack margins within ``[-delta, delta]``).  The acquisition then accepts a
NEAR_TAUT candidate C and says what that covers:

* C's certificate (the NEAR_TAUT verdict: pose box, tensions > 0, the cables of
  ``near_taut`` within delta of taut, sign not decided), at the instant of the acquisition;
* **the indistinguishable configurations** (:func:`rest_group`): the other candidates
  certified NEAR_TAUT whose cables at length (taut ones and near-taut ones, within delta)
  are the same set A as C's.  They differ from C only in cables within delta of taut: which
  of them holds is not decided, and the change is not certified (``certified`` false,
  successor AMBIGUOUS, the others named).  What is certified of them together: each one's
  NEAR_TAUT certificate, the cables ``taut_in_all`` (taut with positive tension in every
  one), every cable outside A certified slack in every one;
* **the others**: within the uniqueness radius of C's pose, none of the other 6- and 5-cable
  configurations has a feasible pose (:func:`uniqueness_radius` against every candidate
  outside the group, Farkas candidates seeded from every member); with a group of one the
  change is certified (unique among the 6- and 5-cable configurations; C plus some of its
  near-taut cables taut too, 7 or more cables, is what NEAR_TAUT itself leaves open).

Units: m, rad unless the name says deg; world frame.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

import numpy as np

from .interval import Interval, IntervalError, as_interval, matmul
from .kinematics import (
    distances_interval,
    geometric_jacobian,
    geometric_jacobian_interval,
    geometric_residual_interval,
    pose_from_unknowns,
    unknowns_from_pose,
)
from .model import Model
from .params import configuration_label
from .statics import excludes_equilibrium, farkas_direction, gravity_wrench, wrench_matrix
from .verdict import Verdict
from .winch import WinchSegment, length_enclosure

SEARCHES = ("local", "wide")
RADIUS_STEPS = 7  # r0, r0/10, ..., r0/10^6


class Branch(NamedTuple):
    """A FEASIBLE solution found by an acquisition search (certified at one instant).

    ``box`` (12,) is its certificate (unique solution of ``taut``'s system there);
    ``position`` (3,) m and ``rotation_deg`` (the angle of its rotation relative to the
    pose guess's orientation) are float summaries for display, not certified."""

    taut: tuple[int, ...]
    box: Interval
    z: np.ndarray
    position: np.ndarray
    rotation_deg: float

    def describe(self) -> str:
        """One line: configuration, position (m) and rotation from the guess (deg)."""
        p = ", ".join(f"{v:.3f}" for v in self.position)
        return f"{configuration_label(self.taut)} at ({p}) m rotated {self.rotation_deg:.1f} deg"


class AcquisitionRegion(NamedTuple):
    """What the last :meth:`~cdpr_monitor.tracker.Tracker.acquire` established.

    ``search``: "local" or "wide"; ``configurations``: candidates tried; ``starts``: start
    poses per candidate; ``pose_box`` (12,): the accepted configuration's certificate (None
    if nothing was acquired); ``radius`` (m), ``orientation_range`` (rad): the uniqueness
    region (module docstring; 0 if not proven); ``branches``: every distinct FEASIBLE
    solution found (more than one: ambiguous); ``statement``: the same in one sentence.

    At rest (an acquisition certified NEAR_TAUT, module docstring "At rest"): ``near_taut``
    the acquired configuration's cables within delta of taut (sign not decided; empty for a
    FEASIBLE acquisition), ``indistinguishable`` the other configurations certified NEAR_TAUT
    at the same instant with the same cables at length (:func:`rest_group`), ``taut_in_all``
    the cables taut (tension > 0) in every one of them, ``at_length`` the cables each of them
    holds at their lengths within delta (zero-based, increasing)."""

    search: str
    configurations: int
    starts: int
    pose_box: Interval | None
    radius: float
    orientation_range: float
    branches: tuple[Branch, ...]
    statement: str
    near_taut: tuple[int, ...] = ()
    indistinguishable: tuple[tuple[int, ...], ...] = ()
    taut_in_all: tuple[int, ...] = ()
    at_length: tuple[int, ...] = ()


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def start_poses(model: Model, guess: np.ndarray, search: str, yaw_step_deg: float) -> list[np.ndarray]:
    """The start points (12 unknowns each) of a search: the guess; for "wide" also the
    guess rotated about the world vertical through the platform origin by k * yaw_step."""
    x0 = np.asarray(guess[:12], dtype=np.float64)
    if search == "local":
        return [x0]
    p, rot = pose_from_unknowns(model, x0)
    n = max(1, round(360.0 / yaw_step_deg))
    return [x0] + [unknowns_from_pose(model, p, _rot_z(np.radians(k * 360.0 / n)) @ rot) for k in range(1, n)]


def proper(model: Model, box: Interval) -> bool | None:
    """True if every point of the box is a proper rigid placement of the reference points
    (the sign of ``det(X2 - X1, X3 - X1, X4 - X1)`` certified equal to that of the
    platform's), False if certified opposite (a mirror image, which the rigidity equations
    (4) also admit), None if undecided."""
    x = box.reshape(4, 3)
    e = [x[i] - x[0] for i in (1, 2, 3)]

    def cross(a: Interval, b: Interval) -> list[Interval]:
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    c = cross(e[1], e[2])
    det = e[0][0] * c[0] + e[0][1] * c[1] + e[0][2] * c[2]
    ref = model.reference_points
    sign = np.sign(np.linalg.det(ref[1:] - ref[0]))
    lo, hi = float(det.lo), float(det.hi)
    if lo > 0.0 or hi < 0.0:
        return bool((lo > 0.0) == (sign > 0.0))
    return None


def branch(model: Model, taut: tuple[int, ...], box: Interval, z: np.ndarray, guess: np.ndarray) -> Branch:
    """A :class:`Branch` with its display summaries relative to the pose guess."""
    p, rot = pose_from_unknowns(model, np.asarray(z[:12]))
    _, rot0 = pose_from_unknowns(model, np.asarray(guess[:12]))
    cos = np.clip((np.trace(rot @ rot0.T) - 1.0) / 2.0, -1.0, 1.0)
    return Branch(taut, box, np.asarray(z, dtype=np.float64), p, float(np.degrees(np.arccos(cos))))


def add_branch(branches: list[Branch], new: Branch) -> None:
    """Append ``new`` unless a branch of the same configuration has an intersecting box
    (the same solution: each box holds exactly one)."""
    for b in branches:
        if b.taut == new.taut and bool(np.all(np.maximum(b.box.lo, new.box.lo) <= np.minimum(b.box.hi, new.box.hi))):
            return
    branches.append(new)


def _box(x: np.ndarray, r: float) -> Interval:
    return Interval(np.nextafter(x - r, -np.inf), np.nextafter(x + r, np.inf))


def distances_within(model: Model, x: np.ndarray, r: float) -> Interval | None:
    """``|A_k B_k|`` of every cable over the box ``x +- r`` (12 unknowns), or None."""
    try:
        return distances_interval(model, _box(x, r), np.arange(model.n_cables))
    except IntervalError:
        return None


class _Directions:
    """Farkas candidates u per configuration at one point x: closed-form ones first, the
    hull's nearest point to 0 (:func:`~cdpr_monitor.statics.farkas_direction`, computed once) next."""

    def __init__(self, model: Model, x: np.ndarray, taut: tuple[int, ...],
                 seeds: Iterable[tuple[int, ...]] = ()) -> None:
        self.model, self.x = model, x
        self.seeded: dict[tuple[int, ...], list[np.ndarray]] = {}
        self.nearest: dict[tuple[int, ...], np.ndarray | None] = {}
        self._seed(taut)
        for c in seeds:
            self._seed_any(c)

    def _seed(self, taut: tuple[int, ...]) -> None:
        model, x = self.model, self.x
        if len(taut) != 6:
            return
        # D = C - {j} of a 6-cable C with tensions lambda > 0 at x: with G = H_C^-1,
        # u = -G_j + e sum_{i in D} G_i gives u . h_i = e > 0 on D and
        # u . w = -lambda_j + e sum_D lambda_i < 0 for e = lambda_j / (2 sum_D lambda_i)
        t = np.asarray(taut, dtype=np.intp)
        try:
            g = np.linalg.inv(wrench_matrix(model, x, t))
        except np.linalg.LinAlgError:
            return
        lam = g @ gravity_wrench(model, x)
        if not (np.all(np.isfinite(lam)) and np.all(lam > 0.0)):
            return
        for j in range(6):
            rest = [i for i in range(6) if i != j]
            e = 0.5 * lam[j] / float(np.sum(lam[rest]))
            self.seeded.setdefault(tuple(int(c) for c in t[rest]), []).append(-g[j] + e * g[rest].sum(axis=0))

    def _seed_any(self, taut: tuple[int, ...]) -> None:
        """Closed-form candidates from a 6-cable C whatever the signs of its tensions lambda
        at x (G = H_C^-1, so G_k . h_i = delta_ki): for C itself when lambda_j < 0,
        u = G_j + e sum_{i != j} G_i (u . h_i = 1 or e > 0, u . w = lambda_j + e S < 0); for
        D = C - {k}, u = -sgn(lambda_k) G_k + e sum_{i in D} G_i (u . h_i = e > 0 on D,
        u . w = -|lambda_k| + e S < 0); S the sum of the other lambdas, e = |lambda| / (2 max(S,
        |lambda|)).  Only candidates: :func:`excludes_equilibrium` verifies them over the box."""
        if len(taut) != 6:
            return
        t = np.asarray(taut, dtype=np.intp)
        try:
            g = np.linalg.inv(wrench_matrix(self.model, self.x, t))
        except np.linalg.LinAlgError:
            return
        lam = g @ gravity_wrench(self.model, self.x)
        if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(g))):
            return
        for k in range(6):
            rest = [i for i in range(6) if i != k]
            a, total = abs(float(lam[k])), float(np.sum(lam[rest]))
            if a == 0.0:
                continue
            e = 0.5 * a / max(total, a)
            if lam[k] < 0.0:
                self.seeded.setdefault(taut, []).append(g[k] + e * g[rest].sum(axis=0))
            sub = tuple(int(c) for c in t[rest])
            self.seeded.setdefault(sub, []).append(-np.sign(lam[k]) * g[k] + e * g[rest].sum(axis=0))

    def excluded(self, taut: tuple[int, ...], box: Interval) -> bool:
        t = np.asarray(taut, dtype=np.intp)
        for u in self.seeded.get(taut, ()):
            if excludes_equilibrium(self.model, u, box, t):
                return True
        if taut not in self.nearest:
            self.nearest[taut] = farkas_direction(self.model, self.x, t)
        near = self.nearest[taut]
        return near is not None and excludes_equilibrium(self.model, near, box, t)


def excluded_within(
    model: Model, taut: tuple[int, ...], x: np.ndarray, rho: Interval, r: float, dist: Interval | None,
    directions: _Directions,
) -> bool:
    """``taut`` proven to have no feasible pose in the box ``x +- r`` (12 unknowns) for the
    lengths ``rho`` (m,), ``dist`` the cables' distances over the box
    (:func:`distances_within`): one of its cables cannot be at its length there, or a cable
    not in it would be longer than its length everywhere there (stretched), or no tensions
    >= 0 balance the weight there (Farkas, as
    :func:`~cdpr_monitor.statics.no_equilibrium_near`, candidates from ``directions``)."""
    if dist is not None:
        t = list(taut)
        if bool(np.any(dist.hi[t] < rho.lo[t]) or np.any(dist.lo[t] > rho.hi[t])):
            return True
        others = [k for k in range(model.n_cables) if k not in taut]
        if others and bool(np.any(dist.lo[others] > rho.hi[others])):
            return True
    return directions.excluded(taut, _box(x, r))


def unique_in_box(model: Model, taut: tuple[int, ...], z: np.ndarray, rho: Interval, r: float) -> bool:
    """Krawczyk test on the box ``X = z +- r`` for the geometric system of the 6 cables
    ``taut`` (4)+(5), lengths in ``rho``: ``K(X) = z - Y F(z) + (I - Y J(X)) (X - z)``
    inside the interior of X proves one solution in X for every length in ``rho``."""
    t = np.asarray(taut, dtype=np.intp)
    x = np.asarray(z[:12], dtype=np.float64)
    box = _box(x, r)
    try:
        y = np.linalg.inv(geometric_jacobian(model, x, t))
    except np.linalg.LinAlgError:
        return False
    if not np.all(np.isfinite(y)):
        return False
    with np.errstate(over="ignore", invalid="ignore"):
        d = matmul(y, geometric_residual_interval(model, x, rho, t))
        c = as_interval(np.eye(12)) - matmul(y, geometric_jacobian_interval(model, box, t))
        k = (as_interval(x) - d) + matmul(c, box - x)
    return bool(k.interior_of(box))


def uniqueness_radius(
    model: Model, taut: tuple[int, ...], z: np.ndarray, seg: WinchSegment, s: float,
    others: Iterable[tuple[int, ...]], r0: float, seeds: Iterable[tuple[int, ...]] = (),
) -> float:
    """The uniqueness radius (module docstring) of configuration ``taut`` at its
    approximate solution ``z`` at segment offset s, against the configurations
    ``others``: the largest ``r0 / 10^k`` (k < RADIUS_STEPS) that passes, else 0.
    ``seeds``: more 6-cable configurations whose tensions at z seed Farkas candidates for
    their 5-cable subsets (at rest: the configurations indistinguishable from ``taut``)."""
    rho = length_enclosure(seg, s, s)
    x = np.asarray(z[:12], dtype=np.float64)
    cands = [o for o in others if o != taut]
    directions = _Directions(model, x, taut, seeds)
    r = r0
    for _ in range(RADIUS_STEPS):
        if len(taut) != 6 or unique_in_box(model, taut, z, rho, r):
            dist = distances_within(model, x, r)
            failed = next(
                (k for k, o in enumerate(cands) if not excluded_within(model, o, x, rho, r, dist, directions)), None
            )
            if failed is None:
                return r
            # the candidate not excluded is tried first at the next, smaller radius (each test is a
            # function of the candidate and the box alone: the order changes no answer, only the work)
            cands.insert(0, cands.pop(failed))
        r *= 0.1
    return 0.0


def orientation_range(model: Model, r: float) -> float:
    """Rotations about the platform origin (rad) that keep every reference point within
    r (m): ``r / rho_max`` (a rotation by theta moves a point at distance d by at most
    theta d)."""
    rho_max = float(np.max(np.linalg.norm(model.reference_points, axis=1)))
    return r / rho_max if rho_max > 0.0 else float("inf")


def statement(region_radius: float, orient: float, n_configs: int, search: str, starts: int,
              yaw_step_deg: float, scope: str, six_cable: bool) -> str:
    """One sentence for logs and the REACQUIRED change's reason."""
    if region_radius > 0.0:
        what = (f"none of the other {n_configs - 1} 6- and 5-cable configurations has a feasible pose "
                "there" + (" and its own pose is unique there" if six_cable else
                           " (its own pose: unique in its certificate box)"))
        head = (f"unique within +-{region_radius:.0e} m of the acquired pose in every coordinate of "
                f"the 4 reference points (translations up to {region_radius:.0e} m, or rotations about "
                f"the platform origin up to {np.degrees(orient):.2g} deg): {what}")
    else:
        head = ("uniqueness proven only at the candidates' own solutions near the pose guess (no "
                f"region of +-{10.0 ** -9:.0e} m or more)")
    if search == "local":
        tail = ("; local search from the pose guess: other branches farther away not searched "
                "(acquisition_search: wide)")
    else:
        tail = (f"; wide search from {starts} starts (the pose guess "
                f"rotated about the vertical by multiples of {yaw_step_deg:g} deg), no other feasible "
                "solution found (a search, not a proof that none exists)")
    return head + tail + scope


# -- at rest -----------------------------------------------------------------------------------


def at_length(v: Verdict) -> frozenset[int]:
    """The cables a FEASIBLE or NEAR_TAUT verdict holds at their lengths to within delta:
    its taut cables and its near-taut ones (zero-based)."""
    return frozenset(v.taut) | frozenset(v.near_taut)


def rest_group(chosen: Verdict, near: Iterable[Verdict]) -> list[Verdict]:
    """``chosen`` and the verdicts of ``near`` (NEAR_TAUT candidates at the same instant) with
    the same cables at length (:func:`at_length`): the configurations that differ from
    ``chosen`` only in cables within delta of taut.  ``chosen`` first, then in the order given."""
    a = at_length(chosen)
    return [chosen] + [v for v in near if v.taut != chosen.taut and at_length(v) == a]


def _cables(cs: Iterable[int]) -> str:
    return ", ".join(str(c + 1) for c in sorted(cs))


def rest_statement(group: list[Verdict], delta: float, region_radius: float, orient: float, n_others: int,
                   search: str, starts: int, yaw_step_deg: float, scope: str) -> str:
    """The REACQUIRED change's reason for an acquisition certified NEAR_TAUT (``group[0]`` the
    acquired configuration, the rest its indistinguishable ones; ``n_others`` the candidates
    outside the group; module docstring, "At rest")."""
    c = group[0]
    head = (f"re-acquired at rest: {configuration_label(c.taut)} certified near-taut (NEAR_TAUT: pose unique in "
            f"its box, tensions > 0, cable(s) {_cables(c.near_taut)} within {delta:.3g} m of taut, sign not decided)")
    if len(group) > 1:
        alike = ", ".join(configuration_label(v.taut) for v in group[1:])
        common = frozenset(c.taut).intersection(*(v.taut for v in group[1:]))
        a = at_length(c)
        head += (f"; not unique: {alike} certified NEAR_TAUT too, differing from it only in cables within "
                 f"{delta:.3g} m of taut (each holds cables {_cables(a)} at their lengths within {delta:.3g} m): "
                 f"which of them holds is not decided; cable(s) {_cables(common)} taut in every one, "
                 f"{_cables(a - common)} undecided"
                 + (f", {_cables(frozenset(range(len(c.margins))) - a)} certified slack" if c.margins is not None
                    and len(a) < len(c.margins) else ""))
    if region_radius > 0.0:
        what = f"none of the other {n_others}" if len(group) == 1 else f"none of the {n_others} others of the"
        region = (f"; within +-{region_radius:.0e} m of the acquired pose in every coordinate of the 4 reference "
                  f"points (translations up to {region_radius:.0e} m, or rotations about the platform origin up to "
                  f"{np.degrees(orient):.2g} deg) {what} 6- and 5-cable configurations has a feasible pose")
    else:
        region = ("; the other candidates excluded only at their own solutions near the pose guess (no region of "
                  f"+-{10.0 ** -9:.0e} m or more)")
    if search == "local":
        tail = ("; local search from the pose guess: other branches farther away not searched "
                "(acquisition_search: wide)")
    else:
        tail = (f"; wide search from {starts} starts (the pose guess rotated about the vertical by multiples of "
                f"{yaw_step_deg:g} deg), no feasible solution found elsewhere (a search, not a proof that none exists)")
    return head + region + tail + scope
