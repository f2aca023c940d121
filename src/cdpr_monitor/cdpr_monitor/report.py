"""Text reports of configuration changes: the paper's table and one line per change.

One formatter for the three places that print them (``cdpr-monitor track``, ``analyze``
and ``bringup``); each caller maps its own records (tracker events, recorded messages)
to labels first.  Times in s; configurations as labels of one-based cable numbers
("345678").
"""

from __future__ import annotations

from collections.abc import Sequence

from .interval import format_enclosure

__all__ = ["change_line", "configuration_table"]


def configuration_table(initial: str | None, changes: Sequence[tuple[float, str | None]], per_row: int = 4) -> str:
    """The paper's table: rows ``Time(s)`` and ``Configuration``, ``per_row`` columns.

    ``initial`` is the configuration at time 0 (None: unknown, no column); each change is
    ``(t_lower, configuration after)`` with None or "" for an unknown successor ("?").
    The times are the lower ends of the certified event enclosures, 7 decimals as in the
    paper's table.
    """
    if per_row < 1:
        raise ValueError(f"per_row must be at least 1, got {per_row}")
    cols: list[tuple[str, str]] = []
    if initial is not None:
        cols.append(("0", initial))
    # a change at t = 0 has the lower end -5e-324 (outward rounding of 0): "0.0000000", not "-0.0000000"
    cols += [(f"{t:.7f}".replace("-0.0000000", "0.0000000"), after or "?") for t, after in changes]
    if not cols:
        return "(no configuration known)"
    lines = []
    for i in range(0, len(cols), per_row):
        chunk = cols[i : i + per_row]
        w = max(max(len(a), len(b)) for a, b in chunk) + 2
        lines.append("Time(s)        " + "".join(a.ljust(w) for a, _ in chunk).rstrip())
        lines.append("Configuration  " + "".join(b.ljust(w) for _, b in chunk).rstrip())
    return "\n".join(lines)


def change_line(
    t_lower: float,
    t_upper: float,
    before: str,
    after: str | None,
    cause: str,
    cable: int | None,
    certified: bool,
    reason: str,
    became_taut: Sequence[int] = (),
    became_slack: Sequence[int] = (),
) -> str:
    """One configuration change: its event-time enclosure printed outward (s), the
    configurations before and after, the cables that became taut and slack (one-based, the
    message's ``cables_taut`` / ``cables_slack``), the cause (a ``ConfigurationChange`` cause
    name such as ``CABLE_BECAME_TAUT``) with its one-based cable (None: unknown) and whether it
    is certified (else the reason)."""
    flag = "certified" if certified else f"NOT certified: {reason}"
    what = cause.lower().replace("_", " ")
    moved = [f"cable {c} became taut" for c in became_taut] + [f"cable {c} became slack" for c in became_slack]
    return (f"  {format_enclosure(t_lower, t_upper)} s  {before} -> {after or '?'}  "
            + (f"({', '.join(moved)}; " if moved else "(")
            + f"cause: {what}, cable {cable if cable else '?'})  {flag}")
