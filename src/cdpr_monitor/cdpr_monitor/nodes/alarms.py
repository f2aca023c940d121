"""The certifier's slack alarms (``slack_alarm``, cdpr_msgs/SlackAlarm): which alarm a
configuration change, a segment's verdict or a fault raises, with what severity and text
(docs/nodes.md, "Alarms"); FORECAST alarms are :mod:`.forecast_alarms`'."""

from __future__ import annotations

from collections.abc import Callable

from cdpr_msgs.msg import SlackAlarm

from ..certify import Status
from ..interval import format_time
from ..records import change_of_event
from ..tracker import Cause, SegmentReport
from ..tracker import ConfigurationChange as Change
from .messages import label, one_based, stamp
from .topics import FRAME


class SlackAlarms:
    """Raises the certifier's alarms through ``publish`` (one SlackAlarm each); keeps the last
    status and taut set they are raised against (worker thread, but :meth:`raise_alarm` from any)."""

    def __init__(self, publish: Callable[[SlackAlarm], None], n_cables: int = 0) -> None:
        self.publish = publish
        self.n_cables = n_cables
        self.last_status: int | None = None
        self.last_taut: tuple[int, ...] | None = None

    def start(self, n_cables: int, taut: tuple[int, ...] | None) -> None:
        """A fresh start (configure, or a new run): no status yet, the declared taut set."""
        self.n_cables = n_cables
        self.last_status = None
        self.last_taut = taut

    def raise_alarm(self, kind: int, severity: int, t: float, cables: list[int], message: str,
                    change: tuple[float, float, bool] | None = None) -> None:
        """Publish a SlackAlarm at simulated time ``t`` (s); ``change``: the (t_lower, t_upper,
        certified) of the configuration change it is raised for (else t, t, False)."""
        msg = SlackAlarm()
        msg.header.stamp = stamp(t)
        msg.header.frame_id = FRAME
        msg.t = float(t)
        msg.t_lower, msg.t_upper, msg.certified = change if change is not None else (float(t), float(t), False)
        msg.cables = cables
        msg.kind = kind
        msg.severity = severity
        msg.message = message
        self.publish(msg)

    def change(self, ev: Change) -> None:
        """The alarms of a configuration change: QUASI_STATIC_LOST (ERROR) at a QUASI_STATIC_END,
        then the per-cable ones (:meth:`cable_alarms`)."""
        if ev.cause == Cause.QUASI_STATIC_END:
            self.raise_alarm(SlackAlarm.QUASI_STATIC_LOST, SlackAlarm.ERROR, ev.t_lower, one_based(ev.before),
                             f"the platform leaves the quasi-static regime in [{format_time(ev.t_lower)}, "
                             f"{format_time(ev.t_upper)}] s: {ev.reason}", (ev.t_lower, ev.t_upper, ev.certified))
        self.cable_alarms(ev)

    def cable_alarms(self, ev: Change) -> None:
        """One CABLE_BECAME_SLACK alarm per cable that left the taut set at the change ``ev`` (WARN;
        ERROR when fewer than 6 stay taut or no quasi-static configuration follows) and one
        CABLE_BECAME_TAUT (INFO) per cable that joined it, each with the change's enclosure and
        certified flag (the cables of :func:`cdpr_monitor.records.change_of_event`)."""
        f = change_of_event(ev, self.n_cables)
        when = (f.t_lower, f.t_upper, f.certified)
        span = (f"in [{format_time(f.t_lower)}, {format_time(f.t_upper)}] s "
                f"({'certified' if f.certified else 'NOT certified'})")
        change = f"{f.before} -> {f.after or '?'}, cause {ev.cause.name} of cable {f.cable or '?'}"
        stay = len(f.taut_after) if f.after else len(f.taut_before) - len(f.became_slack)
        for c in f.became_slack:
            severity = SlackAlarm.ERROR if stay < 6 or ev.cause == Cause.QUASI_STATIC_END else SlackAlarm.WARN
            left = (f"{stay} cables stay taut" if f.after else
                    "no quasi-static configuration follows" if ev.cause == Cause.QUASI_STATIC_END
                    else "successor not established")
            self.raise_alarm(SlackAlarm.CABLE_BECAME_SLACK, severity, f.t_lower, [c],
                             f"cable {c} became slack {span}: {change}; {left}", when)
        for c in f.became_taut:
            self.raise_alarm(SlackAlarm.CABLE_BECAME_TAUT, SlackAlarm.INFO, f.t_lower, [c],
                             f"cable {c} became taut {span}: {change}", when)

    def segment(self, rep: SegmentReport) -> None:
        """The alarms of a segment's verdict: CONTROL_LOST when it ends with fewer than 6 taut
        cables after one with 6 or more (or none), then the change of status (:meth:`status`)."""
        n_taut = len(rep.taut) if rep.taut is not None else None
        before = len(self.last_taut) if self.last_taut is not None else None
        if n_taut is not None and n_taut < 6 and (before is None or before >= 6):
            self.raise_alarm(SlackAlarm.CONTROL_LOST, SlackAlarm.ERROR, rep.t_end, one_based(rep.taut),
                             f"only {n_taut} cables taut (configuration {label(rep.taut, self.n_cables)}): "
                             "the pose is not fully controlled")
        self.last_taut = rep.taut
        self.status(rep.status, rep)

    def status(self, status: int, rep: SegmentReport | None = None) -> None:
        """A segment's status (``rep`` None: GAP states, no alarm): VERDICT_UNCERTAIN on a change
        (WARN UNCERTAIN, ERROR the other uncertified ones, INFO certified again or NEAR_TAUT)."""
        previous, self.last_status = self.last_status, int(status)
        if rep is None or int(status) == previous:
            return
        n = self.n_cables
        if status == Status.FEASIBLE:
            if previous is not None:
                self.raise_alarm(SlackAlarm.VERDICT_UNCERTAIN, SlackAlarm.INFO, rep.t_start, one_based(rep.taut),
                                 f"certified again: configuration {label(rep.taut, n)}")
            return
        if status == Status.NEAR_TAUT:  # a definite certified verdict (at rest): information only
            self.raise_alarm(SlackAlarm.VERDICT_UNCERTAIN, SlackAlarm.INFO, rep.t_start, one_based(rep.taut),
                             f"segment {rep.sequence}: NEAR_TAUT: configuration {label(rep.taut, n)} "
                             f"pose and tensions certified; {rep.reason}")
            return
        severity = SlackAlarm.WARN if status == Status.UNCERTAIN else SlackAlarm.ERROR
        what = "configuration lost" if rep.taut is None else "verdict not certified"
        self.raise_alarm(SlackAlarm.VERDICT_UNCERTAIN, severity, rep.t_start, one_based(rep.taut),
                         f"segment {rep.sequence}: {what}: {Status(status).name}: {rep.reason}")
