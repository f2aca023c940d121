"""Standard ROS 2 inputs of a ros2_control cable robot as bounded winch segments (ROS-free).

A ros2_control based CDPR publishes ``sensor_msgs/JointState`` (joint state broadcaster: one
sample per controller-manager update, positions in rad, velocities in rad/s) and receives its
winch velocities as ``std_msgs/Float64MultiArray`` on a velocity controller's ``commands`` topic
(rad/s, in the controller's ``joints`` order).  :class:`JointStateConverter` turns these into the
:class:`~cdpr_monitor.winch.WinchSegment` stream the certifier checks (docs/nodes.md,
"joint_input"):

* **Cables** are mapped to joints by name (:attr:`JointInputSettings.joints`, cable order); a
  message may list its joints in any order and carry other joints.  Cable length (m) =
  ``length_offset + length_scale * position`` (``length_scale`` m/rad: the drum radius, negative
  when the cable pays out for a negative angle); cable velocity (m/s) = ``length_scale *
  velocity``; a commanded joint velocity (rad/s) becomes ``length_scale * command`` (m/s).
* **Segment k** runs from sample k to sample k+1: start time and duration from the header stamps
  (time 0 = the first sample's stamp; stamps are taken as the measurement times), start lengths
  and velocities from sample k, the time constant from the settings.  It is complete (emitted)
  when sample k+1 arrives, so the stream lags one sample behind.
* **The command in force over segment k** is the last valid command received *before sample
  k*: ros2_control applies a command in the first update after it arrives (the velocity
  controller writes its command interface in update k, right after the read whose state the
  broadcaster publishes as sample k), and holds it until the next one.  The association relies
  on the two topics arriving in the order they were sent (Float64MultiArray has no stamp): a
  command that races the sample of the update that applied it is attributed to the next segment;
  bounded segments are then refused by the consistency check below if the lengths show it.
  A command of the wrong size is refused and the previous one stays in force (as
  forward_command_controller refuses it and leaves the command interfaces unchanged); a
  non-finite command, or one whose cable speed ``|length_scale * command|`` exceeds
  ``max_speed`` (the robot file's ``max_cable_speed``: the robot does something the model does not
  know), leaves no valid command (segments skipped until a valid one arrives), and so does no
  command at all yet.  Every refused command is a :data:`COMMAND` fault naming why.
* **Bounds** (``bounds`` true): the true start length of cable i lies in ``length +-
  length_error`` with ``length_error = |length_scale| * 2 pi / counts_per_revolution`` (one whole
  encoder count: truncating, rounding and ceiling encoders alike) ``+ calibration_error`` plus
  a rounding margin of the conversion; the true start velocity in ``velocity +- velocity_error``
  (the given error, or the derived one of an estimated velocity, plus a rounding margin); the
  true time constant in ``time_constant_range``.  Without a velocity in the JointState
  (``velocity_source`` ``auto`` or ``estimate``), V at sample k is estimated exactly under the
  model from the lengths of samples k-1 and k and the command of segment k-1:
  ``V_k = Vc + (L_k - L_{k-1} - Vc dt) g(t_a)``, ``g(t) = 1 / (t expm1(dt / t))`` (increasing
  in t), its error from the two length errors and g over the time-constant range.
* **Consistency**: before a bounded segment k is emitted, the measured state of sample k+1
  (its length, and its velocity when measured) must intersect what the model allows at the end
  of segment k for every history within the bounds; otherwise segment k is refused (bounds too
  small, wrong command association or time constant).  This is a check, not a proof.
* **Lost samples**: the winch model of a segment holds one commanded velocity, so a segment
  between two samples further apart than ``max_duration`` (default ``1.5 * sample_period``, the
  expected JointState period) is refused (a :data:`DURATION` fault: a command may have been
  applied by an update whose sample was lost) and the velocity is not estimated across it; the
  samples lost are counted (:attr:`JointStateConverter.samples_lost`: ``round(dt /
  sample_period) - 1``, at least 1, per such gap).
* **Refused input** (a fault each, nothing raised): a stamp not later than the previous one
  (duplicate or out of order: ignored, it takes no sequence number); a sample missing a mapped
  joint, with a position or velocity array of the wrong size or a non-finite value of a mapped
  joint: it takes its sequence number, and the segments that need it are not emitted, so that
  the certifier sees the gap (``segments a..b missing``) and re-acquires after it.

``bounds`` false gives exact segments (no error fields: the certificates are then about the
converted floats, e.g. a simulation without encoders).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .winch import WinchSegment

__all__ = ["Encoded", "Fault", "JointInputError", "JointInputSettings", "JointStateConverter", "Output", "encode"]

# fault kinds (Fault.kind)
STAMP = "stamp"  # duplicate or earlier stamp: the sample is ignored
SAMPLE = "sample"  # missing joint, wrong array size, non-finite value: the sample is refused
COMMAND = "command"  # wrong size or non-finite command
NO_COMMAND = "no_command"  # no valid command in force: the segment is skipped
NO_VELOCITY = "no_velocity"  # no velocity in the sample and none can be estimated yet
INCONSISTENT = "inconsistent"  # the next sample contradicts the segment's bounded model
DURATION = "duration"  # longer than max_duration between two samples (samples lost): refused

VELOCITY_SOURCES = ("auto", "joint_states", "estimate")

_U = 2.0**-53  # unit roundoff of float64
_MARGIN = 16 * _U  # relative rounding margin of a converted value (a few operations, generous)
_CHECK_SLACK = 1e-12  # relative slack of the consistency check (a float test, not a certificate)


class JointInputError(ValueError):
    """Settings that cannot describe the robot: ``setting`` (its name, e.g. ``length_scale``,
    ``time_constant_min/max``) and ``reason``; the message is ``"{setting}: {reason}"``."""

    def __init__(self, setting: str, reason: str) -> None:
        super().__init__(f"{setting}: {reason}")
        self.setting = setting
        self.reason = reason


class Fault(NamedTuple):
    """One refused input: ``kind`` (module constants), the sample (sequence number) it
    concerns (-1 for a command or an ignored sample), and a one-line message."""

    kind: str
    sample: int
    message: str


class Output(NamedTuple):
    """What one JointState sample gave: the segment it completed (None if none), the faults,
    and the number of commands accepted up to the segment's start (its command's count: a
    change from the previous segment's means a new command; -1 without a segment)."""

    segment: WinchSegment | None
    faults: tuple[Fault, ...]
    command_count: int = -1


