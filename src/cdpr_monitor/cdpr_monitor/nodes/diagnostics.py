"""The certifier's ``/diagnostics`` status: level, message and key-values of its figures
(docs/nodes.md, "Diagnostics key-values").

:class:`CertifierDiagnostics` reads the certifier's figures (what it counted, its stream
monitor, its tracker and its intake) and builds one ``diagnostic_msgs/DiagnosticStatus`` named
``<full node name>: certification``; it publishes nothing itself.
"""

from __future__ import annotations

import time
from typing import Any, Protocol

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..certify import Status
from ..node_params import CertifierParams
from ..stream import StreamMonitor
from ..tracker import Tracker
from .intake import Intake
from .messages import diagnostic_array, label


class CertifierFigures(Protocol):
    """What the diagnostics read of the certifier node (:class:`~.certifier.Certifier`; declared
    here so that this module does not import the node's)."""

    configured: bool
    active: bool
    lifecycle_state: str
    hardware_id: str
    tracker: Tracker
    stream: StreamMonitor
    intake: Intake
    n_cables: int
    last_fault: str
    run_complete: tuple[int, float] | None
    winch_publishers: list[str]
    winch_topic: str
    stalled: bool
    params: CertifierParams
    last_sequence: int
    last_t_end: float
    processed: int
    certified: int
    gap_states: int
    events: int
    verdicts_withdrawn: int
    changes_withdrawn: int
    runs_complete: int
    latency_last: float
    latency_max: float
    latency_sum: float
    processing_max: float
    processing_sum: float
    worker_scheduling: str
    cpu_latency: Any

    @property
    def last_status(self) -> int | None:
        """The status of the last segment finished with."""

    @property
    def gaps(self) -> int:
        """Stretches not certified across."""

    @property
    def faults(self) -> int:
        """Faults of severity ERROR."""

    def lag_now(self) -> float:
        """Wall s behind the winch now."""

    def segments_behind(self) -> int:
        """Received and not yet finished."""

    def published_counts(self) -> dict[str, int]:
        """``published_<topic>`` counts."""

    def count_publishers(self, topic_name: str) -> int:
        """Publishers the graph shows on a topic (rclpy's Node)."""

    def get_fully_qualified_name(self) -> str:
        """The node's full name (rclpy's Node)."""

    def get_clock(self) -> Any:
        """The node's clock (rclpy's Node)."""


