"""The message records and their one field mapping (``records``), the one decision-apply step
(``stream.apply``) shared by the certifier node and ``analyze --recertify``, and the package's
import graph (issue 22, item 2)."""

from __future__ import annotations

import ast
import math
import pathlib
import subprocess
import sys
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from cdpr_monitor import analysis, records, stream
from cdpr_monitor.stream import Decision, Fault, Gap, apply
from cdpr_monitor.verdict import Cause, ConfigurationChange, SegmentReport, Status
from cdpr_monitor.winch import WinchSegment

PACKAGE = pathlib.Path(records.__file__).parent


def _segment(sequence: int, start: float = 0.0) -> WinchSegment:
    n = 8
    return WinchSegment(sequence=sequence, start=start, duration=1e-3, time_constant=0.05,
                        length=np.full(n, 2.0), velocity=np.zeros(n), commanded=np.zeros(n))


class _Tracker:
    """Stands in for the tracker: records what ``apply`` did to it."""

    def __init__(self, fail: bool = False) -> None:
        self.taut: tuple[int, ...] | None = (0, 1, 2, 3, 4, 5)
        self.seen: list[tuple[int, tuple[int, ...] | None]] = []
        self.fail = fail

    def process(self, seg: WinchSegment) -> SegmentReport:
        self.seen.append((seg.sequence, self.taut))
        if self.fail:
            raise RuntimeError("boom")
        return SegmentReport(seg.sequence, seg.start, seg.end, Status.FEASIBLE, (0, 1, 2, 3, 4, 5), None, (), 1, "")


def _decision(**kw: Any) -> Decision:
    base: dict[str, Any] = {"certify": True, "reacquire": False, "gap_self": False, "missing": None,
                            "gap_times": (math.nan, math.nan), "faults": ()}
    return Decision(**{**base, **kw})


# --------------------------------------------------------------------------- apply


def test_apply_certifies_and_reacquires() -> None:
    tr = _Tracker()
    out = apply(_decision(reacquire=True), _segment(3), tr, None, 100)  # type: ignore[arg-type]
    assert tr.seen == [(3, None)]  # tracker.taut = None before process
    assert out.report is not None and out.report.sequence == 3 and out.error is None
    assert out.gaps == () and out.withdrawn is None and out.last is out.report


def test_apply_turns_a_tracker_exception_into_a_failed_report() -> None:
    tr = _Tracker(fail=True)
    out = apply(_decision(), _segment(4, 0.004), tr, None, 100)  # type: ignore[arg-type]
    assert out.report is not None and out.report.status == Status.FAILED
    assert out.report.reason == "internal error: RuntimeError('boom')" and isinstance(out.error, RuntimeError)
    assert (out.report.t_start, out.report.t_end) == (0.004, 0.005)
    assert tr.taut is None  # the next segment re-acquires
    assert out.last is out.report


def test_apply_gap_states_missing_and_own() -> None:
    fault = Fault(stream.BAD, 9, 0.009, "segment 9: bad", True)
    d = _decision(certify=False, gap_self=True, missing=(5, 9), gap_times=(0.005, 0.009), faults=(fault,))
    tr = _Tracker()
    prev = tr.process(_segment(4))
    out = apply(d, _segment(9, 0.009), tr, prev, 2)  # at most 2 GAP states for the missing
    assert out.gaps == (Gap(5, 0.005, 0.009, "segments 5..8 missing"), Gap(6, 0.005, 0.009, "segments 5..8 missing"),
                        Gap(9, 0.009, 0.009 + 1e-3, "segment 9: bad"))
    assert out.report is None and out.withdrawn is None and out.last is prev  # not given to the tracker