def _per_joint(name: str, values: Sequence[float] | float, n: int, *, positive: bool = False,
               nonneg: bool = False, nonzero: bool = False) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=np.float64)).ravel()
    if arr.size == 1:
        arr = np.full(n, arr[0])
    if arr.size != n:
        raise JointInputError(name, f"{arr.size} values for {n} joints (give one value, or one per joint)")
    if not bool(np.all(np.isfinite(arr))):
        raise JointInputError(name, f"values must be finite, got {arr.tolist()}")
    if positive and not bool(np.all(arr > 0.0)):
        raise JointInputError(name, f"values must be > 0, got {arr.tolist()}")
    if nonneg and not bool(np.all(arr >= 0.0)):
        raise JointInputError(name, f"values must be >= 0, got {arr.tolist()}")
    if nonzero and not bool(np.all(arr != 0.0)):
        raise JointInputError(name, f"values must be non-zero, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class JointInputSettings:
    """How the joints of a ros2_control robot map to the cables, and the measurement bounds.

    Arrays are (m,), cable order; units: m/rad (``length_scale``), m (``length_offset``,
    ``calibration_error``), counts per revolution of the joint (``counts_per_revolution``, 0 =
    positions not quantised), m/s (``velocity_error``), s (time constants).  Build with
    :meth:`create`, which checks everything and broadcasts single values."""

    joints: tuple[str, ...]
    command_joints: tuple[str, ...]
    length_scale: np.ndarray
    length_offset: np.ndarray
    counts_per_revolution: np.ndarray
    calibration_error: np.ndarray
    velocity_error: np.ndarray
    time_constant: float
    time_constant_range: tuple[float, float] | None
    velocity_source: str
    bounds: bool
    max_duration: float  # s: a longer segment is refused (0 = no limit)
    sample_period: float  # s: the expected JointState period (0 = unknown: losses not counted)
    max_speed: float  # m/s: a command of a larger cable speed is refused (inf = no limit)
    command_order: np.ndarray  # (m,) int: cable i's command is commands[command_order[i]]
    quantum: np.ndarray  # (m,) m: |length_scale| * one encoder count (0 if not quantised)

    @classmethod
    def create(
        cls,
        joints: Sequence[str],
        time_constant: float,
        *,
        command_joints: Sequence[str] = (),
        length_scale: Sequence[float] | float = 1.0,
        length_offset: Sequence[float] | float = 0.0,
        counts_per_revolution: Sequence[float] | float = 0.0,
        calibration_error: Sequence[float] | float = 0.0,
        velocity_error: Sequence[float] | float = 0.0,
        time_constant_range: tuple[float, float] | None = None,
        velocity_source: str = "auto",
        bounds: bool = True,
        max_duration: float | None = None,
        sample_period: float = 0.0,
        max_speed: float = math.inf,
    ) -> JointInputSettings:
        """Checked settings (raises :class:`JointInputError` naming the setting).
        ``command_joints`` empty = ``joints`` (the controller's joint order).  ``max_duration``
        None = ``1.5 * sample_period`` (no limit if ``sample_period`` is 0); 0 = no limit."""
        joints = tuple(str(j) for j in joints)
        n = len(joints)
        if n == 0:
            raise JointInputError("joints", "give the winch joint names in cable order")
        if len(set(joints)) != n or any(not j for j in joints):
            raise JointInputError("joints", f"names must be distinct and non-empty, got {list(joints)}")
        cmd = tuple(str(j) for j in command_joints) or joints
        if len(set(cmd)) != len(cmd):
            raise JointInputError("command_joints", f"names must be distinct, got {list(cmd)}")
        missing = [j for j in joints if j not in cmd]
        if missing:
            raise JointInputError("command_joints", f"no command for joint(s) {', '.join(missing)} "
                                  f"(the velocity controller's joints: {', '.join(cmd)})")
        order = np.array([cmd.index(j) for j in joints], dtype=np.intp)
        order.setflags(write=False)
        t_a = float(time_constant)
        if not (math.isfinite(t_a) and t_a > 0.0):
            raise JointInputError("actuator_time_constant", f"{t_a} s must be finite and > 0")
        rng = None
        if time_constant_range is not None:
            lo, hi = (float(v) for v in time_constant_range)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= t_a <= hi):
                raise JointInputError("time_constant_min/max", f"[{lo}, {hi}] s must be finite, > 0 and contain "
                                      f"actuator_time_constant {t_a} s")
            rng = None if lo == hi == t_a else (lo, hi)
        if not (math.isfinite(sample_period) and sample_period >= 0.0):
            raise JointInputError("sample_period", f"{sample_period} s must be finite and >= 0")
        if max_duration is None:
            max_duration = 1.5 * sample_period
        if not (math.isfinite(max_duration) and max_duration >= 0.0):
            raise JointInputError("max_segment_duration", f"{max_duration} s must be finite and >= 0")
        if not (max_speed > 0.0):  # inf allowed (no limit); NaN refused
            raise JointInputError("max_cable_speed", f"{max_speed} m/s must be > 0")
        if velocity_source not in VELOCITY_SOURCES:
            raise JointInputError("velocity_source", f"{velocity_source!r} is not one of {', '.join(VELOCITY_SOURCES)}")
        scale = _per_joint("length_scale", length_scale, n, nonzero=True)
        cpr = _per_joint("counts_per_revolution", counts_per_revolution, n, nonneg=True)
        with np.errstate(divide="ignore"):
            quantum = np.where(cpr > 0.0, np.abs(scale) * (2.0 * math.pi) / np.where(cpr > 0.0, cpr, 1.0), 0.0)
        quantum = quantum * (1.0 + _MARGIN)
        quantum.setflags(write=False)
        return cls(
            joints=joints, command_joints=cmd, length_scale=scale,
            length_offset=_per_joint("length_offset", length_offset, n),
            counts_per_revolution=cpr,
            calibration_error=_per_joint("calibration_error", calibration_error, n, nonneg=True),
            velocity_error=_per_joint("velocity_error", velocity_error, n, nonneg=True),
            time_constant=t_a, time_constant_range=rng, velocity_source=velocity_source, bounds=bool(bounds),
            max_duration=float(max_duration), sample_period=float(sample_period), max_speed=float(max_speed),
            command_order=order, quantum=quantum,
        )

    @property
    def n_cables(self) -> int:
        """Number of cables (mapped joints)."""
        return len(self.joints)

    @property
    def time_constant_min(self) -> float:
        """Smallest true time constant, s."""
        return self.time_constant if self.time_constant_range is None else self.time_constant_range[0]

    @property
    def time_constant_max(self) -> float:
        """Largest true time constant, s."""
        return self.time_constant if self.time_constant_range is None else self.time_constant_range[1]


