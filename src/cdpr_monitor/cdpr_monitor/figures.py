"""Figures of a certified run, like the paper's Fig. 3 and Fig. 4 (matplotlib, Agg, PNG 150 dpi).

One drawing routine, :func:`plot_states`, for both sources of certified segments:

* a recorded bag (``cdpr-monitor analyze --plots DIR``): its ``cable_state`` and
  ``configuration_change`` messages as :class:`cdpr_monitor.records.State` /
  :class:`~cdpr_monitor.records.Change` records;
* a tracked run (``cdpr-monitor track --plots DIR``, :func:`plot_run`): the tracker's reports
  mapped to the same records with the certifier node's field mapping
  (:func:`cdpr_monitor.records.state_of_report`).

Figures written to the output folder:

* ``tensions.png`` (Fig. 3): the certified tension enclosures of every cable against time
  (midpoint as a line, ``[lo, hi]`` shaded) over coloured bands of the taut-cable
  configuration, each configuration change as a dashed line;
* ``cable_<i>.png`` (Fig. 4), one per cable (one-based ``i``): its tension enclosure, its slack
  intervals shaded grey, stretches without a certified configuration orange, the changes at
  which it became taut (dashed) or slack (dotted: ``ConfigurationChange.cables_taut`` /
  ``cables_slack``);
* ``slack_margins.png``: the certified lower bounds of the slack margins ``rho - |AB|`` of the
  slack cables (log scale); for measured inputs (segments with measurement bounds) the largest
  length error as a horizontal line, the scale below which a margin cannot be decided.

The titles name the measurement bounds of the run when there are any.

Each state's bounds are drawn over the time range they are certified for
(``[bounds_t_start, bounds_t_end]``; the whole segment for bags without those fields).  Times
in s, tensions in N, margins in m.  matplotlib is imported lazily: the rest of the package does
not need it.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .records import Change, MeasurementBounds, State, change_of_event, state_of_report
from .timeline import NOT_CERTIFIED, Stretch, timeline
from .verdict import Status

if TYPE_CHECKING:
    from .runner import RunResult

__all__ = ["DPI", "plot_run", "plot_states"]

DPI = 150


def _figure(width: float, height: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _steps(states: Sequence[State], values: Callable[[State], float | None]) -> tuple[np.ndarray, np.ndarray]:
    """Piecewise-constant curve: each state's bound over the time range it holds for; NaN
    separates states that do not join up or have no value."""
    ts: list[float] = []
    ys: list[float] = []
    for s in states:
        v = values(s)
        t0, t1 = (s.bounds_t_start, s.bounds_t_end) if s.bounds_t_end > s.bounds_t_start else (s.t_start, s.t_end)
        if v is None or not math.isfinite(v):
            if ts and not math.isnan(ys[-1]):
                ts.append(s.t_start)
                ys.append(math.nan)
            continue
        if ts and abs(ts[-1] - t0) > 1e-12:
            ts.append(t0)
            ys.append(math.nan)
        ts += [t0, t1]
        ys += [v, v]
    return np.array(ts), np.array(ys)


def _colours(labels: Iterable[str]) -> dict[str, Any]:
    from matplotlib import colormaps

    cmap = colormaps["Pastel1"]
    out: dict[str, Any] = {}
    for lab in labels:
        if lab == NOT_CERTIFIED:
            out[lab] = (1.0, 0.6, 0.2, 1.0)
        elif lab not in out:
            out[lab] = cmap(len([k for k in out if k != NOT_CERTIFIED]) % cmap.N)
    return out


def _bands(ax: Any, stretches: Sequence[Stretch], colours: dict[str, Any]) -> None:
    seen: set[str] = set()
    for s in stretches:
        lab = s.configuration if s.configuration not in seen else None
        seen.add(s.configuration)
        ax.axvspan(s.t0, s.t1, color=colours[s.configuration], alpha=0.45 if s.certified else 0.6, lw=0,
                   label=(f"CC {lab}" if lab and s.certified else lab), zorder=0)


def _feasible_value(k: int, attr: str, taut: bool | None) -> Callable[[State], float | None]:
    """The zero-based cable ``k``'s ``attr`` bound of a FEASIBLE state (None otherwise; with
    ``taut`` given, only while the cable is (not) in the configuration)."""

    def get(s: State) -> float | None:
        arr = getattr(s, attr)
        if s.status != Status.FEASIBLE or k >= arr.size:
            return None
        if taut is not None and (k + 1 in s.taut) != taut:
            return None
        return float(arr[k])

    return get


def plot_states(
    states: Sequence[State],
    changes: Sequence[Change],
    out: str | os.PathLike[str],
    name: str = "",
    t_max: float | None = None,
    bounds: MeasurementBounds | None = None,
) -> list[pathlib.Path]:
    """Write ``tensions.png``, ``cable_<i>.png`` and ``slack_margins.png`` (see the module
    docstring) into the folder ``out`` (created); returns the paths.

    ``name`` goes into the title of Fig. 3; ``t_max`` (s) limits the time span; ``bounds``: the
    run's measurement bounds (:func:`cdpr_monitor.records.stream_bounds`), shown when any
    segment had one.  Raises ``ValueError`` when no state lies in the time span.
    """
    measured = "" if bounds is None or not bounds.bounded else "\nmeasured input: " + bounds.describe()
    import matplotlib

    matplotlib.use("Agg", force=False)
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    states = [s for s in states if t_max is None or s.t_start < t_max]
    changes = [c for c in changes if t_max is None or c.t_lower < t_max]
    if not states:
        raise ValueError("no certified state to plot" + (f" before {t_max:g} s" if t_max is not None else ""))
    stretches = timeline(states, changes)
    from matplotlib import colormaps

    run = _Run(states, changes, stretches, _colours(s.configuration for s in stretches),
               max(s.tension_lo.size for s in states), states[0].t_start, max(s.t_end for s in states),
               colormaps["tab10"], measured)
    paths = [_plot_tensions(run, folder / "tensions.png", name)]
    paths += [_plot_cable(run, k, folder / f"cable_{k + 1}.png") for k in range(run.n)]
    paths.append(_plot_margins(run, folder / "slack_margins.png", bounds))
    return paths


@dataclass(frozen=True)
class _Run:
    """What the figures of :func:`plot_states` share: the states and changes in the time span,
    the configuration stretches and their colours, the number of cables ``n``, the span
    [t0, t1] (s), the cables' line colours (a colormap) and the measurement bounds' title line."""

    states: Sequence[State]
    changes: Sequence[Change]
    stretches: Sequence[Stretch]
    colours: dict[str, Any]
    n: int
    t0: float
    t1: float
    lines: Any
    measured: str


def _plot_tensions(run: _Run, path: pathlib.Path, name: str) -> pathlib.Path:
    """Fig. 3: every cable's certified tension over the configuration bands (``name`` in the title)."""
    fig = _figure(9.0, 5.0)
    ax = fig.add_subplot()
    _bands(ax, run.stretches, run.colours)
    for k in range(run.n):
        t, lo = _steps(run.states, _feasible_value(k, "tension_lo", None))
        _, hi = _steps(run.states, _feasible_value(k, "tension_hi", None))
        if t.size:
            ax.fill_between(t, lo, hi, color=run.lines(k % 10), alpha=0.35, lw=0)
            ax.plot(t, 0.5 * (lo + hi), color=run.lines(k % 10), lw=1.2, label=f"cable {k + 1}")
    for c in run.changes:
        ax.axvline(c.t_lower, color="k", ls="--", lw=0.7)
    ax.set_xlim(run.t0, run.t1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("certified tension (N)")
    ax.set_title("Cable tensions and taut-cable configuration" + (f" ({name})" if name else "") + run.measured,
                 fontsize=10 if run.measured else None)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.savefig(path, dpi=DPI)
    return path


def _plot_cable(run: _Run, k: int, path: pathlib.Path) -> pathlib.Path:
    """Fig. 4 of the zero-based cable ``k``: its tension enclosure, its slack intervals shaded,
    the changes at which it became taut or slack."""
    fig = _figure(7.0, 3.5)
    ax = fig.add_subplot()
    first = True
    for s in run.stretches:
        if not s.certified:
            ax.axvspan(s.t0, s.t1, color=run.colours[NOT_CERTIFIED], alpha=0.5, lw=0, zorder=0)
        elif k + 1 not in s.taut:
            ax.axvspan(s.t0, s.t1, color="0.8", lw=0, zorder=0, label="slack" if first else None)
            first = False
    t, lo = _steps(run.states, _feasible_value(k, "tension_lo", None))
    _, hi = _steps(run.states, _feasible_value(k, "tension_hi", None))
    if t.size:
        ax.fill_between(t, lo, hi, color=run.lines(k % 10), alpha=0.4, lw=0, label="enclosure [lo, hi]")
        ax.plot(t, lo, color=run.lines(k % 10), lw=1.0)
    shown: set[str] = set()
    for c in run.changes:  # the message's words: cables_taut / cables_slack of each change
        what = "became taut" if k + 1 in c.became_taut else "became slack" if k + 1 in c.became_slack else ""
        if what:
            ax.axvline(c.t_lower, color="k", ls="--" if what == "became taut" else ":", lw=0.8,
                       label=f"cable {k + 1} {what}" if what not in shown else None)
            shown.add(what)
    ax.set_xlim(run.t0, run.t1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"tension of cable {k + 1} (N)")
    ax.set_title(f"Cable {k + 1}: certified tension, slack intervals shaded")
    ax.legend(loc="best", fontsize=8)
    fig.savefig(path, dpi=DPI)
    return path


def _plot_margins(run: _Run, path: pathlib.Path, bounds: MeasurementBounds | None) -> pathlib.Path:
    """The slack cables' certified margin lower bounds (log scale), with the length error of
    measured inputs (``bounds``) as a line."""
    fig = _figure(9.0, 4.5)
    ax = fig.add_subplot()
    drawn = False
    for k in range(run.n):
        t, lo = _steps(run.states, _feasible_value(k, "margin_lo", False))
        if t.size and np.any(lo > 0):
            ax.plot(t, np.where(lo > 0, lo, np.nan), color=run.lines(k % 10), lw=1.2, label=f"cable {k + 1}")
            drawn = True
    for c in run.changes:
        ax.axvline(c.t_lower, color="k", ls="--", lw=0.7)
    if run.measured and bounds is not None and bounds.length_error > 0:
        ax.axhline(bounds.length_error, color="r", ls=":", lw=1.0,
                   label=f"length error {bounds.length_error:.3g} m")
        drawn = True
    if drawn:
        ax.set_yscale("log")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_xlim(run.t0, run.t1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("certified slack margin lower bound (m)")
    ax.set_title("Slack margins rho - |AB| of the slack cables" + run.measured, fontsize=10 if run.measured else None)
    fig.savefig(path, dpi=DPI)
    return path


def plot_run(
    result: RunResult,
    out: str | os.PathLike[str],
    n_cables: int,
    name: str = "",
    t_max: float | None = None,
    bounds: MeasurementBounds | None = None,
) -> list[pathlib.Path]:
    """The figures of a tracked run (:func:`cdpr_monitor.runner.run_case` with ``keep=True``:
    the per-segment reports are needed) of a robot with ``n_cables`` cables; see
    :func:`plot_states`.  Raises ``ValueError`` for a run without kept reports."""
    if not result.reports:
        raise ValueError("the run has no kept reports to plot (run it with keep=True)")
    states = [state_of_report(rep, n_cables) for rep in result.reports]
    changes = [change_of_event(ev, n_cables) for ev in result.events]
    return plot_states(states, changes, out, name, t_max, bounds)
