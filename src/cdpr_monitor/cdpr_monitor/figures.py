"""Figures of a tracked run, like the paper's Fig. 3 and Fig. 4 (matplotlib, Agg).

Both functions take a :class:`cdpr_monitor.runner.RunResult` produced with
``keep=True`` (the per-segment reports are needed) and write a PNG file (dpi 150).

* :func:`plot_tensions`: the certified tension enclosures of every cable against time
  (midpoint as a line, ``[lo, hi]`` shaded), with a vertical line at each
  configuration change labelled with the new configuration (Fig. 3).
* :func:`plot_cable`: the tension of one cable, its slack time intervals shaded
  (Fig. 4).

Each report's verdict encloses the tensions over the verdict's time interval
``[t_start + s_lo, t_start + s_hi]`` (the last certified stretch of the segment), so
the curves are drawn from those intervals: times in s, tensions in N.  matplotlib is
imported lazily: the rest of the package does not need it.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from .params import configuration_label

if TYPE_CHECKING:
    from .runner import RunResult

DPI = 150


def _new_figure(width: float, height: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def _tension_series(result: RunResult, t_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (k,) and tension bounds lo, hi (k, m) from the reports' verdicts.

    Every verdict contributes its two end times with the same enclosure (it holds over the
    whole interval); NaN rows separate reports that do not join up.
    """
    times: list[float] = []
    lows: list[np.ndarray] = []
    highs: list[np.ndarray] = []
    m = None
    for rep in result.reports:
        v = rep.verdict
        if v is None or v.tensions is None:
            continue
        t0 = rep.t_start + v.s_lo
        if t0 > t_max:
            break
        t1 = min(rep.t_start + v.s_hi, t_max)
        m = len(v.tensions.lo)
        if times and abs(times[-1] - t0) > 1e-12:
            times.append(np.nan)
            lows.append(np.full(m, np.nan))
            highs.append(np.full(m, np.nan))
        times += [t0, t1]
        lows += [v.tensions.lo, v.tensions.lo]
        highs += [v.tensions.hi, v.tensions.hi]
    if m is None:
        raise ValueError("the run has no certified verdicts to plot (run it with keep=True)")
    return np.array(times), np.array(lows), np.array(highs)


def _change_time(ev: Any) -> float:
    return 0.5 * (ev.t_lower + ev.t_upper)


def plot_tensions(
    result: RunResult,
    path: str | os.PathLike[str],
    t_max: float = 0.2,
    robot_label: str | None = None,
) -> None:
    """All cable tensions (N) against time (s) over ``[0, t_max]`` (the paper's Fig. 3).

    Solid lines: midpoints of the certified tension enclosures; shaded bands: the
    enclosures.  Dashed vertical lines: configuration changes (midpoint of the certified
    event enclosure), labelled with the new configuration (one-based cable numbers).
    Raises ``ValueError`` when the run has no kept reports.
    """
    t, lo, hi = _tension_series(result, t_max)
    m = lo.shape[1]
    fig = _new_figure(9.0, 5.0)
    ax = fig.add_subplot(1, 1, 1)
    colors = [f"C{i % 10}" for i in range(m)]
    for i in range(m):
        mid = 0.5 * (lo[:, i] + hi[:, i])
        ax.plot(t, mid, color=colors[i], lw=1.2, label=f"cable {i + 1}")
        ax.fill_between(t, lo[:, i], hi[:, i], color=colors[i], alpha=0.25, lw=0)
    top = float(np.nanmax(hi)) if np.isfinite(hi).any() else 1.0
    if result.initial:
        ax.text(0.0, top * 1.02, configuration_label(result.initial, m), fontsize=8, ha="left", va="bottom")
    last = -np.inf
    side = "right"
    for ev in result.events:
        tc = _change_time(ev)
        if tc > t_max:
            continue
        ax.axvline(tc, color="0.3", ls="--", lw=0.8)
        label = configuration_label(ev.after, m) if ev.after else "lost"
        # changes closer than 2 % of the axis: put the labels on alternate sides of the lines
        side = ("left" if side == "right" else "right") if tc - last < 0.02 * t_max else "right"
        ax.text(tc, top * 1.02, label, fontsize=8, rotation=90, ha=side, va="bottom")
        last = tc
    ax.set_xlim(0.0, t_max)
    ax.set_ylim(min(0.0, float(np.nanmin(lo))), top * 1.15)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("cable tension (N)")
    name = f"{robot_label}: " if robot_label else ""
    ax.set_title(f"{name}cable tensions during the first {t_max:g} s (certified enclosures)")
    ax.legend(loc="center right", fontsize=8, ncol=1, framealpha=0.8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.fspath(path), dpi=DPI)


def _slack_intervals(result: RunResult, cable: int, t_max: float) -> list[tuple[float, float]]:
    """Time intervals in [0, t_max] where ``cable`` is not in the configuration."""
    out: list[tuple[float, float]] = []
    taut = result.initial
    t = 0.0
    for ev in result.events:
        tc = min(_change_time(ev), t_max)
        if taut is None or cable not in taut:
            out.append((t, tc))
        taut, t = (ev.after or None), tc
        if tc >= t_max:
            break
    if t < t_max and (taut is None or cable not in taut):
        out.append((t, t_max))
    return [(a, b) for a, b in out if b > a]


def plot_cable(
    result: RunResult,
    cable: int,
    path: str | os.PathLike[str],
    t_max: float = 0.2,
) -> None:
    """Tension (N) of one cable (ZERO-based index ``cable``) against time (s) over
    ``[0, t_max]``, its slack intervals shaded (the paper's Fig. 4).

    Raises ``ValueError`` for a cable index out of range or a run without kept reports.
    """
    t, lo, hi = _tension_series(result, t_max)
    m = lo.shape[1]
    if not 0 <= int(cable) < m:
        raise ValueError(f"cable index {cable} out of range for {m} cables (zero-based)")
    c = int(cable)
    fig = _new_figure(9.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    mid = 0.5 * (lo[:, c] + hi[:, c])
    ax.plot(t, mid, color="C0", lw=1.4, label=f"cable {c + 1} tension (midpoint)")
    ax.fill_between(t, lo[:, c], hi[:, c], color="C0", alpha=0.3, lw=0, label="certified enclosure")
    for k, (a, b) in enumerate(_slack_intervals(result, c, t_max)):
        ax.axvspan(a, b, color="0.85", zorder=0, label="slack" if k == 0 else None)
    ax.set_xlim(0.0, t_max)
    ax.set_ylim(min(0.0, float(np.nanmin(lo[:, c]))), max(1.0, float(np.nanmax(hi[:, c]))) * 1.1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"tension of cable {c + 1} (N)")
    ax.set_title(f"Tension of cable {c + 1} during the first {t_max:g} s")
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.fspath(path), dpi=DPI)