class _Sample(NamedTuple):
    seq: int
    stamp_ns: int
    length: np.ndarray  # m
    length_error: np.ndarray  # m
    velocity: np.ndarray | None  # m/s (None: not known)
    velocity_error: np.ndarray | None  # m/s
    measured_velocity: bool  # the velocity came from the JointState (not estimated)


class _Pending(NamedTuple):
    """A segment waiting for its end sample (emitted only if its start velocity is known)."""

    start: _Sample
    commanded: np.ndarray  # m/s, the command in force over it
    command_count: int  # commands accepted before it


@functools.lru_cache(maxsize=256)
def _decay_range(dt: float, t_lo: float, t_hi: float) -> tuple[float, float, float, float]:
    """``psi(dt)`` and ``exp(-dt/t)`` at the ends of the time-constant range (both monotone in
    t), each pair in increasing order: psi = dt - t (1 - exp(-dt/t))."""
    p = [dt - t * (-math.expm1(-dt / t)) for t in (t_lo, t_hi)]
    e = [math.exp(-dt / t) for t in (t_lo, t_hi)]
    return min(p), max(p), min(e), max(e)


def _g(dt: float, t: float) -> float:
    """``1 / (t expm1(dt/t))``: the factor of the velocity estimate (1/s), increasing in t."""
    return 1.0 / (t * math.expm1(dt / t))


