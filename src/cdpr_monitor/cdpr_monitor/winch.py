"""Winch (coiling mechanism) model of section II-A, exact over one inner-loop segment.

The actuator velocity (the rate of the cable length rho, m/s) is first order:

    V(s) = Vc + (V0 - Vc) exp(-s / t_a),      s = time since the segment start,

so the length is its exact integral

    rho(s) = rho0 + Vc s + (V0 - Vc) t_a (1 - exp(-s / t_a))
           = rho0 + V0 s + (Vc - V0) psi(s),   psi(s) = s - t_a (1 - exp(-s / t_a)).

The paper prints (3) as ``Vc dt - (V1 - Vc) t_a (exp(-(t1 + dt)/t_a) + exp(-t1/t_a))``:
with the exponential restarted at the segment start (t1 = 0) the bracket must be
``exp(-dt/t_a) - 1`` (a minus sign, no offset), which gives the formula above;
its derivative is V(s) and it vanishes at s = 0, as it must.

A segment's floats (rho0, V0, Vc, t_a, start, duration) are taken as exact reals:
they *define* the model that the certifier proves statements about.  A segment measured
on a real robot may carry bounds instead (issue "certificates under measurement
uncertainty"): the true rho0_i within ``length[i] +- length_error[i]``, the true V0_i
within ``velocity[i] +- velocity_error[i]`` and the true t_a within
``[time_constant_min, time_constant_max]``; Vc (the controller's output) stays exact.
Then every enclosure holds for every history consistent with the bounds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .interval import Interval, exp_scalar, hull

__all__ = [
    "SegmentError",
    "WinchSegment",
    "acceleration_enclosure",
    "acceleration_factors",
    "bounds_from_fields",
    "length_enclosure",
    "state_at",
    "velocity_enclosure",
]

_nd = math.nextafter
_F64 = np.dtype(np.float64)


class SegmentError(ValueError):
    """A segment that cannot describe the robot (:meth:`WinchSegment.check`): ``sequence``,
    ``field`` (the WinchSegment attribute at fault), ``problem`` (what is wrong with it) and
    ``named`` (how the message names the field: ``field`` unless a phrase says it better); the
    message is ``"segment {sequence}: {named} {problem}"``."""

    def __init__(self, sequence: int, field: str, problem: str, *, named: str = "") -> None:
        self.sequence = sequence
        self.field = field
        self.problem = problem
        self.named = named or field
        super().__init__(f"segment {sequence}: {self.named} {problem}")


def _state_at(packed: np.ndarray, m: int, s: float, out: np.ndarray) -> None:
    """THE float model of a segment (the one place it is written): ``out`` (3 m + 1,) = the
    packed state ``[rho(s) (m,), V(s) (m,), Vc (m,), t_a]`` at time offset ``s`` (s) of the
    segment whose packed floats are ``packed`` (``[rho0, V0, Vc, t_a, ...]``, the layout of
    :attr:`WinchSegment.packed`; a bounded segment's bounds that follow are not read):

        u = s / t_a,   psi = t_a (u - (-expm1(-u))),   decay = exp(-s / t_a),
        rho(s) = (rho0 + V0 s) + (Vc - V0) psi,        V(s) = Vc - (Vc - V0) decay,

    in this order of IEEE operations per cable (no fused multiply-add: numba's default
    without fastmath).  :meth:`WinchSegment.length_at` / ``velocity_at``, the controller's
    end state (:class:`~cdpr_monitor.controller.WinchController`: the next segment's packed
    array) and the stream's continuity check (:meth:`~cdpr_monitor.stream.StreamMonitor.
    discontinuity`) all call :data:`state_at`, compiled by numba when it is installed (this
    plain function otherwise: ``state_at.py_func`` is it, and test_winch_formula checks that
    both give the same bits).  ``V(s) = Vc + (V0 - Vc) decay`` exactly (V0 - Vc is the exact
    negation of Vc - V0)."""
    t_a = packed[3 * m]
    u = s / t_a
    psi = t_a * (u - (-math.expm1(-u)))
    decay = math.exp(-s / t_a)
    for i in range(m):
        rho0 = packed[i]
        v0 = packed[m + i]
        vc = packed[2 * m + i]
        dv = vc - v0
        out[i] = (rho0 + v0 * s) + dv * psi
        out[m + i] = vc - dv * decay
        out[2 * m + i] = vc
    out[3 * m] = t_a


class _StateAt:
    """:data:`state_at`: :func:`_state_at` compiled by numba on its first call (numba is imported
    then, not when this module is: the records and the stream rules stay importable without it),
    the plain function where numba is not installed; ``py_func`` is the plain function."""

    py_func = staticmethod(_state_at)

    def __init__(self) -> None:
        self._f: Callable[[np.ndarray, int, float, np.ndarray], None] | None = None

    def compiled(self) -> Callable[[np.ndarray, int, float, np.ndarray], None]:
        """The function the calls run (compiled on the first call)."""
        if self._f is None:
            try:
                from numba import njit
            except ImportError:  # pragma: no cover
                self._f = _state_at
            else:
                self._f = njit(cache=True)(_state_at)
        return self._f

    def __call__(self, packed: np.ndarray, m: int, s: float, out: np.ndarray) -> None:
        f = self._f if self._f is not None else self.compiled()
        f(packed, m, s, out)


state_at = _StateAt()


@dataclass(frozen=True)
class WinchSegment:
    """One inner-loop segment: everything needed to rebuild every cable length.

    Times in s (simulated), lengths in m, velocities in m/s (rate of rho).

    Immutable, as :class:`~cdpr_monitor.model.Model` is: the fields cannot be
    reassigned, and the three arrays are read-only float64 copies of what was
    given (so neither the caller's arrays nor the segment's can change a
    certificate computed from :attr:`packed` behind its back).
    """

    sequence: int
    start: float
    duration: float
    time_constant: float
    length: np.ndarray  # (m,) rho0
    velocity: np.ndarray  # (m,) V0
    commanded: np.ndarray  # (m,) Vc
    # measurement bounds (None = exact): true rho0 in length +- length_error (m), true V0 in
    # velocity +- velocity_error (m/s), true t_a in time_constant_range (s)
    length_error: np.ndarray | None
    velocity_error: np.ndarray | None
    time_constant_range: tuple[float, float] | None

    def __init__(
        self, sequence: int, start: float, duration: float, time_constant: float,
        length: np.ndarray, velocity: np.ndarray, commanded: np.ndarray,
        length_error: np.ndarray | None = None, velocity_error: np.ndarray | None = None,
        time_constant_range: tuple[float, float] | None = None,
    ) -> None:
        # the instance dict written directly (the generated frozen __init__ goes through
        # object.__setattr__ per field: several us per segment); frozen afterwards as usual
        d = self.__dict__
        d["sequence"] = sequence
        d["start"] = start
        d["duration"] = duration
        d["time_constant"] = time_constant
        try:
            t_a = float(time_constant)
        except (TypeError, ValueError):
            t_a = math.nan  # check() names the field
        nd = np.ndarray
        if (
            type(length) is nd and type(velocity) is nd and type(commanded) is nd
            and length.ndim == 1 and velocity.ndim == 1 and commanded.ndim == 1
        ):
            # one copy of the caller's arrays, the three fields read-only views of it
            i = length.size
            j = i + velocity.size
            k = j + commanded.size
            packed = np.empty(k + 1)
            packed[:i] = length
            packed[i:j] = velocity
            packed[j:k] = commanded
            packed[k] = t_a
            packed.setflags(write=False)
            views = [packed[:i], packed[i:j], packed[j:k]]
        else:  # lists, or not vectors (kept for check() to refuse with the field's name)
            views = [np.array(a, dtype=np.float64) for a in (length, velocity, commanded)]
            for a in views:
                a.setflags(write=False)
            packed = np.concatenate([a.ravel() for a in views] + [np.array([t_a])])
            packed.setflags(write=False)
        d["length"], d["velocity"], d["commanded"] = views
        d["_packed"] = packed
        # an all-zero error and a one-value range are stored as None (exact), so that equal
        # models compare equal and dataclasses.replace of another field keeps the meaning
        for name, err in (("length_error", length_error), ("velocity_error", velocity_error)):
            arr = None
            if err is not None:
                arr = np.array(err, dtype=np.float64)
                if arr.ndim == 1 and arr.size and not bool(np.any(arr != 0.0)):
                    arr = None
                else:
                    arr.setflags(write=False)
            d[name] = arr
        rng = None
        if time_constant_range is not None:
            t_lo, t_hi = (float(v) for v in time_constant_range)
            if not t_lo == t_hi == t_a:
                rng = (t_lo, t_hi)
        d["time_constant_range"] = rng
        bounded = d["length_error"] is not None or d["velocity_error"] is not None or rng is not None
        d["_bounded"] = bounded
        if bounded:
            # the bounds follow the exact part (fastcert.bounds_layout): length errors,
            # velocity errors, t_a min, t_a max
            le, ve = self.errors()
            tail = np.array(rng if rng is not None else (t_a, t_a), dtype=np.float64)
            packed = np.concatenate([packed, le.ravel(), ve.ravel(), tail])
            packed.setflags(write=False)
            d["_packed"] = packed

    @classmethod
    def from_packed(
        cls, sequence: int, start: float, duration: float, time_constant: float, packed: np.ndarray, m: int
    ) -> WinchSegment:
        """An exact segment (no measurement bounds) whose :attr:`packed` is ``packed``
        itself, without a copy: ``[rho0 (m,), V0 (m,), Vc (m,), t_a]``, a read-only
        float64 array of 3 m + 1 values with ``packed[3 m] == time_constant``, which the
        caller hands over (it must never write it again).  ``ValueError`` otherwise.
        For a producer that builds each segment's array itself
        (:class:`~cdpr_monitor.controller.WinchController`)."""
        if (
            type(packed) is not np.ndarray or packed.dtype is not _F64 or packed.shape != (3 * m + 1,)
            or packed.flags.writeable or not packed[3 * m] == time_constant
        ):
            raise ValueError(
                f"segment {sequence}: packed must be a read-only float64 array of {3 * m + 1} values "
                "ending with the time constant"
            )
        return cls._wrap(sequence, start, duration, time_constant, packed, m)

    @classmethod
    def _wrap(
        cls, sequence: int, start: float, duration: float, time_constant: float, packed: np.ndarray, m: int
    ) -> WinchSegment:
        """:meth:`from_packed` without its checks, for a caller that built ``packed`` so
        (:class:`~cdpr_monitor.controller.WinchController`: its own read-only state array)."""
        seg = object.__new__(cls)
        d = seg.__dict__
        d["sequence"] = sequence
        d["start"] = start
        d["duration"] = duration
        d["time_constant"] = time_constant
        d["length"] = packed[:m]
        d["velocity"] = packed[m : 2 * m]
        d["commanded"] = packed[2 * m : 3 * m]
        d["_packed"] = packed
        d["length_error"] = None
        d["velocity_error"] = None
        d["time_constant_range"] = None
        d["_bounded"] = False
        return seg

    @property
    def bounded(self) -> bool:
        """True if the segment carries a nonzero measurement bound (a length or velocity
        error, or a time-constant range wider than one value)."""
        out: bool = self._bounded  # type: ignore[attr-defined]
        return out

    @property
    def time_constant_min(self) -> float:
        """Smallest true time constant, s (``time_constant`` for an exact one)."""
        rng = self.time_constant_range
        return self.time_constant if rng is None else rng[0]

    @property
    def time_constant_max(self) -> float:
        """Largest true time constant, s (``time_constant`` for an exact one)."""
        rng = self.time_constant_range
        return self.time_constant if rng is None else rng[1]

    def errors(self) -> tuple[np.ndarray, np.ndarray]:
        """``(length_error (m), velocity_error (m/s))`` as (m,) arrays, zeros where exact."""
        m = self.length.size
        le, ve = self.length_error, self.velocity_error
        return (_zeros(m) if le is None else le), (_zeros(m) if ve is None else ve)

    @property
    def end(self) -> float:
        """End time of the segment, s."""
        return self.start + self.duration

    @property
    def packed(self) -> np.ndarray:
        """``[rho0 (m), V0 (m), Vc (m), t_a]`` as one read-only float64 array (built
        with the segment, which is immutable; the three array fields are views of it),
        followed for a :attr:`bounded` segment by ``[length_error (m), velocity_error
        (m/s), time_constant_min, time_constant_max]`` (``fastcert.bounds_layout``)."""
        out: np.ndarray = self._packed  # type: ignore[attr-defined]
        return out

    def check(self, n_cables: int) -> None:
        """Raise :class:`SegmentError` (naming the field) unless the segment describes a robot
        with ``n_cables`` cables: finite times, positive duration and time constant,
        finite velocities, finite positive lengths."""
        for name in ("start", "duration", "time_constant"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise SegmentError(self.sequence, name, f"is {value}")
        if not self.duration > 0.0 or not self.time_constant > 0.0:
            raise SegmentError(self.sequence, "duration", f"{self.duration} s and time constant "
                               f"{self.time_constant} s must be positive")
        if self.length.shape == self.velocity.shape == self.commanded.shape == (n_cables,):
            # the common case without numpy calls: a sum is finite only if every term
            # is (a finite sum that overflows takes the detailed checks below, which pass)
            vals = self._packed.tolist()  # type: ignore[attr-defined]
            if math.isfinite(sum(vals)) and min(vals[:n_cables]) > 0.0:
                if self.bounded and not self._bounds_ok(vals, n_cables):
                    self.check_bounds(n_cables)
                return
        for name in ("length", "velocity", "commanded"):
            arr = np.asarray(getattr(self, name))
            if arr.shape != (n_cables,):
                raise SegmentError(self.sequence, name, f"has {arr.size} values, the robot {n_cables} cables")
            bad = ~np.isfinite(arr)
            if bool(bad.any()):
                cables = [int(i) + 1 for i in np.flatnonzero(bad)]
                raise SegmentError(self.sequence, name, f"of cable(s) {cables} is not finite")
        if not bool(np.all(self.length > 0.0)):
            cables = [int(i) + 1 for i in np.flatnonzero(~(self.length > 0.0))]
            raise SegmentError(self.sequence, "length", f"of cable(s) {cables} is not positive")
        if self.bounded:
            self.check_bounds(n_cables)

    def _bounds_ok(self, vals: list[float], n: int) -> bool:
        """check_bounds on the packed floats (finite: checked by the caller) in plain Python:
        True if valid (else check_bounds names the fault)."""
        if len(vals) != 5 * n + 3:
            return False
        le = vals[3 * n + 1 : 4 * n + 1]
        t_lo, t_hi = vals[-2], vals[-1]
        return (
            min(le) >= 0.0 and min(vals[4 * n + 1 : 5 * n + 1]) >= 0.0
            and 0.0 < t_lo <= vals[3 * n] <= t_hi
            and all(r - e > 0.0 for r, e in zip(vals[:n], le))
        )

    def check_bounds(self, n_cables: int) -> None:
        """Raise :class:`SegmentError` (naming the field) unless the measurement bounds are valid:
        errors finite and >= 0 with one value per cable, ``0 < time_constant_min <=
        time_constant <= time_constant_max`` finite, each true length interval positive."""
        for name, arr in zip(("length_error", "velocity_error"), self.errors(), strict=True):
            if arr.shape != (n_cables,):
                raise SegmentError(self.sequence, name, f"has {arr.size} values, the robot {n_cables} cables")
            bad = ~(np.isfinite(arr) & (arr >= 0.0))
            if bool(bad.any()):
                cables = [int(i) + 1 for i in np.flatnonzero(bad)]
                raise SegmentError(self.sequence, name, f"of cable(s) {cables} is not finite and >= 0")
        t_lo, t_a, t_hi = self.time_constant_min, self.time_constant, self.time_constant_max
        if not (math.isfinite(t_lo) and math.isfinite(t_hi) and 0.0 < t_lo <= t_a <= t_hi):
            raise SegmentError(self.sequence, "time_constant_range", f"[{t_lo}, {t_hi}] s must be finite, "
                               f"positive and contain time_constant {t_a} s", named="time constant range")
        short = ~(self.length - self.errors()[0] > 0.0)
        if bool(short.any()):
            cables = [int(i) + 1 for i in np.flatnonzero(short)]
            raise SegmentError(self.sequence, "length_error", f"of cable(s) {cables} is not positive",
                               named="length - length_error")

    def with_bounds(
        self, length_error: float | np.ndarray = 0.0, velocity_error: float | np.ndarray = 0.0,
        time_constant_spread: float = 0.0,
    ) -> WinchSegment:
        """This segment's values taken as measurements: the true rho0 within
        ``length +- length_error`` (m), V0 within ``velocity +- velocity_error`` (m/s) (a
        value or one per cable), t_a within ``time_constant (1 -+ time_constant_spread)``
        (rounded outward, so that it holds time_constant)."""
        m = self.length.size
        t_a = float(self.time_constant)
        rng = None
        if time_constant_spread:
            rng = (_nd(t_a * (1.0 - time_constant_spread), 0.0), _nd(t_a * (1.0 + time_constant_spread), math.inf))
        return WinchSegment(
            self.sequence, self.start, self.duration, self.time_constant, self.length, self.velocity,
            self.commanded, np.broadcast_to(np.asarray(length_error, dtype=np.float64), (m,)),
            np.broadcast_to(np.asarray(velocity_error, dtype=np.float64), (m,)), rng,
        )

    def state_at(self, s: float) -> np.ndarray:
        """The float model's packed state ``[rho(s) (m,), V(s) (m,), Vc (m,), t_a]`` at time
        offset ``s`` (s) (:data:`state_at`, the one formula); a new array."""
        m = self.length.size
        out = np.empty(3 * m + 1)
        state_at(self._packed, m, float(s), out)  # type: ignore[attr-defined]
        return out

    def length_at(self, s: float) -> np.ndarray:
        """Float approximation of rho(s) (m,), m (:data:`state_at`)."""
        return self.state_at(s)[: self.length.size]

    def velocity_at(self, s: float) -> np.ndarray:
        """Float approximation of V(s) (m,), m/s (:data:`state_at`)."""
        m = self.length.size
        return self.state_at(s)[m : 2 * m]


def bounds_from_fields(length_error: Any, velocity_error: Any, t_min: float, t_max: float) -> dict[str, Any]:
    """The :class:`WinchSegment` keyword arguments of the bound fields of a
    ``cdpr_msgs/WinchState`` (its conventions: an empty error array is 0 for every cable,
    ``t_min = t_max = 0`` the exact time constant); ``{}`` for an exact segment.  Errors in m
    and m/s, times in s."""
    out: dict[str, Any] = {}
    if len(length_error):
        out["length_error"] = np.array(length_error, dtype=np.float64).reshape(-1)
    if len(velocity_error):
        out["velocity_error"] = np.array(velocity_error, dtype=np.float64).reshape(-1)
    if t_min != 0.0 or t_max != 0.0:
        out["time_constant_range"] = (float(t_min), float(t_max))
    return out


@lru_cache(maxsize=64)
def _zeros(m: int) -> np.ndarray:
    """A read-only (m,) array of zeros (shared: the default of the error fields)."""
    z = np.zeros(m)
    z.setflags(write=False)
    return z


@lru_cache(maxsize=4096)
def _decay_enclosure(s: float, t_a: float) -> tuple[float, float, float, float]:
    """Enclosures of ``e = exp(-s/t_a)`` and ``psi(s) = s - t_a (1 - e)`` at float s."""
    if s == 0.0:
        return 1.0, 1.0, 0.0, 0.0
    u_lo = _nd(s / t_a, -math.inf)
    u_hi = _nd(s / t_a, math.inf)
    e_lo = exp_scalar(-u_hi)[0]
    e_hi = exp_scalar(-u_lo)[1]
    # psi = s - t_a + t_a e, each step rounded outward
    a_lo = _nd(s - t_a, -math.inf)
    a_hi = _nd(s - t_a, math.inf)
    p_lo = _nd(a_lo + _nd(t_a * e_lo, -math.inf), -math.inf)
    p_hi = _nd(a_hi + _nd(t_a * e_hi, math.inf), math.inf)
    return e_lo, e_hi, max(p_lo, 0.0), p_hi


def _point_enclosures(seg: WinchSegment, s: float) -> tuple[Interval, Interval]:
    """Enclosures of rho(s) and V(s) (m,) at one float time offset s."""
    e_lo, e_hi, p_lo, p_hi = _decay_enclosure(float(s), float(seg.time_constant))
    rho0 = seg.length
    v0 = seg.velocity
    vc = seg.commanded
    dv = Interval(vc) - Interval(v0)  # Vc - V0, rounded outward
    rho = (Interval(rho0) + Interval(v0) * s) + dv * Interval(p_lo, p_hi)
    vel = Interval(vc) - dv * Interval(e_lo, e_hi)
    return rho, vel


def length_enclosure(seg: WinchSegment, s_lo: float, s_hi: float) -> Interval:
    """Interval (m,) holding rho(s) of every cable for every real s in [s_lo, s_hi].

    Where the velocity has a certified sign over the sub-interval (V is monotone
    in s, so its sign at both ends decides) rho is monotone and the hull of the
    two end enclosures is exact up to rounding; elsewhere the interval evaluation
    of ``rho0 + V0 s + (Vc - V0) psi(s)`` with ``psi`` increasing is used.
    """
    if not 0.0 <= s_lo <= s_hi:
        raise ValueError(f"bad time offsets [{s_lo}, {s_hi}]")
    if seg.bounded:
        return _bounded_length_enclosure(seg, s_lo, s_hi)
    r_lo, v_lo = _point_enclosures(seg, s_lo)
    if s_hi == s_lo:
        return r_lo

    def general() -> Interval:
        _e_lo, _, p_lo, _ = _decay_enclosure(float(s_lo), seg.time_constant)
        _, _e_hi, _, p_hi = _decay_enclosure(float(s_hi), seg.time_constant)
        dv = Interval(seg.commanded) - Interval(seg.velocity)
        return (Interval(seg.length) + Interval(seg.velocity) * Interval(s_lo, s_hi)) + dv * Interval(p_lo, p_hi)

    return _monotone_hull(r_lo, v_lo, *_point_enclosures(seg, s_hi), general)


def _monotone_hull(r_lo: Interval, v_lo: Interval, r_hi: Interval, v_hi: Interval,
                   general: Callable[[], Interval]) -> Interval:
    """rho over [s_lo, s_hi] from its enclosures ``r_lo``, ``r_hi`` at the two ends: their
    hull for the cables whose velocity has a certified sign at both ends (V is monotone in
    s, so rho is monotone over the interval), else ``general()`` (the interval formula)."""
    out = hull(r_lo, r_hi)
    monotone = ((v_lo.lo > 0) & (v_hi.lo > 0)) | ((v_lo.hi < 0) & (v_hi.hi < 0))
    if not bool(np.all(monotone)):
        g = general()
        out = Interval(np.where(monotone, out.lo, g.lo), np.where(monotone, out.hi, g.hi))
    return out


def velocity_enclosure(seg: WinchSegment, s_lo: float, s_hi: float) -> Interval:
    """Interval (m,) holding V(s) for every s in [s_lo, s_hi] (V is monotone in s)."""
    if seg.bounded:
        return hull(_bounded_point_enclosures(seg, s_lo)[1], _bounded_point_enclosures(seg, s_hi)[1])
    _, v_lo = _point_enclosures(seg, s_lo)
    _, v_hi = _point_enclosures(seg, s_hi)
    return hull(v_lo, v_hi)


def acceleration_factors(seg: WinchSegment, s_lo: float, s_hi: float) -> tuple[Interval, Interval]:
    """V'(s) = (Vc - V0) exp(-s/t_a) / t_a as ``K eps(s)``: K = Vc - V0 (m,), m/s, and the
    enclosure (1/s, > 0) of the factor ``eps(s) = exp(-s/t_a) / t_a`` for s in [s_lo, s_hi] (and
    t_a in its range for a bounded segment, whose K holds every V0 of the bounds; eps is not
    monotone in t_a: interval evaluation).  One factor for every cable: V'(s) of all cables is K
    times the same eps(s), which :func:`acceleration_enclosure` (each V' over the interval) loses."""
    if seg.bounded:
        t_lo, t_hi = seg.time_constant_min, seg.time_constant_max
        _, d = _bounded_parameters(seg)
    else:
        t_lo = t_hi = seg.time_constant
        d = Interval(seg.velocity) - Interval(seg.commanded)
    e_hi = _decay_enclosure(float(s_lo), t_hi)[1]
    e_lo = _decay_enclosure(float(s_hi), t_lo)[0]
    return -d, Interval(_nd(e_lo / t_hi, -math.inf), _nd(e_hi / t_lo, math.inf))


def acceleration_enclosure(seg: WinchSegment, s_lo: float, s_hi: float) -> Interval:
    """Interval (m,) holding V'(s) = (Vc - V0) exp(-s/t_a) / t_a for s in [s_lo, s_hi], m/s^2."""
    if seg.bounded:  # -D exp(-s/t_a) / t_a over [s_lo, s_hi] x [t_lo, t_hi] (not monotone in t_a)
        k, eps = acceleration_factors(seg, s_lo, s_hi)
        return k * eps
    _, e_hi, _, _ = _decay_enclosure(float(s_lo), seg.time_constant)
    e_lo, _, _, _ = _decay_enclosure(float(s_hi), seg.time_constant)
    dv = Interval(seg.commanded) - Interval(seg.velocity)
    return (dv * Interval(e_lo, e_hi)) / seg.time_constant



# ------------------------------------------------------------- measurement bounds
# A bounded segment: rho0 in R0, V0 in W0, t_a in [t_lo, t_hi] (Vc exact).  Written as
#     rho(s) = rho0 + Vc s + (V0 - Vc) phi(s, t_a),   phi = t_a (1 - exp(-s/t_a)) = s - psi,
#     V(s)   = Vc + (V0 - Vc) exp(-s/t_a),
# phi in [0, s] is increasing in s and in t_a (d phi / d t_a = 1 - (1 + u) e^-u >= 0,
# u = s/t_a), exp(-s/t_a) increasing in t_a and decreasing in s.  At one s each
# parameter occurs once, so the interval evaluation over the box is sharp (up to rounding).


def _bounded_parameters(seg: WinchSegment) -> tuple[Interval, Interval]:
    """``(R0, D)``: the true rho0 (m) and V0 - Vc (m/s) of every cable, rounded outward
    (an error of 0 keeps the value exact)."""
    le, ve = seg.errors()
    r0 = Interval(
        np.where(le == 0.0, seg.length, np.nextafter(seg.length - le, -np.inf)),
        np.where(le == 0.0, seg.length, np.nextafter(seg.length + le, np.inf)),
    )
    w0 = Interval(
        np.where(ve == 0.0, seg.velocity, np.nextafter(seg.velocity - ve, -np.inf)),
        np.where(ve == 0.0, seg.velocity, np.nextafter(seg.velocity + ve, np.inf)),
    )
    return r0, w0 - Interval(seg.commanded)


def _phi_enclosure(s: float, t_lo: float, t_hi: float) -> tuple[float, float]:
    """Enclosure of phi(s, t_a) = s - psi(s) for every t_a in [t_lo, t_hi] (increasing in t_a)."""
    if s == 0.0:
        return 0.0, 0.0
    p_hi = _decay_enclosure(s, t_lo)[3]
    p_lo = _decay_enclosure(s, t_hi)[2]
    return max(_nd(s - p_hi, -math.inf), 0.0), min(_nd(s - p_lo, math.inf), s)


def _bounded_point_enclosures(seg: WinchSegment, s: float) -> tuple[Interval, Interval]:
    """Enclosures of rho(s) and V(s) (m,) at one float s, for every history in the bounds."""
    s = float(s)
    t_lo, t_hi = seg.time_constant_min, seg.time_constant_max
    r0, d = _bounded_parameters(seg)
    e_lo = _decay_enclosure(s, t_lo)[0]
    e_hi = _decay_enclosure(s, t_hi)[1]
    f_lo, f_hi = _phi_enclosure(s, t_lo, t_hi)
    vc = Interval(seg.commanded)
    rho = (r0 + vc * s) + d * Interval(f_lo, f_hi)
    vel = vc + d * Interval(e_lo, e_hi)
    return rho, vel


def _bounded_length_enclosure(seg: WinchSegment, s_lo: float, s_hi: float) -> Interval:
    """:func:`length_enclosure` of a bounded segment: where V has a certified sign at both
    ends over the whole box, rho is monotone in s for every history (V is monotone in s),
    so the hull of the two end enclosures holds; elsewhere R0 + Vc [s_lo, s_hi] + D phi([s_lo,
    s_hi] x [t_lo, t_hi]) with phi increasing in both."""
    r_lo, v_lo = _bounded_point_enclosures(seg, s_lo)
    if s_hi == s_lo:
        return r_lo

    def general() -> Interval:
        t_lo, t_hi = seg.time_constant_min, seg.time_constant_max
        r0, d = _bounded_parameters(seg)
        f_lo = _phi_enclosure(float(s_lo), t_lo, t_hi)[0]
        f_hi = _phi_enclosure(float(s_hi), t_lo, t_hi)[1]
        return (r0 + Interval(seg.commanded) * Interval(s_lo, s_hi)) + d * Interval(f_lo, f_hi)

    return _monotone_hull(r_lo, v_lo, *_bounded_point_enclosures(seg, s_hi), general)

