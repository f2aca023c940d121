"""The certifier's publications of what it concluded on each segment (its worker thread): a
stream decision applied (:func:`cdpr_monitor.stream.apply`: a withdrawal, GAP states, the
tracker's report) turned into messages, in that order: ``withdrawal`` (cdpr_msgs/Withdrawal and a
DATA_FAULT ERROR alarm), GAP ``cable_state`` messages, the check of a declared start (log and
alarm), then the report's ``configuration_change`` messages (with their slack alarms), its
``cable_state`` (CDR bytes), ``platform_pose`` and ``cable_markers``.

:class:`SegmentOutcomes` publishes through the certifier's publishers and alarms and counts
nothing itself: what it published is returned (:class:`Published`) for the node's figures.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, Protocol

import numpy as np

from cdpr_msgs.msg import SlackAlarm

from ..certify import Status
from ..interval import format_time
from ..model import Model
from ..node_params import CertifierParams
from ..pose_summary import MidPose
from ..stream import Applied, WithdrawnVerdict
from ..tracker import DeclaredStart, SegmentReport
from . import cdr, messages, topics
from .alarms import SlackAlarms
from .markers import CableMarkers

__all__ = ["OutcomeOutputs", "Published", "SegmentOutcomes"]


class OutcomeOutputs(Protocol):
    """What :class:`SegmentOutcomes` publishes through (the certifier node; declared here so
    that this module does not import the node's): its publishers, its alarms, the live
    parameters (``params.pose_every``, ``params.markers_every``), its per-topic count and its logger."""

    state_pub: Any
    change_pub: Any
    withdrawal_pub: Any
    pose_pub: Any
    marker_pub: Any
    alarms: SlackAlarms
    params: CertifierParams

    def count_published(self, topic: str) -> None:
        """One more message published on ``topic``."""

    def get_logger(self) -> Any:
        """The node's logger (rclpy's Node)."""


class Published(NamedTuple):
    """What :meth:`SegmentOutcomes.applied` published for one segment: the GAP states, the
    configuration changes, the changes withdrawn with a withdrawn verdict (None: no withdrawal),
    the refusal of a declared start (its reason; "" when none was refused) and the report
    published (None: the segment was not certified)."""

    gap_states: int
    events: int
    withdrawn_changes: int | None
    refused: str
    report: SegmentReport | None


class SegmentOutcomes:
    """Publishes the outcomes of the segments of one configured robot (``model``) through
    ``out``; keeps the last certified pose (the markers of a segment without one show it)."""

    def __init__(self, out: OutcomeOutputs, model: Model) -> None:
        self.out = out
        self.n_cables = model.n_cables
        self._states = cdr.CableStateBuilder(model)
        self._markers = CableMarkers(model)
        self.last_pose: MidPose | None = None

    def new_run(self) -> None:
        """A new run: no pose certified yet."""
        self.last_pose = None

    def applied(self, out: Applied, sequence: int, declared: DeclaredStart | None, t_now: float) -> Published:
        """Publish what a stream decision on segment ``sequence`` came to (:func:`~cdpr_monitor.stream.apply`):
        the withdrawal (its alarm at ``t_now`` s when the withdrawn report has no time), the GAP
        states, the tracker's error (log), the check of the declared start ``declared`` (None:
        none to report), the report."""
        withdrawn = None if out.withdrawn is None else self.withdraw(out.withdrawn, t_now)
        for g in out.gaps:
            self.gap(g.sequence, g.t_start, g.t_end, g.reason)
        if out.gaps:
            self.out.alarms.status(Status.GAP)
        rep = out.report
        if rep is None:
            return Published(len(out.gaps), 0, withdrawn, "", None)
        if out.error is not None:
            self.out.get_logger().error(f"tracker failed on segment {sequence}: {out.error!r}")
        refused = "" if declared is None else self.declared_start(declared)
        self.report(rep)
        return Published(len(out.gaps), len(rep.events), withdrawn, refused, rep)

    def gap(self, seq: int, t_start: float, t_end: float, why: str) -> None:
        """A GAP CableState for segment ``seq`` over [t_start, t_end] s: nothing certified, ``why``."""
        self._publish_state(messages.gap_state_msg(seq, t_start, t_end, why))

    def withdraw(self, w: WithdrawnVerdict, t_now: float) -> int:
        """Withdraw the verdict published on segment ``w.sequence`` and the changes published with
        it (segment ``w.revealed_by`` does not continue it): a Withdrawal and a DATA_FAULT ERROR
        (at the withdrawn report's start, or ``t_now`` s); returns the number of changes withdrawn."""
        rep, sequence, revealed_by, why = w.report, w.sequence, w.revealed_by, w.reason
        n = self.n_cables
        msg = messages.withdrawal_msg(rep, sequence, revealed_by, why, n)
        self.out.withdrawal_pub.publish(msg)
        self.out.count_published(topics.TOPIC_WITHDRAWAL)
        what = f"segment {sequence}'s verdict"
        t = float(rep.t_start) if rep is not None and math.isfinite(rep.t_start) else t_now
        if rep is not None:
            what += f" ({Status(rep.status).name} {messages.label(rep.taut, n) if rep.taut else 'no configuration'})"
            if msg.changes:
                what += " and its " + "; ".join(
                    f"{'certified ' if c.certified else ''}change {c.configuration_before or '?'} -> "
                    f"{c.configuration_after or '?'} in [{format_time(c.t_lower)}, {format_time(c.t_upper)}] s"
                    for c in msg.changes)
        text = f"{what} withdrawn: segment {revealed_by} does not continue its data ({why})"
        self.out.get_logger().error(text)
        self.out.alarms.raise_alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR, t, [], text)
        return len(msg.changes)

    def declared_start(self, d: DeclaredStart) -> str:
        """The declared start's check, before anything of its segment is published: proved
        (log), not decided (log WARN, VERDICT_UNCERTAIN alarm WARN), or refused (log ERROR,
        DATA_FAULT alarm ERROR naming the cables; its reason returned, else "")."""
        log = self.out.get_logger()
        if d.proved:
            log.info(d.reason)
            return ""
        if not d.refused:
            log.warning(d.reason)
            self.out.alarms.raise_alarm(SlackAlarm.VERDICT_UNCERTAIN, SlackAlarm.WARN, d.t,
                                        messages.one_based(d.taut), d.reason)
            return ""
        log.error(d.reason)
        self.out.alarms.raise_alarm(SlackAlarm.DATA_FAULT, SlackAlarm.ERROR, d.t, messages.one_based(d.cables),
                                    d.reason)
        return d.reason

    def report(self, rep: SegmentReport) -> None:
        """The tracker's report: its changes (log, alarms), its CableState, every ``pose_every``-th
        segment the certified pose, every ``markers_every``-th the markers."""
        out, n = self.out, self.n_cables
        for ev in rep.events:
            out.change_pub.publish(messages.change_msg(ev, n))
            out.count_published(topics.TOPIC_CHANGE)
            out.get_logger().info(
                f"configuration change in [{format_time(ev.t_lower)}, {format_time(ev.t_upper)}] s: "
                f"{messages.label(ev.before, n)} -> {messages.label(ev.after, n) or '?'}"
            )
            out.alarms.change(ev)
        data, mid = self._states.serialize(rep)  # published as bytes (see nodes/cdr.py)
        self._publish_state(data)
        out.alarms.segment(rep)
        if mid is not None:
            self.last_pose = mid
            if rep.sequence % out.params.pose_every == 0:
                out.pose_pub.publish(cdr.pose_stamped_cdr(rep.t_end, mid))
                out.count_published(topics.TOPIC_POSE)
        if rep.sequence % out.params.markers_every == 0 and self.last_pose is not None:
            last = self.last_pose
            out.marker_pub.publish(self._markers.serialize(rep, np.array(last.position), last.rotation_matrix(),
                                                           certified=mid is not None))
            out.count_published(topics.TOPIC_MARKERS)

    def _publish_state(self, msg: Any) -> None:
        self.out.state_pub.publish(msg)
        self.out.count_published(topics.TOPIC_CABLE_STATE)