class JointStateConverter:
    """JointState samples and velocity commands -> WinchSegments, in reception order.

    Feed every command with :meth:`command` and every JointState with :meth:`joint_state` in
    the order they were received; each sample returns the segment it completed (if any) and
    the faults.  Sequence numbers are sample indices (0 = the first sample), so a refused
    sample leaves a gap in the sequence."""

    def __init__(self, settings: JointInputSettings) -> None:
        self.settings = settings
        self._command: np.ndarray | None = None  # m/s in cable order; None = no valid command
        self._commands = 0  # commands accepted
        self._origin_ns: int | None = None
        self._last_ns: int | None = None
        self._next_index = 0
        self._pending: _Pending | None = None
        self._maps: dict[tuple[str, ...], np.ndarray | str] = {}  # names -> indices or why not
        self._lost = 0  # JointState samples lost (estimated from the stamps)

    # -- state ----------------------------------------------------------------------------
    @property
    def origin_ns(self) -> int | None:
        """Stamp (ns) of sample 0, i.e. segment time 0 (None before the first sample)."""
        return self._origin_ns

    @property
    def samples(self) -> int:
        """Samples that took a sequence number so far."""
        return self._next_index

    @property
    def samples_lost(self) -> int:
        """JointState samples lost so far, estimated from the gaps between stamps longer than
        ``max_duration``: ``round(dt / sample_period) - 1`` (at least 1) each."""
        return self._lost

    @property
    def has_command(self) -> bool:
        """Whether a valid command is in force."""
        return self._command is not None

    # -- input ----------------------------------------------------------------------------
    def command(self, data: Sequence[float]) -> Fault | None:
        """A Float64MultiArray's ``data`` (rad/s, the controller's joint order), received now:
        in force from the next sample on.  Returns the fault if refused (None if accepted)."""
        st = self.settings
        try:
            values = np.asarray(data, dtype=np.float64).ravel()
        except (TypeError, ValueError, OverflowError) as err:
            return Fault(COMMAND, -1, f"command refused: not an array of numbers ({err}); the previous command "
                         "stays in force")
        if values.size != len(st.command_joints):
            return Fault(COMMAND, -1, f"command of {values.size} values refused: the velocity controller has "
                         f"{len(st.command_joints)} joints ({', '.join(st.command_joints)}); the previous "
                         "command stays in force")
        mine = values[st.command_order]
        with np.errstate(over="ignore", invalid="ignore"):
            speed = st.length_scale * mine
        if not bool(np.all(np.isfinite(mine))):
            bad = [st.joints[i] for i in np.flatnonzero(~np.isfinite(mine))]
            self._command = None
            return Fault(COMMAND, -1, f"command not finite for joint(s) {', '.join(bad)}: no valid command "
                         "in force until the next one (segments skipped)")
        too_fast = ~(np.abs(speed) <= st.max_speed)  # also an overflow to inf
        if bool(too_fast.any()):
            i = int(np.flatnonzero(too_fast)[0])
            self._command = None
            return Fault(COMMAND, -1, f"command refused for joint(s) "
                         f"{', '.join(st.joints[j] for j in np.flatnonzero(too_fast))}: {st.joints[i]} "
                         f"{float(mine[i]):.6g} rad/s is a cable speed of {float(abs(speed[i])):.6g} m/s, above "
                         f"max_cable_speed {st.max_speed:g} m/s; no valid command in force until the next one "
                         "(segments skipped)")
        self._command = speed
        self._commands += 1
        return None

    def joint_state(self, stamp_ns: int, names: Sequence[str], position: Sequence[float],
                    velocity: Sequence[float] = ()) -> Output:
        """One JointState (header stamp in ns, ``name``, ``position`` rad, ``velocity`` rad/s or
        empty), received now."""
        faults: list[Fault] = []
        if self._last_ns is not None and stamp_ns <= self._last_ns:
            what = "repeats" if stamp_ns == self._last_ns else f"is {(self._last_ns - stamp_ns) * 1e-9:.9g} s before"
            hint = " (are the JointStates stamped?)" if stamp_ns == 0 else ""
            return Output(None, (Fault(STAMP, -1, f"sample stamped {stamp_ns * 1e-9:.9f} s {what} the previous "
                                       f"one: ignored{hint}"),))
        index = self._next_index
        self._next_index += 1
        prev_ns, self._last_ns = self._last_ns, stamp_ns
        if self._origin_ns is None:
            self._origin_ns = stamp_ns
        lost = self._losses(stamp_ns - (prev_ns if prev_ns is not None else stamp_ns))
        self._lost += lost
        sample, why = self._read(index, stamp_ns, names, position, velocity)
        if sample is None:
            faults.append(Fault(SAMPLE, index, f"sample {index} refused: {why}"))
            if self._pending is not None:
                faults[-1] = faults[-1]._replace(message=faults[-1].message
                                                 + f" (segments {self._pending.start.seq}..{index} skipped)")
            self._pending = None
            return Output(None, tuple(faults))
        seg = None
        pending = self._pending  # sample index - 1 with the command of its segment, or None
        if lost:
            if pending is not None:  # no velocity estimate across the loss either
                faults.append(Fault(DURATION, pending.start.seq, f"segment {pending.start.seq} refused: "
                                    f"{(sample.stamp_ns - pending.start.stamp_ns) * 1e-9:.6g} s between samples "
                                    f"{pending.start.seq} and {index}, more than max_segment_duration "
                                    f"{self.settings.max_duration:g} s ({self._lost_text(lost)}: a command may "
                                    "have been applied in between; the winch model holds one per segment)"))
            else:
                faults.append(Fault(DURATION, index, f"{self._lost_text(lost)} before sample {index}"))
            pending = None
        if pending is not None and pending.start.velocity is not None:
            seg, why = self._complete(pending, sample)
            if seg is None:
                faults.append(Fault(INCONSISTENT, pending.start.seq, why))
        if sample.velocity is None:
            sample = self._estimate(sample, pending)
        self._pending = None
        count = -1 if seg is None or pending is None else pending.command_count
        if self._command is None:
            faults.append(Fault(NO_COMMAND, index, f"segment {index} skipped: no valid velocity command in force"))
            return Output(seg, tuple(faults), count)
        self._pending = _Pending(sample, self._command, self._commands)
        if sample.velocity is None:
            faults.append(Fault(NO_VELOCITY, index, f"segment {index} skipped: sample {index} has no velocity "
                                "and none can be estimated (no previous sample with a command)"))
        return Output(seg, tuple(faults), count)

    # -- steps ----------------------------------------------------------------------------
    def _losses(self, dt_ns: int) -> int:
        """Samples lost in a gap of ``dt_ns`` between two stamps (0 if not over max_duration)."""
        st = self.settings
        if not st.max_duration or dt_ns * 1e-9 <= st.max_duration:
            return 0
        if not st.sample_period:
            return 1
        return max(1, round(dt_ns * 1e-9 / st.sample_period) - 1)

    def _lost_text(self, lost: int) -> str:
        st = self.settings
        if not st.sample_period:
            return "samples lost"
        return f"about {lost} sample(s) of {st.sample_period:g} s lost"

    def _mapping(self, names: Sequence[str]) -> np.ndarray | str:
        key = tuple(names)
        got = self._maps.get(key)
        if got is None:
            where = {n: i for i, n in enumerate(key)}
            missing = [j for j in self.settings.joints if j not in where]
            if len(where) != len(key):
                got = "joint names repeat"
            elif missing:
                got = f"joint(s) {', '.join(missing)} missing"
            else:
                got = np.array([where[j] for j in self.settings.joints], dtype=np.intp)
            if len(self._maps) < 64:
                self._maps[key] = got
        return got

    def _read(self, index: int, stamp_ns: int, names: Sequence[str], position: Sequence[float],
              velocity: Sequence[float]) -> tuple[_Sample | None, str]:
        st = self.settings
        idx = self._mapping(names)
        if isinstance(idx, str):
            return None, idx
        if len(position) != len(names):
            return None, f"{len(position)} positions for {len(names)} names"
        if len(velocity) not in (0, len(names)):
            return None, f"{len(velocity)} velocities for {len(names)} names"
        pos = np.asarray(position, dtype=np.float64)[idx]
        bad = ~np.isfinite(pos)
        if bool(bad.any()):
            return None, f"position of {', '.join(st.joints[i] for i in np.flatnonzero(bad))} not finite"
        with np.errstate(over="ignore", invalid="ignore"):
            scaled = st.length_scale * pos
            length = st.length_offset + scaled
        bad = ~np.isfinite(length)
        if bool(bad.any()):
            names = ", ".join(st.joints[i] for i in np.flatnonzero(bad))
            return None, f"position of {names} out of range (the length overflows)"
        if not st.bounds:
            length_error = np.zeros(st.n_cables)
        else:
            margin = _MARGIN * (np.abs(st.length_offset) + np.abs(scaled) + st.quantum)
            length_error = (st.quantum + st.calibration_error + margin) * (1.0 + _MARGIN)
        vel = vel_err = None
        if len(velocity) and st.velocity_source != "estimate":
            w = np.asarray(velocity, dtype=np.float64)[idx]
            bad = ~np.isfinite(w)
            if bool(bad.any()):
                return None, f"velocity of {', '.join(st.joints[i] for i in np.flatnonzero(bad))} not finite"
            with np.errstate(over="ignore", invalid="ignore"):
                vel = st.length_scale * w
            bad = ~np.isfinite(vel)
            if bool(bad.any()):
                return None, f"velocity of {', '.join(st.joints[i] for i in np.flatnonzero(bad))} out of range"
            vel_err = (st.velocity_error + _MARGIN * np.abs(vel)) * (1.0 + _MARGIN) if st.bounds else \
                np.zeros(st.n_cables)
        elif st.velocity_source == "joint_states":
            return None, "no velocity (velocity_source joint_states)"
        return _Sample(index, stamp_ns, length, length_error, vel, vel_err, vel is not None), ""

    def _estimate(self, sample: _Sample, pending: _Pending | None) -> _Sample:
        """V at ``sample`` from the lengths of the previous sample and ``sample`` and the
        command of the segment between them (exact under the model: module docstring)."""
        if pending is None or pending.start.seq != sample.seq - 1:
            return sample
        st, prev = self.settings, pending.start
        dt = (sample.stamp_ns - prev.stamp_ns) / 1e9
        vc = pending.commanded
        x = sample.length - prev.length - vc * dt
        ex = prev.length_error + sample.length_error
        g_lo, g_hi = _g(dt, st.time_constant_min), _g(dt, st.time_constant_max)
        corners = np.stack([(x - ex) * g_lo, (x - ex) * g_hi, (x + ex) * g_lo, (x + ex) * g_hi])
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        mid = 0.5 * (lo + hi)
        rad = 0.5 * (hi - lo)
        vel = vc + mid
        if not st.bounds:
            return sample._replace(velocity=vel, velocity_error=np.zeros(st.n_cables))
        # 1e-9 relative: g and the products evaluated in floats
        err = (rad + 1e-9 * (np.abs(vc) + np.abs(mid) + np.abs(rad))) * (1.0 + _MARGIN)
        return sample._replace(velocity=vel, velocity_error=err)

    def _complete(self, pending: _Pending, end: _Sample) -> tuple[WinchSegment | None, str]:
        """The segment from ``pending``'s sample to ``end`` (None and why, if ``end``
        contradicts its bounded model)."""
        st, s = self.settings, pending.start
        assert self._origin_ns is not None and s.velocity is not None and s.velocity_error is not None
        dt = (end.stamp_ns - s.stamp_ns) / 1e9  # correctly rounded (ns < 2**53)
        if st.bounds:
            why = self._inconsistency(s, pending.commanded, dt, end)
            if why:
                return None, why
        b = st.bounds
        seg = WinchSegment(sequence=s.seq, start=(s.stamp_ns - self._origin_ns) / 1e9, duration=dt,
                           time_constant=st.time_constant, length=s.length, velocity=s.velocity,
                           commanded=pending.commanded, length_error=s.length_error if b else None,
                           velocity_error=s.velocity_error if b else None,
                           time_constant_range=st.time_constant_range if b else None)
        return seg, ""

    def _inconsistency(self, s: _Sample, vc: np.ndarray, dt: float, end: _Sample) -> str:
        """'' when the end sample's measured state intersects what segment ``s`` allows at
        ``dt`` for every history within its bounds, else why not (a float check with a small
        relative slack)."""
        st = self.settings
        assert s.velocity is not None and s.velocity_error is not None
        v_lo, v_hi = s.velocity - s.velocity_error, s.velocity + s.velocity_error
        p_lo, p_hi, e_lo, e_hi = _decay_range(dt, st.time_constant_min, st.time_constant_max)
        # rho(dt) - rho0 = V0 (dt - psi) + Vc psi with dt - psi >= 0: smallest at the smallest V0,
        # then at an end of the psi range (linear); V(dt) = Vc + (V0 - Vc) E likewise with E > 0
        a, b = vc - v_lo, vc - v_hi
        rho_lo = v_lo * dt + np.minimum(a * p_lo, a * p_hi)
        rho_hi = v_hi * dt + np.maximum(b * p_lo, b * p_hi)
        end_lo = vc - np.maximum(a * e_lo, a * e_hi)
        end_hi = vc - np.minimum(b * e_lo, b * e_hi)
        slack = _CHECK_SLACK * (np.abs(s.length) + np.abs(s.velocity) * dt + np.abs(vc) * dt) + 1e-15
        lo = s.length - s.length_error + rho_lo - slack
        hi = s.length + s.length_error + rho_hi + slack
        off = np.maximum(lo - (end.length + end.length_error), (end.length - end.length_error) - hi)
        if bool(np.any(off > 0.0)):
            i = int(np.argmax(off))
            return (f"segment {s.seq} refused: the length of {st.joints[i]} at sample {end.seq} is "
                    f"{off[i]:.3g} m outside what the model allows from sample {s.seq} within the bounds "
                    "(length/velocity errors or time-constant range too small, or the command attributed "
                    "to the wrong segment)")
        if end.measured_velocity and end.velocity is not None and end.velocity_error is not None:
            vslack = _CHECK_SLACK * (np.abs(s.velocity) + np.abs(vc)) + 1e-15
            off = np.maximum(end_lo - vslack - (end.velocity + end.velocity_error),
                             (end.velocity - end.velocity_error) - end_hi - vslack)
            if bool(np.any(off > 0.0)):
                i = int(np.argmax(off))
                return (f"segment {s.seq} refused: the velocity of {st.joints[i]} at sample {end.seq} is "
                        f"{off[i]:.3g} m/s outside what the model allows from sample {s.seq} within the "
                        "bounds (velocity error or time-constant range too small, or the command attributed "
                        "to the wrong segment)")
        return ""