def test_apply_withdraws_the_last_report_only_if_it_is_the_one_named() -> None:
    fault = Fault(stream.DISCONTINUOUS, 5, 0.005, "segment 5: discontinuous", True)
    d = _decision(certify=False, gap_self=True, faults=(fault,), withdraw=4)
    tr = _Tracker()
    prev = tr.process(_segment(4, 0.004))
    out = apply(d, _segment(5, 0.005), tr, prev, 100)
    assert out.withdrawn is not None and out.withdrawn.report is prev
    assert (out.withdrawn.sequence, out.withdrawn.revealed_by, out.withdrawn.reason) == (4, 5, fault.message)
    assert out.last is None  # nothing left to withdraw at the next segment
    other = tr.process(_segment(3))
    out = apply(d, _segment(5, 0.005), tr, other, 100)
    assert out.withdrawn is not None and out.withdrawn.report is None  # not known: only the sequence
    w = records.withdrawn_of(out.withdrawn, 8)
    assert (w.sequences, w.statuses, w.changes, w.revealed_by) == ((4,), (), (), 5)


def test_apply_is_the_one_step_of_node_and_recertify(monkeypatch: pytest.MonkeyPatch) -> None:
    """``--recertify`` goes through ``stream.apply`` (a spy counts the calls); the node module
    applies the same function (no second copy of the GAP / re-acquire / FAILED rules)."""
    from cdpr_monitor.nodes import certifier

    assert certifier.apply is stream.apply and analysis.apply is stream.apply
    calls: list[int] = []

    def spy(d: Decision, seg: WinchSegment, *rest: Any) -> Any:
        calls.append(seg.sequence)
        return stream.apply(d, seg, *rest)

    monkeypatch.setattr(analysis, "apply", spy)
    bag = pathlib.Path(__file__).resolve().parents[2] / "bags" / "sample_paper_0.2s"
    rec = analysis.read_bag(bag)
    got = analysis.recertify(rec)
    assert calls and len(calls) == got["segments"] == len(rec.winch)
    node, bag_analysis = ((PACKAGE / f).read_text() for f in ("nodes/certifier.py", "analysis.py"))
    assert "self.tracker.process(" not in node and "tracker.process(" not in bag_analysis
    assert "Status.FAILED" not in node + bag_analysis


# --------------------------------------------------------------------------- records


def test_records_typed_with_the_verdict_enums() -> None:
    assert {**{int(s): s.name for s in Status}, records.WITHDRAWN: "WITHDRAWN"} == records.STATUS_NAMES
    assert {int(c): c.name for c in Cause} == records.CAUSE_NAMES
    msg = SimpleNamespace(sequence=1, t_start=0.0, t_end=1e-3, status=5, reason="", taut_cables=[],
                          configuration="", tension_lower=[], tension_upper=[], slack_margin_lower=[],
                          slack_margin_upper=[], subdivisions=0)
    st = records.State.from_msg(msg)
    assert st.status is Status.GAP and st.status_name == "GAP"
    st = records.State.from_msg(SimpleNamespace(**{**vars(msg), "status": 17}))  # a newer bag's value
    assert st.status == 17 and not isinstance(st.status, Status) and st.status_name == "#17"
    ev = ConfigurationChange(0.1, 0.2, (0, 1, 2, 3, 4, 5), (0, 1, 2, 3, 4, 6), Cause.CABLE_BECAME_TAUT, 6, True, "")
    ch = records.change_of_event(ev, 8)
    assert ch.cause is Cause.CABLE_BECAME_TAUT and (ch.became_taut, ch.became_slack) == ((7,), (6,))
    assert records.show_value(ch.cause) == "0"  # a difference report shows the message's number
    gap = records.gap_state(3, 0.1, 0.2, "why")
    assert gap.status is Status.GAP and gap.reason == "why" and gap.tension_lo.size == 0


def test_old_names_still_import() -> None:
    """analysis re-exports what tests and scripts imported from it."""
    for name in ("State", "Change", "Withdrawn", "Alarm", "Winch", "MeasurementBounds", "state_of_report",
                 "change_of_event", "changed_cables", "stream_bounds", "STATUS_NAMES", "CAUSE_NAMES",
                 "ALARM_KINDS", "SEVERITIES", "NOT_CERTIFIED", "Stretch", "timeline"):
        assert hasattr(analysis, name), name


