"""Verified solution of interval linear systems ``A x = b``.

Two methods, both returning an :class:`~cdpr_monitor.interval.Interval` that
holds the solution of ``A x = b`` for every real ``A`` in the interval matrix and
every ``b`` in the interval vector (or raising :class:`SingularSystemError`):

* :func:`gauss_elimination`: the paper's method (section II-D): precondition by
  the inverse of the midpoint matrix, then interval Gauss elimination without
  pivoting and interval back substitution.
* :func:`krawczyk_solve`: the linear Krawczyk operator
  ``x~ + Y (b - A x~) + (I - Y A)(X - x~)``; existence and uniqueness follow from
  ``||I - Y A||_inf < 1``.  Usually tighter and cheaper; used as a cross-check.
"""

from __future__ import annotations

import numpy as np

from .interval import Interval, IntervalError, as_interval, intersect, matmul, norm_inf_upper
from .verdict import Failure, FailureError

__all__ = ["SingularSystemError", "gauss_elimination", "krawczyk_solve"]


class SingularSystemError(FailureError):
    """The interval linear system could not be solved: a pivot interval holds 0 or
    the preconditioned matrix is not contracting.  Try a narrower interval matrix
    (a shorter time step) or check the configuration for a singularity.

    ``failure`` is its code (one of :data:`~cdpr_monitor.verdict.STATICS_FAILURES`),
    ``detail`` the values of its text (:data:`~cdpr_monitor.verdict.REASONS`)."""


def _preconditioner(a: Interval) -> np.ndarray:
    try:
        y: np.ndarray = np.linalg.inv(a.mid())
    except np.linalg.LinAlgError:
        raise SingularSystemError(Failure.STATICS_SINGULAR) from None
    if not np.all(np.isfinite(y)):
        raise SingularSystemError(Failure.STATICS_SINGULAR)
    return y


def _check_dims(a: Interval, b: Interval) -> None:
    if a.lo.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"matrix must be square, got shape {a.shape}")
    if b.shape[0] != a.shape[0]:
        raise ValueError(f"right-hand side has {b.shape[0]} rows, matrix has {a.shape[0]}")


def gauss_elimination(a_in: Interval | np.ndarray, b_in: Interval | np.ndarray) -> Interval:
    """Preconditioned interval Gauss elimination (paper section II-D)."""
    a, b = as_interval(a_in), as_interval(b_in)
    _check_dims(a, b)
    n = a.shape[0]
    y = _preconditioner(a)
    m = matmul(y, a)
    r = matmul(y, b)
    vector = r.lo.ndim == 1
    if vector:
        r = r.reshape(n, 1)
    for k in range(n - 1):
        piv = m[k, k]
        if bool(piv.contains_zero()):
            raise SingularSystemError(Failure.STATICS_PIVOT, pivot=k)
        f = m[k + 1 :, k] / piv  # (n-k-1,)
        f_col = Interval(f.lo[:, None], f.hi[:, None])
        m_k = m[k, k + 1 :]
        m[k + 1 :, k + 1 :] = m[k + 1 :, k + 1 :] - f_col * Interval(m_k.lo[None, :], m_k.hi[None, :])
        r_k = r[k]
        r[k + 1 :] = r[k + 1 :] - f_col * Interval(r_k.lo[None, :], r_k.hi[None, :])
    x = Interval(np.zeros_like(r.lo), np.zeros_like(r.hi))
    for k in range(n - 1, -1, -1):
        piv = m[k, k]
        if bool(piv.contains_zero()):
            raise SingularSystemError(Failure.STATICS_PIVOT, pivot=k)
        if k < n - 1:
            row = m[k, k + 1 :]
            acc = (Interval(row.lo[:, None], row.hi[:, None]) * x[k + 1 :]).sum(axis=0)
            s = r[k] - acc
        else:
            s = r[k]
        x[k] = s / piv
    return x.reshape(n) if vector else x


def krawczyk_solve(
    a_in: Interval | np.ndarray, b_in: Interval | np.ndarray, iterations: int = 2
) -> Interval:
    """Verified solve by the linear Krawczyk operator (Neumann-series bound)."""
    a, b = as_interval(a_in), as_interval(b_in)
    _check_dims(a, b)
    n = a.shape[0]
    y = _preconditioner(a)
    x0 = y @ b.mid()
    z = matmul(y, b - matmul(a, x0))
    c = as_interval(np.eye(n)) - matmul(y, a)
    beta = norm_inf_upper(c)
    if not beta < 1.0:
        raise SingularSystemError(Failure.STATICS_NOT_CONTRACTING, beta=beta)
    zmag = z.mag()
    e = float(np.max(zmag if zmag.ndim == 1 else zmag.max(axis=0))) / (1.0 - beta)
    e = float(np.nextafter(e * (1.0 + 1e-12), np.inf))
    x = Interval.from_mid_rad(x0, np.full_like(x0, e))
    for _ in range(iterations):
        try:
            x = intersect(x, z + x0 + matmul(c, x - x0))
        except IntervalError:
            raise SingularSystemError(Failure.STATICS_EMPTY) from None
    return x
