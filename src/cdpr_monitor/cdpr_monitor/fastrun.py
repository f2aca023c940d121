"""Compiled run of consecutive segments on the tracker's fast path: segments whose first step
covers them and is certified FEASIBLE (or NEAR_TAUT at rest), one compiled call for up to one
outer-loop period.

Inside one period of the controller's outer loop the commanded velocity Vc is constant and each
inner-loop segment starts where the last one ended: segment k + 1's packed state is
:data:`cdpr_monitor.winch.state_at` of segment k's at its duration (what
:meth:`~cdpr_monitor.controller.WinchController.next_segment` computes).  :func:`_run` walks such
segments in compiled code: per segment the same checks as :meth:`WinchSegment.check
<cdpr_monitor.winch.WinchSegment.check>`, one call of the certification kernel
(:func:`cdpr_monitor.fastcert._kernel`) over the whole segment with the same arguments as the
Python path gives it, the tracker's step rule (:func:`cdpr_monitor.tracker._growth`,
:meth:`cdpr_monitor.tracker.StepCeiling.grown`, :func:`cdpr_monitor.tracker._reaches_end`: the
same floating-point operations) and the winch step; a segment with measurement bounds passes them
on to the next ones.  A segment certified NEAR_TAUT over its whole length right after a near-taut
piece is accepted as the tracker's walk accepts it at rest (``Tracker._near_taut_step``).  It
stops before a segment whose carried step does not cover it or whose state fails the checks
(nothing certified there), or after any other verdict (its codes and output are returned: the
tracker's general walk goes on from that verdict).  So every certificate is the one the Python path makes, bit for
bit (``test/lib/test_fastrun.py`` compares whole runs); only the Python between the calls is
gone.  Nothing here decides a status: the kernel does, as on every path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fastcert import (
    _FEAS,
    _NEAR,
    _OK,
    C_FAILURE,
    C_FLAGS,
    C_STATUS,
    C_Y_WRITTEN,
    _kernel,
    _out_layout,
    model_layout,
    out_layout,
)
from .winch import _state_at

__all__ = ["STOP_COUNT", "STOP_STEP", "STOP_VERDICT", "run_segments", "warm_up"]

# the tracker's constants (this module is below it: test_fastrun checks they are equal)
_BELOW = 0.75  # tracker._BELOW
_TAIL = 1e-6  # tracker._TAIL

_state_at_compiled = njit(cache=True)(_state_at)

# stop reasons (the first value returned by _run)
STOP_COUNT = 0  # every segment asked for was certified FEASIBLE (or accepted near-taut at rest)
STOP_STEP = 1  # segment `done` was not tried: the carried step does not cover it, or its state fails the checks
STOP_VERDICT = 2  # segment `done` was certified, neither FEASIBLE nor accepted at rest: its codes, output returned


@njit(cache=True)
def _state_ok(spk, m, duration):
    """:meth:`WinchSegment.check`'s pass condition for a segment of the run whose measurement
    bounds, if any, are the first segment's (checked there): finite duration, positive duration
    and time constant, every packed value finite, every length positive and, with bounds, every
    length less its error positive."""
    t_a = spk[3 * m]
    if not (math.isfinite(duration) and duration > 0.0 and math.isfinite(t_a) and t_a > 0.0):
        return False
    total = 0.0
    for i in range(spk.size):
        total += spk[i]
    if not math.isfinite(total):
        return False
    bounded = spk.size > 3 * m + 1
    for i in range(m):  # noqa: SIM110 (numba compiles no generator into all())
        if not spk[i] > 0.0 or (bounded and not spk[i] - spk[3 * m + 1 + i] > 0.0):
            return False
    return True


@njit(cache=True)
def _run(mpk, m, taut, k0, count, period, start0, dur0, states, states_ro, guess, inflation, method,
         y, have_y, near_taut, h, ceiling, rest, codes_all, outs):
    """Certify up to ``count`` segments k0, k0 + 1, ... (inner period ``period``, s; the first
    starting at ``start0`` s for ``dur0`` s, the others at k * period for (k + 1) * period - k *
    period, as the controller's) with configuration ``taut``.  ``states`` (count + 1, 3 m + 1, or
    5 m + 3 with measurement bounds): row 0 the first segment's packed array, the next rows' first
    3 m + 1 values written (the winch step), their bounds row 0's;
    ``states_ro``: the same memory read-only (the kernel's segment argument).  ``guess`` (nz,),
    ``y`` (nz, nz) and ``have_y``: the approximate solution and preconditioner of the last
    certification (updated as the Python path updates them); ``h``: the carried step (s);
    ``ceiling``: :class:`~cdpr_monitor.tracker.StepCeiling` as floats (updated); ``rest``: the
    tracker's ``_near_end`` and ``_prev_uncertain`` (1 or 0, updated).  A segment certified
    NEAR_TAUT over its whole length right after a near-taut piece (``_near_end``; with
    measurement bounds not after an UNCERTAIN segment, where the tracker first certifies the
    segment's end) is accepted as the tracker's walk accepts it at rest (the step doubled), any
    other status stops the run.  Row j of ``codes_all`` / ``outs``: segment j's kernel codes and
    output.  Returns (stop reason, segments certified FEASIBLE or accepted near-taut, the
    carried step after them, have_y)."""
    nz = guess.size
    _, _, _, _, _, _, _, i_room, _ = _out_layout(nz, m)
    ynext = np.empty((nz, nz))
    for j in range(count):
        k = k0 + j
        if j == 0:
            start = start0
            dur = dur0
        else:
            start = k * period
            dur = (k + 1) * period - start
        _state_at_compiled(states[j], m, dur, states[j + 1])
        if j > 0 and not (math.isfinite(start) and _state_ok(states[j], m, dur)):
            return STOP_STEP, j, h, have_y
        if not h >= dur - _TAIL * dur:
            return STOP_STEP, j, h, have_y
        codes, out = _kernel(mpk, states_ro[j], m, taut, 0.0, dur, guess, inflation, method, y, have_y, ynext,
                             near_taut)
        codes_all[j, :] = codes
        outs[j, :] = out
        if codes[C_Y_WRITTEN] == 1:
            y[:, :] = ynext
            have_y = True
        if codes[C_FAILURE] != _OK:
            return STOP_VERDICT, j, h, have_y
        if codes[C_STATUS] == _FEAS:
            room = out[i_room]
            growth = 2.0 if room >= 2.0 else 1.5 if room >= 1.0 else 1.2
            h = _grown(ceiling, h, growth, dur)
            rest[0] = 0
        elif codes[C_STATUS] == _NEAR and rest[0] == 1 and (states.shape[1] == 3 * m + 1 or rest[1] == 0):
            h = 2.0 * h  # (Tracker._near_taut_step)
        else:
            return STOP_VERDICT, j, h, have_y
        rest[1] = 0
        guess[:] = out[:nz]
    return STOP_COUNT, count, h, have_y


@njit(cache=True)
def _grown(ceiling, h, growth, length):
    """:meth:`cdpr_monitor.tracker.StepCeiling.grown` on the floats of ``ceiling`` (length,
    streak, backoff, probe), the same operations."""
    g = growth * h
    if ceiling[0] < np.inf:
        ceiling[1] += 1.0
        if ceiling[1] >= ceiling[2]:
            ceiling[3] = ceiling[0]
            ceiling[0] = np.inf
        elif g > _BELOW * ceiling[0]:
            g = max(h, _BELOW * ceiling[0])
    elif ceiling[3] > 0.0 and length >= ceiling[3]:
        ceiling[2] = 2.0
        ceiling[3] = 0.0
    return g


def run_segments(
    mpk: np.ndarray, m: int, taut: np.ndarray, k0: int, count: int, period: float, start0: float, dur0: float,
    first: np.ndarray, guess: np.ndarray, inflation: float, method: int, y: np.ndarray, have_y: bool,
    near_taut: float, h: float, ceiling: np.ndarray, rest: np.ndarray,
) -> tuple[int, int, float, bool, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_run` with its arrays allocated: ``first`` the first segment's packed state (3 m + 1,);
    with measurement bounds (5 m + 3,) they hold for every segment of the run.  ``guess``, ``y``,
    ``ceiling`` and ``rest`` are updated in place as :func:`_run` says (the tracker passes
    copies of its own).  Returns (stop reason, done,
    h, have_y, states (count + 1, first.size) read-only, codes (count, ...), outs (count, ...))."""
    nz = guess.size
    size = out_layout(nz, m)[-1]
    states = np.empty((count + 1, first.size))
    states[:] = first  # (a bounded segment's bounds, the same in every row)
    ro = states.view()
    ro.setflags(write=False)
    codes = np.zeros((count, C_FLAGS + m), dtype=np.int64)
    outs = np.zeros((count, size))
    stop, done, h, have_y = _run(mpk, m, taut, k0, count, period, start0, dur0, states, ro, guess, inflation,
                                 method, y, have_y, near_taut, h, ceiling, rest, codes, outs)
    return int(stop), int(done), float(h), bool(have_y), ro, codes, outs


def warm_up() -> None:
    """Load (or compile) :func:`_run` now, on one synthetic segment (its argument types are those
    of the tracker's calls: one compiled specialization), so that no run's first period holds it."""
    m = 8
    mpk = np.random.default_rng(0).uniform(0.1, 1.0, model_layout(m)[-1])
    first = np.zeros(3 * m + 1)
    first[:m] = 5.0
    first[3 * m] = 0.005
    run_segments(mpk, m, np.arange(6, dtype=np.int64), 0, 1, 1e-3, 0.0, 1e-3, first, np.ones(12), 2.0, 0,
                 np.eye(12), False, 0.0, 1e-3, np.array([np.inf, 0.0, 2.0, 0.0]), np.zeros(2, dtype=np.int64))
