"""Timed pose tables: the points of the ``waypoints`` and ``csv`` trajectory kinds, read,
checked and joined by the interpolation of :mod:`cdpr_monitor.waypoints`.

A :class:`PoseTable` holds N >= 2 timed poses of the platform frame: times (s, increasing,
the first one 0), positions (m, world frame), rotations (platform to world) and, where the
table gives them, velocities (m/s, world frame), accelerations (m/s^2, world frame) and body
angular velocities (rad/s, platform frame).  :meth:`PoseTable.trajectory` turns it into a
:class:`~cdpr_monitor.waypoints.WaypointTrajectory`; the derivatives a table does not give are

* ``given``: zero (every point without a velocity is a stop: between two such points the
  platform moves on the straight line, waypoints.py's rest-to-rest time law);
* ``estimated``: from the neighbouring points, per coordinate, by the monotone rule of
  Fritsch and Butland (scipy's ``PchipInterpolator``): with the slopes ``s0`` and ``s1`` of
  the two neighbouring intervals (lengths ``h0``, ``h1``), ``v = (w0 + w1) / (w0 / s0 + w1 /
  s1)``, ``w0 = 2 h1 + h0``, ``w1 = h1 + 2 h0``, where ``s0`` and ``s1`` have the same sign,
  else 0 (no overshoot: a hold, two equal consecutive points, stays still); body angular
  velocities by the same rule on ``log(R_{i-1}^T R_i) / h0`` and ``log(R_i^T R_{i+1}) / h1``;
  accelerations by the three-point derivative of the velocities (exact for a quadratic),
  zero where the velocity is zero at a point equal to a neighbour (a hold stays still);
  the first and last points at rest (zero velocity and acceleration).

:func:`read_pose_csv` reads the CSV format (see :data:`CSV_COLUMNS` and docs/trajectories.md).
Errors are :class:`PoseTableError` (a ``ValueError``) with one line naming the file and line.
"""

from __future__ import annotations

import os
import pathlib
from dataclasses import dataclass

import numpy as np

from .kinematics import rotation_from_rpy
from .waypoints import (
    UNIT_QUATERNION_TOLERANCE,
    WaypointsError,
    WaypointTrajectory,
    rotation_from_quaternion,
    rotation_log_many,
)

__all__ = [
    "CSV_COLUMNS",
    "DERIVATIVES",
    "MAX_CSV_BYTES",
    "PoseTable",
    "PoseTableError",
    "read_pose_csv",
]

#: How a table's missing derivatives are filled (see the module docstring).
DERIVATIVES = ("given", "estimated")
#: Largest CSV file read, bytes (about 300 000 rows of 10 columns).
MAX_CSV_BYTES = 32 << 20
#: The CSV column groups: a group is given whole or not at all.
CSV_COLUMNS: dict[str, tuple[str, ...]] = {
    "time": ("t",),  # s
    "position": ("x", "y", "z"),  # m, world frame
    "quaternion": ("qx", "qy", "qz", "qw"),  # unit quaternion, platform to world
    "rpy": ("roll", "pitch", "yaw"),  # rad, about fixed x, y, z (as orientation_rpy)
    "velocity": ("vx", "vy", "vz"),  # m/s, world frame
    "acceleration": ("ax", "ay", "az"),  # m/s^2, world frame
    "angular_velocity": ("wx", "wy", "wz"),  # rad/s, platform frame
}
_REQUIRED_GROUPS = ("time", "position")
_ORIENTATION_GROUPS = ("quaternion", "rpy")