class CertifierDiagnostics:
    """The ``/diagnostics`` message of a :class:`~.certifier.Certifier` (any thread)."""

    def __init__(self, node: CertifierFigures) -> None:
        self.node = node

    def message(self) -> DiagnosticArray:
        """The ``/diagnostics`` message of now: level, configuration, lag, counters."""
        node = self.node
        level, message = self.level_and_message()
        st = DiagnosticStatus(level=level, name=f"{node.get_fully_qualified_name()}: certification",
                              message=message, hardware_id=node.hardware_id)
        st.values = [KeyValue(key=k, value=str(v)) for k, v in self.values().items()]
        return diagnostic_array(node, st)

    def level_and_message(self) -> tuple[bytes | int, str]:
        """The status level and message: the verdict's, then what overrides it (the end of a run,
        several publishers, an interleaved stream, a stall, the lag, a certifier not active)."""
        node = self.node
        if not node.configured:
            return DiagnosticStatus.WARN, self._not_active("unconfigured") + "; the case is not loaded"
        taut = node.tracker.taut
        status = node.last_status
        level = DiagnosticStatus.OK
        message = "certified"
        if status is None:
            message = "waiting for winch_state"
        elif status not in (Status.FEASIBLE, Status.NEAR_TAUT):
            level = DiagnosticStatus.WARN if status == Status.UNCERTAIN else DiagnosticStatus.ERROR
            detail = node.last_fault if status == Status.GAP else "verdict not certified"
            message = f"{Status(status).name}: {detail}"
        elif taut is not None and len(taut) < 6:
            level = DiagnosticStatus.ERROR
            message = "fewer than 6 cables taut"
        elif status == Status.NEAR_TAUT:  # certified pose and tensions (at rest)
            message = "certified, some slack cables within near_taut_tolerance of taut (NEAR_TAUT)"
        if node.run_complete is not None and status is not None:  # the end of a run, not a stall
            message = (f"run complete (last segment {node.run_complete[0]}), ready for the next run"
                       + ("" if message == "certified" else f"; {message}"))
        publishers = node.winch_publishers
        if len(publishers) > 1:
            level = DiagnosticStatus.ERROR
            message = f"{len(publishers)} publishers on winch_state: {', '.join(publishers)}; " + message
        elif node.stream.interleaved and level < DiagnosticStatus.ERROR:
            level = DiagnosticStatus.ERROR
            message = "interleaved winch_state stream (several publishers?); " + message
        if node.stalled and level < DiagnosticStatus.ERROR:
            level = DiagnosticStatus.WARN
            message = (f"stalled: no winch_state for {time.monotonic() - node.intake.last_rx:.1f} s "
                       f"(last segment {node.last_sequence}); " + message)
        lag = node.lag_now()
        if level == DiagnosticStatus.OK and lag > node.params.lag_warning:
            level = DiagnosticStatus.WARN
            message = f"lagging {lag:.3f} s behind the winch ({node.segments_behind()} segments waiting)"
        if not node.active:
            level = max(level, DiagnosticStatus.WARN)
            message = self._not_active("inactive") + "; last verdict: " + message
        return level, message

    def _not_active(self, state: str) -> str:
        n = self.node.intake.inactive
        return (f"{state}: not certifying (lifecycle state {self.node.lifecycle_state}); {n} segment(s) "
                "arrived while not active, not certified (reported as dropped, GAP states once active)")

    def values(self) -> dict[str, object]:
        """The key-values (docs/nodes.md, "Diagnostics key-values")."""
        node = self.node
        intake = node.intake
        lag = node.lag_now()
        values: dict[str, object] = {"lifecycle_state": node.lifecycle_state}
        if node.configured:
            values.update(self._certification_values())
        mean = node.latency_sum / node.certified if node.certified else 0.0
        values.update({
            "segments_received": intake.received,
            "segments_processed": node.processed,
            "segments_certified": node.certified,
            "segments_gap_states": node.gap_states,
            "segments_dropped": intake.dropped,
            "segments_inactive": intake.inactive,
            "last_sequence": node.last_sequence,
            "last_t_end_s": f"{node.last_t_end:.9f}",
            "segments_behind": node.segments_behind(),
            "segments_queued": intake.queued,
            "lag_wall_now_s": f"{lag:.6f}",
            "lag_wall_last_s": f"{node.latency_last:.6f}",
            "lag_wall_mean_s": f"{mean:.6f}",
            "lag_wall_max_s": f"{node.latency_max:.6f}",
            "processing_mean_s": f"{node.processing_sum / node.certified if node.certified else 0.0:.6f}",
            "processing_max_s": f"{node.processing_max:.6f}",
            "configuration_changes": node.events,
            "verdicts_withdrawn": node.verdicts_withdrawn,
            "changes_withdrawn": node.changes_withdrawn,
            "stalled": node.stalled,
            "run_complete": node.run_complete is not None,
            "runs_complete": node.runs_complete,
            "winch_state_publishers": max(len(node.winch_publishers), node.count_publishers(node.winch_topic)),
            "last_fault": node.last_fault,
            "worker_scheduling": node.worker_scheduling,
            "cpu_dma_latency": node.cpu_latency.state,
        })
        if node.configured:
            values.update(gaps=node.gaps, faults=node.faults)
        values.update(node.published_counts())
        return values

    def _certification_values(self) -> dict[str, object]:
        """The key-values of the case, tracker and stream monitor (a configured certifier)."""
        node = self.node
        tracker, mon, n = node.tracker, node.stream, node.n_cables
        taut = tracker.taut
        declared = tracker.declared_start
        if tracker.start_pending:
            said = f"{label(taut, n)} declared, not yet certified"
            taut = None  # nothing in its name before it is certified
        else:
            said = declared.reason if declared is not None else "none declared"
        bound = tracker.work_bound_last
        status = node.last_status
        return {
            "configuration": label(taut, n) if taut else "unknown",
            "declared_start": said,
            "status": Status(status).name if status is not None else "NONE",
            "segments_missing": mon.missing,
            "segments_rejected": mon.rejected,
            "segments_duplicate": mon.duplicates,
            "restarts": mon.restarts,
            "runs": mon.runs,
            "interleaved": mon.interleaved,
            "work_bound_segments": tracker.work_bound_segments,
            "work_bound_last_sequence": bound[0] if bound is not None else -1,
            "work_bound_last_t_end_s": f"{bound[1]:.9f}" if bound is not None else "",
        }