class Encoded(NamedTuple):
    """What a ros2_control robot with these joints would publish for one winch state."""

    position: np.ndarray  # rad, the settings' joint order; quantised to whole encoder counts
    velocity: np.ndarray  # rad/s
    command: np.ndarray  # rad/s, the velocity controller's joint order (command_joints)


def encode(settings: JointInputSettings, length: np.ndarray, velocity: np.ndarray,
           commanded: np.ndarray) -> Encoded:
    """The joint positions, velocities and commands of cable lengths (m), velocities and
    commanded velocities (m/s), cable order (what ``winch_sim`` publishes with ``output
    standard``).  Positions are ``floor`` of the encoder count (a counter truncates) times one
    count, ``2 pi / counts_per_revolution`` rad (not quantised where it is 0)."""
    st = settings
    theta = (np.asarray(length, dtype=np.float64) - st.length_offset) / st.length_scale
    cpr = st.counts_per_revolution
    quantised = cpr > 0.0
    if bool(quantised.any()):
        per_count = (2.0 * math.pi) / np.where(quantised, cpr, 1.0)
        theta = np.where(quantised, np.floor(theta / per_count) * per_count, theta)
    command = np.empty(len(st.command_joints))
    command[:] = 0.0
    command[st.command_order] = np.asarray(commanded, dtype=np.float64) / st.length_scale
    return Encoded(theta, np.asarray(velocity, dtype=np.float64) / st.length_scale, command)