class PoseTableError(ValueError):
    """A table of timed poses that does not define a trajectory (one line naming the file and
    the row or key)."""


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class PoseTable:
    """N >= 2 timed poses (see the module docstring); ``rows[i]`` says where point i comes from
    (``"line 12"`` of a CSV, ``"key 'trajectory.waypoints[3]'"`` of a YAML file), ``source`` the
    file.  Arrays are read-only; ``velocities``, ``accelerations`` and ``angular_velocities``
    are None where the table does not give them (rows of a YAML table that do not give one
    hold zeros)."""

    times: np.ndarray  # (N,) s, increasing, times[0] == 0
    positions: np.ndarray  # (N, 3) m, world frame
    rotations: np.ndarray  # (N, 3, 3) platform to world
    velocities: np.ndarray | None  # (N, 3) m/s, world frame
    accelerations: np.ndarray | None  # (N, 3) m/s^2, world frame
    angular_velocities: np.ndarray | None  # (N, 3) rad/s, platform frame
    rows: tuple[str, ...]
    source: str

    @classmethod
    def checked(
        cls,
        times: np.ndarray,
        positions: np.ndarray,
        rotations: np.ndarray,
        rows: tuple[str, ...],
        source: str,
        velocities: np.ndarray | None = None,
        accelerations: np.ndarray | None = None,
        angular_velocities: np.ndarray | None = None,
    ) -> PoseTable:
        """The table, after checking: at least two points, finite values, times increasing from
        0; :class:`PoseTableError` names the first point at fault."""
        t = np.asarray(times, dtype=np.float64)
        if t.ndim != 1 or len(t) < 2:
            raise PoseTableError(f"{source}: fewer than two points ({t.size}): a trajectory needs at least two")
        named = {"time": t, "position": positions, "rotation": rotations, "velocity": velocities,
                 "acceleration": accelerations, "angular velocity": angular_velocities}
        for name, arr in named.items():
            if arr is None:
                continue
            a = np.asarray(arr, dtype=np.float64)
            bad = ~np.isfinite(a.reshape(len(t), -1)).all(axis=1)
            if bad.any():
                i = int(np.argmax(bad))
                raise PoseTableError(f"{source}: {rows[i]}: {name} not finite")
        if t[0] != 0.0:
            raise PoseTableError(f"{source}: {rows[0]}: the first point must be at t = 0 s, not {t[0]:g} s")
        steps = np.diff(t)
        if not np.all(steps > 0.0):
            i = int(np.argmax(steps <= 0.0)) + 1
            raise PoseTableError(f"{source}: {rows[i]}: times not increasing: {t[i]:.9g} s after "
                                 f"{t[i - 1]:.9g} s ({rows[i - 1]})")
        opt = [None if a is None else _readonly(a) for a in (velocities, accelerations, angular_velocities)]
        return cls(_readonly(t), _readonly(positions), _readonly(rotations), opt[0], opt[1], opt[2],
                   tuple(rows), source)

    def __len__(self) -> int:
        """Number of points."""
        return len(self.times)

    @property
    def duration(self) -> float:
        """Time of the last point, s."""
        return float(self.times[-1])

    def trajectory(self, derivatives: str = "given") -> WaypointTrajectory:
        """The interpolated trajectory; ``derivatives`` (:data:`DERIVATIVES`) fills what the
        table does not give (module docstring)."""
        if derivatives not in DERIVATIVES:
            raise PoseTableError(f"{self.source}: derivatives {derivatives!r}: not one of {', '.join(DERIVATIVES)}")
        v, a, w = self.velocities, self.accelerations, self.angular_velocities
        if derivatives == "estimated":
            if v is None:
                v = _monotone_slopes(self.times, self.positions)
            if w is None:
                w = _monotone_slopes(self.times, None, _body_increments(self.rotations))
            if a is None:
                a = _derivative_of(self.times, v, self.positions)
        try:
            return WaypointTrajectory.through(self.times, self.positions, self.rotations, v, a, w)
        except WaypointsError as err:  # checked() leaves nothing for it to refuse; named anyway
            raise PoseTableError(f"{self.source}: {err}") from None

    def lengths_outside(self, exit_points: np.ndarray, attachment_points: np.ndarray,
                        length_range: tuple[float, float]) -> tuple[int, int, float] | None:
        """The first (point, cable, length m) whose inverse-kinematics length ``|A_i - (p + R b_i)|``
        is not in ``(min, max]`` of ``length_range`` (the range a certifier accepts), or None."""
        lo, hi = length_range
        b = self.positions[:, None, :] + np.einsum("njk,ik->nij", self.rotations, attachment_points)
        lengths = np.linalg.norm(np.asarray(exit_points)[None, :, :] - b, axis=2)
        bad = (lengths <= lo) | (lengths > hi) | ~np.isfinite(lengths)
        if not bad.any():
            return None
        i, k = (int(x) for x in np.argwhere(bad)[0])
        return i, k, float(lengths[i, k])


