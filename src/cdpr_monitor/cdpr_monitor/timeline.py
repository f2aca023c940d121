"""The configuration against time of a run's CableState and ConfigurationChange records (ROS-free).

:func:`timeline` splits every CableState's time range at the changes inside it; what is not
certified FEASIBLE is "not certified" (:data:`NOT_CERTIFIED`), a NEAR_TAUT state its
configuration marked near taut.  Used by the bag analysis (time in each configuration) and the
figures (the configuration bands).  Times in s, cables one-based.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from .records import Change, State
from .verdict import Status

__all__ = ["NOT_CERTIFIED", "Stretch", "timeline"]

NOT_CERTIFIED = "not certified"


@dataclasses.dataclass(frozen=True)
class Stretch:
    """A time range [t0, t1] (s) with one configuration (``certified``) or not certified."""

    t0: float
    t1: float
    configuration: str
    taut: tuple[int, ...]
    certified: bool
    status: str


def timeline(states: Sequence[State], changes: Sequence[Change]) -> list[Stretch]:
    """The configuration against time: every CableState's range, split at the events inside it
    (at their ``t_lower``); ranges of non-FEASIBLE states are "not certified"."""
    out: list[Stretch] = []

    def add(s: Stretch) -> None:
        if s.t1 < s.t0:
            return
        if out:
            last = out[-1]
            same = (last.configuration, last.certified, last.status) == (s.configuration, s.certified, s.status)
            if same and abs(last.t1 - s.t0) <= 1e-12:
                out[-1] = dataclasses.replace(last, t1=s.t1)
                return
        out.append(s)

    ci = 0
    for st in states:
        if st.status == Status.NEAR_TAUT and st.configuration:
            # the configuration's pose and tensions are certified, the near-taut cables
            # only to within the tolerance: counted apart from the certified time
            near = ",".join(str(c) for c in st.near_taut)
            add(Stretch(st.t_start, st.t_end, f"{st.configuration} (near taut: {near})", st.taut, False,
                        st.status_name))
            while ci < len(changes) and changes[ci].t_lower < st.t_end:
                ci += 1
            continue
        if st.status != Status.FEASIBLE:
            add(Stretch(st.t_start, st.t_end, NOT_CERTIFIED, (), False, st.status_name))
            while ci < len(changes) and changes[ci].t_lower < st.t_end:
                ci += 1
            continue
        t = st.t_start
        while ci < len(changes) and changes[ci].t_lower < st.t_end:
            c = changes[ci]
            ci += 1
            if c.t_lower < st.t_start:
                continue
            add(Stretch(t, c.t_lower, c.before, c.taut_before, True, "FEASIBLE"))
            t = c.t_lower
        add(Stretch(t, st.t_end, st.configuration, st.taut, True, "FEASIBLE"))
    return out