def test_records_is_ros_free_and_numba_free() -> None:
    """``records`` (and ``timeline``, ``figures``) import without rclpy, the nodes, the bag
    analysis or the compiled kernel; ``analysis`` without rclpy, numba or matplotlib."""
    code = ("import sys, cdpr_monitor.records, cdpr_monitor.timeline, cdpr_monitor.figures; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'numba', 'cdpr_msgs') "
            "or m in ('cdpr_monitor.analysis', 'cdpr_monitor.nodes', 'cdpr_monitor.fastcert')]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
    code = ("import sys, cdpr_monitor.analysis; "
            "print([m for m in sys.modules if m.split('.')[0] in ('rclpy', 'numba', 'matplotlib')])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr  # the kernel: only for --recertify


# --------------------------------------------------------------------------- import graph


def _relative_imports(path: pathlib.Path, modules: set[str]) -> set[str]:
    """The package modules a module imports anywhere in it (top level, in functions, under
    TYPE_CHECKING): a function-level import that dodges a circle is still an edge."""
    rel = path.relative_to(PACKAGE).with_suffix("")
    package = list(rel.parts[:-1])
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if not (isinstance(node, ast.ImportFrom) and node.level):
            continue
        base = package[: len(package) - node.level + 1]
        mod = ".".join(base + ([node.module] if node.module else []))
        if mod in modules:
            out.add(mod)
        for a in node.names:
            sub = f"{mod}.{a.name}" if mod else a.name
            if sub in modules:
                out.add(sub)
    return out


def _cycles() -> list[set[str]]:
    files = {".".join(p.relative_to(PACKAGE).with_suffix("").parts): p for p in PACKAGE.rglob("*.py")
             if p.name != "__init__.py"}
    graph = {m: _relative_imports(p, set(files)) - {m} for m, p in files.items()}
    found: list[set[str]] = []
    for m in graph:  # m's circle: the modules m reaches that reach m back
        if m in _reach(graph, m):
            comp = {x for x in _reach(graph, m) if m in _reach(graph, x)} | {m}
            if comp not in found:
                found.append(comp)
    return found


def _reach(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for d in graph[todo.pop()]:
            if d not in seen:
                seen.add(d)
                todo.append(d)
    return seen


@pytest.mark.parametrize("module", ["analysis", "figures", "fastcert", "workspace", "records", "stream",
                                    "timeline", "nodes.certifier"])
def test_no_import_circle(module: str) -> None:
    circles = [c for c in _cycles() if module in c]
    assert not circles, f"{module} is in an import circle: {circles}"


def test_nodes_do_not_import_the_bag_analysis() -> None:
    for p in (PACKAGE / "nodes").glob("*.py"):
        assert "analysis" not in _relative_imports(p, {"analysis"}), p.name


def test_withdrawal_message_is_the_record() -> None:
    """The node's Withdrawal (nodes.messages.withdrawal_msg) read back as a bag record equals
    the record ``--recertify`` computes (records.withdrawn_of), known report or not."""
    from cdpr_monitor.nodes.messages import withdrawal_msg

    ev = ConfigurationChange(0.004, 0.0041, (0, 1, 2, 3, 4, 5), (0, 1, 2, 3, 4, 6), Cause.TENSION_REACHED_ZERO, 5,
                             True, "bracket")
    rep = SegmentReport(4, 0.004, 0.005, Status.FEASIBLE, (0, 1, 2, 3, 4, 6), None, (ev,), 1, "")
    for known in (rep, None):
        w = stream.WithdrawnVerdict(4, 5, "segment 5: discontinuous", known)
        got = records.Withdrawn.from_msg(withdrawal_msg(known, 4, 5, w.reason, 8))
        assert got == records.withdrawn_of(w, 8)
    assert records.withdrawn_of(stream.WithdrawnVerdict(4, 5, "", rep), 8).changes[0].became_slack == (6,)