def _monotone_slopes(t: np.ndarray, values: np.ndarray | None, increments: np.ndarray | None = None) -> np.ndarray:
    """Fritsch-Butland derivatives (N, d) at the points: of ``values`` (N, d), or of a curve
    whose increments between consecutive points are ``increments`` (N - 1, d); zero at both ends."""
    h = np.diff(t)
    d = increments if increments is not None else np.diff(np.asarray(values), axis=0)
    s = d / h[:, None]
    out = np.zeros((len(t), s.shape[1]))
    s0, s1 = s[:-1], s[1:]
    h0, h1 = h[:-1, None], h[1:, None]
    w0, w1 = 2.0 * h1 + h0, h1 + 2.0 * h0
    same = (s0 * s1) > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = (w0 + w1) / (w0 / s0 + w1 / s1)
    out[1:-1] = np.where(same, mean, 0.0)
    return out


def _body_increments(rotations: np.ndarray) -> np.ndarray:
    """``log(R_i^T R_{i+1})`` (N - 1, 3), rad, platform frame of ``R_i``."""
    return rotation_log_many(np.transpose(rotations[:-1], (0, 2, 1)) @ rotations[1:])


def _derivative_of(t: np.ndarray, v: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Three-point derivative (N, 3) of ``v`` (N, 3) at the interior points (exact for a
    quadratic), zero at both ends and, per coordinate, where ``v`` is zero at a point whose
    value in ``x`` (N, 3) equals a neighbour's (a hold stays still)."""
    out = np.zeros_like(v)
    if len(t) < 3:
        return out
    h0, h1 = np.diff(t)[:-1, None], np.diff(t)[1:, None]
    vm, v0, vp = v[:-2], v[1:-1], v[2:]
    out[1:-1] = (h0 * h0 * vp - h1 * h1 * vm + (h1 * h1 - h0 * h0) * v0) / (h0 * h1 * (h0 + h1))
    still = (v0 == 0.0) & ((x[1:-1] == x[:-2]) | (x[1:-1] == x[2:]))
    out[1:-1][still] = 0.0
    return out


# --------------------------------------------------------------------------- CSV


def read_pose_csv(path: str | os.PathLike[str]) -> PoseTable:
    """Read a CSV table of timed poses (docs/trajectories.md): a header line naming the columns
    (:data:`CSV_COLUMNS`: ``t``, ``x, y, z``, one orientation group ``qx, qy, qz, qw`` or
    ``roll, pitch, yaw``, optionally ``vx, vy, vz``, ``ax, ay, az``, ``wx, wy, wz``; any order),
    then one line per pose; blank lines and lines starting with ``#`` are skipped.  The times
    are shifted so that the first row is at t = 0 (a table of ``time_from_start`` from 0 is
    unchanged).  :class:`PoseTableError` names the file and line of the first problem."""
    p = pathlib.Path(path)
    try:
        with open(p, "rb") as f:
            raw = f.read(MAX_CSV_BYTES + 1)
        if len(raw) > MAX_CSV_BYTES:
            raise PoseTableError(f"{p}: larger than {MAX_CSV_BYTES} bytes: refused")
        text = raw.decode("utf-8-sig")
    except OSError as exc:
        raise PoseTableError(f"{p}: cannot read file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise PoseTableError(f"{p}: not UTF-8 text: {exc.reason} at byte {exc.start}") from None
    lines = text.splitlines()
    numbered = [(n + 1, line) for n, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise PoseTableError(f"{p}: no header line (expected columns t, x, y, z and an orientation)")
    header_line, header = numbered[0]
    names = [c.strip() for c in header.split(",")]
    index = _columns(p, header_line, names)
    body = numbered[1:]
    if len(body) < 2:
        raise PoseTableError(f"{p}: fewer than two rows ({len(body)}): a trajectory needs at least two")
    width = len(names)
    split = [line.split(",") for _, line in body]
    for (n, _), fields in zip(body, split):
        if len(fields) != width:
            raise PoseTableError(f"{p}: line {n}: {len(fields)} values, the header has {width} columns")
    try:
        values = np.array([[float(x) for x in fields] for fields in split])
    except ValueError:
        for (n, _), fields in zip(body, split):
            for c, x in enumerate(fields):
                try:
                    float(x)
                except ValueError:
                    raise PoseTableError(f"{p}: line {n}: column '{names[c]}': not a number: "
                                         f"{x.strip()[:40]!r}") from None
        raise
    bad = ~np.isfinite(values)
    if bad.any():
        r, c = (int(x) for x in np.argwhere(bad)[0])
        raise PoseTableError(f"{p}: line {body[r][0]}: column '{names[c]}': not a finite number ({values[r, c]})")
    rows = tuple(f"line {n}" for n, _ in body)

    def group(name: str) -> np.ndarray | None:
        cols = index.get(name)
        return None if cols is None else values[:, cols]

    times = values[:, index["time"][0]] - values[0, index["time"][0]]
    quat = group("quaternion")
    if quat is not None:
        norm = np.sqrt(np.sum(quat * quat, axis=1))
        bad_norm = np.abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE
        if bad_norm.any():
            r = int(np.argmax(bad_norm))
            try:
                rotation_from_quaternion(quat[r], "quaternion (qx, qy, qz, qw)")
            except WaypointsError as err:
                raise PoseTableError(f"{p}: {rows[r]}: {err}") from None
        rotations = _rotations_of_quaternions(quat / norm[:, None])
    else:
        rpy = group("rpy")
        assert rpy is not None  # _columns requires one orientation group
        rotations = np.array([rotation_from_rpy(a) for a in rpy])
    positions = group("position")
    assert positions is not None
    return PoseTable.checked(times, positions, rotations, rows, str(p), velocities=group("velocity"),
                             accelerations=group("acceleration"), angular_velocities=group("angular_velocity"))


def _rotations_of_quaternions(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions (N, 4) ``(x, y, z, w)``: the formula of
    :func:`~cdpr_monitor.waypoints.rotation_from_quaternion`, for all rows at once."""
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    out = np.empty((len(q), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = 2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)
    out[:, 2, 0], out[:, 2, 1], out[:, 2, 2] = 2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)
    return out


def _columns(path: pathlib.Path, line: int, names: list[str]) -> dict[str, list[int]]:
    """Column indices of each group given in the header ``names``; :class:`PoseTableError` for
    an unknown, duplicate or missing column, a partial group, or zero or two orientations."""
    where = f"{path}: line {line} (header)"
    known = {c: g for g, cols in CSV_COLUMNS.items() for c in cols}
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name not in known:
            raise PoseTableError(f"{where}: extra column {name[:40]!r} (columns: "
                                 f"{', '.join(c for cols in CSV_COLUMNS.values() for c in cols)})")
        if name in seen:
            raise PoseTableError(f"{where}: duplicate column {name!r}")
        seen[name] = i
    out: dict[str, list[int]] = {}
    for g, cols in CSV_COLUMNS.items():
        present = [c for c in cols if c in seen]
        if not present:
            continue
        if len(present) != len(cols):
            missing = [c for c in cols if c not in seen]
            raise PoseTableError(f"{where}: missing column {missing[0]!r} (the {g.replace('_', ' ')} columns "
                                 f"{', '.join(cols)} come together)")
        out[g] = [seen[c] for c in cols]
    for g in _REQUIRED_GROUPS:
        if g not in out:
            raise PoseTableError(f"{where}: missing column {CSV_COLUMNS[g][0]!r} (required: t, x, y, z)")
    orientations = [g for g in _ORIENTATION_GROUPS if g in out]
    if len(orientations) != 1:
        raise PoseTableError(f"{where}: {'no' if not orientations else 'two'} orientation column groups: "
                             "give either qx, qy, qz, qw or roll, pitch, yaw")
    return out
