"""Analysis of a recorded bag (``cdpr-monitor analyze BAG``, ``ros2 run cdpr_monitor analyze BAG``).

``BAG`` is a rosbag2 bag folder (``metadata.yaml`` + files) or a single ``.mcap`` file.  Complete
bags are read with ``rosbags.highlevel.AnyReader``; a single ``.mcap`` file, or a bag with a file
cut short (``kill -9``: no summary, no footer), is read sequentially with the ``mcap`` library
(:func:`cdpr_monitor.bagio.iter_raw`, every complete chunk) and decoded with rosbags'
``deserialize_cdr``; the output then says that the bag is truncated.  The ``cdpr_msgs`` types come
from ``msg_defs/`` (:func:`cdpr_monitor.bagio.typestore`).  No ROS is needed.

What is reported (text, ``--json``, ``--csv DIR``, ``--plots DIR``):

* the configuration-change table in the paper's format, from the recorded
  ``configuration_change`` topic (``cdpr_msgs/ConfigurationChange``), and the certified
  event-time enclosures;
* the time spent in each configuration, from the ``cable_state`` time ranges split at the events
  (segments whose status is not FEASIBLE count as "not certified");
* the smallest certified tension of a taut cable and slack margin of a slack cable, and when
  (lower bounds of the FEASIBLE CableStates);
* the alarms (``slack_alarm``) by kind, and the stretches of segments whose status is not
  FEASIBLE, with their reasons;
* the verdicts and changes the certifier withdrew (``withdrawal``, ``cdpr_msgs/Withdrawal``: the
  next segment did not continue their data): their CableStates count as status WITHDRAWN (not
  certified), their changes are listed as withdrawn and left out of the table and of the
  certified count;
* ``--recertify``: the recorded ``winch_state`` segments run through the certifier again
  (:class:`cdpr_monitor.tracker.Tracker`, built as the certifier node builds it) and every
  difference from the recorded verdicts, events and withdrawals (floats compared exactly).

A bag that holds the suite's topics of several robots (namespaces, e.g. ``/robot1/cable_state``
and ``/robot2/cable_state``) is analysed per robot namespace: one report each (text: one after
the other, each headed by its namespace; ``--json``: ``{"namespaces": [...], "reports": {ns:
report}}``; ``--csv`` / ``--plots DIR``: ``DIR/<namespace>/``), never merged; ``--namespace NS``
picks one.  A topic's namespace is its name without the last part (``/cable_state``: ``/``).

Errors (bad path, not a bag, a bag with none of the suite's topics, a file cut before anything
of them could be read) raise :class:`AnalysisError`; :func:`main` prints them as one line on
stderr and returns 2.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os
import pathlib
import sys
import time
from collections import Counter
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from . import bagio, params
from .figures import plot_states
from .interval import format_enclosure
from .records import (
    ALARM_KINDS,
    CAUSE_NAMES,
    CHANGE_FIELDS,
    SEVERITIES,
    STATE_FIELDS,
    STATUS_NAMES,
    WITHDRAWN,
    Alarm,
    Change,
    MeasurementBounds,
    State,
    Winch,
    Withdrawn,
    change_of_event,
    changed_cables,
    gap_state,
    same_change,
    same_value,
    show_value,
    state_of_report,
    stream_bounds,
    value_name,
    withdrawn_of,
)
from .report import change_line, configuration_table
from .stream import Plausibility, StreamMonitor, StreamSettings, apply
from .timeline import NOT_CERTIFIED, Stretch, timeline
from .verdict import SegmentReport, Status
from .winch import WinchSegment

__all__ = [
    "ALARM_KINDS",
    "CAUSE_NAMES",
    "NOT_CERTIFIED",
    "SEVERITIES",
    "STATUS_NAMES",
    "Alarm",
    "AnalysisError",
    "Change",
    "MeasurementBounds",
    "Recording",
    "State",
    "Stretch",
    "Winch",
    "Withdrawn",
    "analyze",
    "change_of_event",
    "changed_cables",
    "format_recertify",
    "format_text",
    "initial_configuration",
    "main",
    "near_taut_stretches",
    "plot_bag",
    "read_bag",
    "recertify",
    "robot_namespaces",
    "state_of_report",
    "stream_bounds",
    "summarize",
    "timeline",
    "topic_namespace",
    "uncertain_stretches",
    "write_csv",
]

MCAP_MAGIC = b"\x89MCAP0\r\n"

TYPE_WINCH = "cdpr_msgs/msg/WinchState"
TYPE_STATE = "cdpr_msgs/msg/CableState"
TYPE_CHANGE = "cdpr_msgs/msg/ConfigurationChange"
TYPE_ALARM = "cdpr_msgs/msg/SlackAlarm"
TYPE_WITHDRAWAL = "cdpr_msgs/msg/Withdrawal"
OUR_TYPES = {TYPE_WINCH: "winch_state", TYPE_STATE: "cable_state", TYPE_CHANGE: "configuration_change",
             TYPE_ALARM: "slack_alarm", TYPE_WITHDRAWAL: "withdrawal"}

#: the alarm kinds raised for a configuration change (they carry its enclosure and certified flag)
CHANGE_ALARMS = ("CABLE_BECAME_SLACK", "CABLE_BECAME_TAUT", "QUASI_STATIC_LOST")


class AnalysisError(Exception):
    """A bag cannot be analysed; the message names the file or topic and says why."""


# --------------------------------------------------------------------------- recording


@dataclasses.dataclass
class Recording:
    """What was read from a bag: the suite's messages in recording order."""

    path: pathlib.Path
    reader: str  # "rosbags" or "mcap"
    files: list[str]
    truncated: list[str]  # one note per cut file ([] if the bag is complete)
    topics: dict[str, tuple[str, int]]  # topic -> (type, messages read)
    states: list[State] = dataclasses.field(default_factory=list)
    changes: list[Change] = dataclasses.field(default_factory=list)
    alarms: list[Alarm] = dataclasses.field(default_factory=list)
    winch: list[Winch] = dataclasses.field(default_factory=list)
    notes: list[str] = dataclasses.field(default_factory=list)
    withdrawals: list[Withdrawn] = dataclasses.field(default_factory=list)
    namespace: str | None = None  # the robot namespace read (None: every topic)


# --------------------------------------------------------------------------- reading

_CONVERT = {TYPE_STATE: ("states", State.from_msg), TYPE_CHANGE: ("changes", Change.from_msg),
            TYPE_ALARM: ("alarms", Alarm.from_msg), TYPE_WINCH: ("winch", Winch.from_msg),
            TYPE_WITHDRAWAL: ("withdrawals", Withdrawn.from_msg)}


def _check_path(path: pathlib.Path) -> tuple[list[pathlib.Path], bool]:
    """The bag's .mcap files and whether it has a metadata.yaml; AnalysisError if it is no bag."""
    if not path.exists():
        raise AnalysisError(f"{path}: no such file or directory")
    if path.is_file():
        with open(path, "rb") as f:
            head = f.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC:
            raise AnalysisError(f"{path}: not a bag (neither a bag folder nor an MCAP file: no MCAP magic)")
        return [path], False
    has_meta = (path / "metadata.yaml").is_file()
    files = [f for f in bagio.mcap_files(path) if f.suffix == ".mcap"]  # other storages (.db3): rosbags only
    if not files and not has_meta:
        raise AnalysisError(f"{path}: not a bag folder (no metadata.yaml, no .mcap file)")
    for file in files:
        with open(file, "rb") as stream:
            if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise AnalysisError(f"{file}: not an MCAP file (no MCAP magic)")
    return files, has_meta


def topic_namespace(topic: str) -> str:
    """The namespace of a topic name: all but its last part (``/robot1/cable_state``:
    ``/robot1``; ``/cable_state``: ``/``)."""
    return topic.rsplit("/", 1)[0] or "/"


def robot_namespaces(topics: dict[str, tuple[str, int]]) -> list[str]:
    """The namespaces of the suite's topics (cdpr_msgs types) in a recording, sorted."""
    return sorted({topic_namespace(t) for t, (ty, _) in topics.items() if ty in OUR_TYPES})


def read_bag(bag: str | pathlib.Path, namespace: str | None = None) -> Recording:
    """Read the suite's topics of a bag folder or a single .mcap file (see the module docstring);
    with ``namespace``, only the suite's topics of that robot namespace (``/robot1``; ``/`` for
    topics without one) are read."""
    path = pathlib.Path(bag)
    files, has_meta = _check_path(path)
    if namespace is not None:
        namespace = "/" + namespace.strip("/") if namespace.strip("/") else "/"
    cut = [f for f in files if not bagio.is_complete(f)]
    if has_meta and not cut:
        try:
            return _read_anyreader(path, files, namespace)
        except AnalysisError:
            raise
        except Exception as err:  # rosbags refuses the bag: fall back to the tolerant reader if MCAP
            if not files:
                raise AnalysisError(f"{path}: rosbags cannot read the bag: {err}") from None
            rec = _read_mcap(path, files, cut, namespace)
            rec.notes.append(f"rosbags could not read the bag ({type(err).__name__}: {err}); read with mcap")
            return rec
    if not files:
        raise AnalysisError(f"{path}: metadata.yaml names no readable file")
    return _read_mcap(path, files, cut, namespace)


def _wanted(topic: str, namespace: str | None) -> bool:
    return namespace is None or topic_namespace(topic) == namespace


def _read_anyreader(path: pathlib.Path, files: list[pathlib.Path], namespace: str | None = None) -> Recording:
    from rosbags.highlevel import AnyReader

    rec = Recording(path, "rosbags", [f.name for f in files], [], {}, namespace=namespace)
    with AnyReader([path], default_typestore=bagio.typestore()) as reader:
        counts: Counter[str] = Counter()
        for conn in reader.connections:
            rec.topics[conn.topic] = (conn.msgtype, 0)
        for conn, _t, raw in reader.messages():
            counts[conn.topic] += 1
            conv = _CONVERT.get(conn.msgtype)
            if conv is None or not _wanted(conn.topic, namespace):
                continue
            try:
                msg = reader.deserialize(raw, conn.msgtype)
                getattr(rec, conv[0]).append(conv[1](msg))
            except Exception as err:
                rec.notes.append(f"topic {conn.topic}: a message could not be decoded ({type(err).__name__}: {err})")
        rec.topics = {k: (v[0], counts[k]) for k, v in rec.topics.items()}
    return _finish(rec)


def _read_mcap(path: pathlib.Path, files: list[pathlib.Path], cut: list[pathlib.Path],
               namespace: str | None = None) -> Recording:
    store = bagio.typestore()
    rec = Recording(path, "mcap", [f.name for f in files], [], {}, namespace=namespace)
    counts: Counter[str] = Counter()
    types: dict[str, str] = {}
    per_file: Counter[str] = Counter()
    errors: list[str] = []
    channels: dict[str, str] = {}  # also the topics of no complete message (a cut file)
    for raw in bagio.iter_raw(path, errors, channels):
        counts[raw.topic] += 1
        per_file[raw.file] += 1
        types.setdefault(raw.topic, raw.typename)
        conv = _CONVERT.get(raw.typename)
        if conv is None or not _wanted(raw.topic, namespace):
            continue
        try:
            getattr(rec, conv[0]).append(conv[1](store.deserialize_cdr(raw.data, raw.typename)))
        except Exception as err:
            rec.notes.append(f"topic {raw.topic}: a message could not be decoded ({type(err).__name__}: {err})")
    for f in cut:
        why = "; ".join(e for e in errors if e.startswith(f.name + ":")) or "no footer"
        rec.truncated.append(f"{f.name}: cut short (no summary/footer, e.g. kill -9): {per_file[f.name]} messages "
                             f"read from its complete chunks ({why})")
    for e in errors:
        if not any(e.startswith(f.name + ":") for f in cut):
            rec.notes.append(e)
    rec.topics = {k: (types.get(k) or channels.get(k, ""), counts[k]) for k in {**channels, **counts}}
    if cut and not any(ty in OUR_TYPES for ty, _ in rec.topics.values()):
        raise AnalysisError(
            f"{path}: truncated: " + "; ".join(rec.truncated)
            + (f"; nothing of the suite's topics is readable before the cut (topics read: "
               f"{', '.join(sorted(rec.topics))})" if rec.topics else
               "; the cut is before its first complete chunk: no channel and no message is readable"))
    return _finish(rec)


def _finish(rec: Recording) -> Recording:
    ours = {t: ty for t, (ty, _) in rec.topics.items() if ty in OUR_TYPES and _wanted(t, rec.namespace)}
    if not ours:
        listing = ", ".join(f"{t} ({ty})" for t, (ty, _) in sorted(rec.topics.items())) or "none"
        if rec.namespace is not None and robot_namespaces(rec.topics):
            raise AnalysisError(
                f"{rec.path}: no cdpr_monitor topic in namespace {rec.namespace}; the bag's robot namespaces: "
                f"{', '.join(robot_namespaces(rec.topics))}")
        raise AnalysisError(
            f"{rec.path}: not a cdpr_monitor bag: none of the topics cable_state, configuration_change, "
            f"slack_alarm, winch_state, withdrawal (cdpr_msgs) is in it; its topics: {listing}"
        )
    for ty, short in OUR_TYPES.items():
        names = [t for t, tt in ours.items() if tt == ty]
        if len(names) > 1:
            rec.notes.append(f"{len(names)} topics of type {ty} ({', '.join(names)}): their messages are merged")
        elif names and names[0].rsplit("/", 1)[-1] != short:
            rec.notes.append(f"topic {names[0]} of type {ty} is read as {short}")
    rec.states.sort(key=lambda s: (s.t_start, s.sequence))
    rec.changes.sort(key=lambda c: c.t_lower)
    rec.alarms.sort(key=lambda a: a.t)
    return rec


def withdrawn_applied(rec: Recording) -> tuple[list[State], list[Change], list[Change]]:
    """The recording's CableStates with the withdrawn ones given status WITHDRAWN (reason: the
    withdrawal's), its changes that stand and those withdrawn."""
    if not rec.withdrawals:
        return list(rec.states), list(rec.changes), []
    states = []
    for st in rec.states:
        w = next((w for w in rec.withdrawals if w.covers(st)), None)
        states.append(st if w is None else dataclasses.replace(
            st, status=WITHDRAWN, reason=f"withdrawn ({st.status_name}; segment {w.revealed_by}): {w.reason}"))
    gone = [c for c in rec.changes if any(w.withdraws(c) for w in rec.withdrawals)]
    return states, [c for c in rec.changes if c not in gone], gone


# --------------------------------------------------------------------------- summary


def initial_configuration(rec: Recording) -> str | None:
    """Configuration at the start of the recording: of the first CableState (its ``before`` if an
    event happened inside it)."""
    if not rec.states:
        return rec.changes[0].before if rec.changes else None
    first = rec.states[0]
    for c in rec.changes:
        if first.t_start <= c.t_lower < first.t_end:
            return c.before
    return first.configuration or None


def _extreme(states: Iterable[State], taut: bool) -> dict[str, Any] | None:
    """Smallest certified lower bound: tension of a taut cable (taut) or margin of a slack one."""
    best: dict[str, Any] | None = None
    for st in states:
        if st.status != Status.FEASIBLE:
            continue
        arr = st.tension_lo if taut else st.margin_lo
        hi = st.tension_hi if taut else st.margin_hi
        for k in range(arr.size):
            if (k + 1 in st.taut) != taut:
                continue
            v = float(arr[k])
            if best is None or v < best["value"]:
                best = {"value": v, "upper": float(hi[k]) if k < hi.size else math.nan, "cable": k + 1,
                        "sequence": st.sequence, "t_start": st.t_start, "t_end": st.t_end,
                        "configuration": st.configuration}
    return best


def _per_cable(states: Sequence[State]) -> list[dict[str, Any]]:
    n = max((s.tension_lo.size for s in states), default=0)
    out = []
    for k in range(n):
        tens = [float(s.tension_lo[k]) for s in states if s.status == Status.FEASIBLE and k + 1 in s.taut
                and k < s.tension_lo.size]
        marg = [float(s.margin_lo[k]) for s in states if s.status == Status.FEASIBLE and k + 1 not in s.taut
                and k < s.margin_lo.size]
        out.append({"cable": k + 1, "min_tension": min(tens) if tens else None,
                    "min_slack_margin": min(marg) if marg else None,
                    "taut_segments": len(tens), "slack_segments": len(marg)})
    return out


def near_taut_stretches(states: Sequence[State]) -> list[dict[str, Any]]:
    """Runs of consecutive NEAR_TAUT CableStates, with their configurations and near-taut cables."""
    out: list[dict[str, Any]] = []
    for st in states:
        if st.status != Status.NEAR_TAUT:
            continue
        last = out[-1] if out else None
        if last is not None and st.sequence <= last["last_sequence"] + 1:
            last["t_end"] = max(last["t_end"], st.t_end)
            last["last_sequence"] = max(last["last_sequence"], st.sequence)
            last["segments"] += 1
            last["near_taut_cables"] = sorted(set(last["near_taut_cables"]) | set(st.near_taut))
            if st.configuration not in last["configurations"]:
                last["configurations"].append(st.configuration)
            continue
        out.append({"t_start": st.t_start, "t_end": st.t_end, "first_sequence": st.sequence,
                    "last_sequence": st.sequence, "segments": 1, "configurations": [st.configuration],
                    "near_taut_cables": sorted(st.near_taut), "tolerance": st.near_taut_tolerance})
    return out


def uncertain_stretches(states: Sequence[State]) -> list[dict[str, Any]]:
    """Runs of consecutive CableStates whose status is neither FEASIBLE nor NEAR_TAUT."""
    out: list[dict[str, Any]] = []
    for st in states:
        if st.status in (Status.FEASIBLE, Status.NEAR_TAUT):
            continue
        last = out[-1] if out else None
        if last is not None and st.sequence <= last["last_sequence"] + 1:
            last["t_end"] = max(last["t_end"], st.t_end)
            last["last_sequence"] = max(last["last_sequence"], st.sequence)
            last["segments"] += 1
            last["statuses"][st.status_name] = last["statuses"].get(st.status_name, 0) + 1
            if st.reason and st.reason not in last["reasons"] and len(last["reasons"]) < 5:
                last["reasons"].append(st.reason)
            continue
        out.append({"t_start": st.t_start, "t_end": st.t_end, "first_sequence": st.sequence,
                    "last_sequence": st.sequence, "segments": 1, "statuses": {st.status_name: 1},
                    "reasons": [st.reason] if st.reason else []})
    return out


def summarize(rec: Recording) -> dict[str, Any]:
    """The analysis as one JSON-ready object (see :func:`format_text`)."""
    states, standing, gone = withdrawn_applied(rec)
    stretches = timeline(states, standing)
    total: dict[str, float] = {}
    for s in stretches:
        total[s.configuration] = total.get(s.configuration, 0.0) + (s.t1 - s.t0)
    span = sum(total.values())
    statuses = Counter(s.status_name for s in states)
    alarms = Counter(value_name(ALARM_KINDS, a.kind) for a in rec.alarms)
    seqs = [s.sequence for s in rec.states]
    return {
        "bag": str(rec.path),
        "namespace": rec.namespace,
        "reader": rec.reader,
        "files": rec.files,
        "complete": not rec.truncated,
        "truncated": rec.truncated,
        "notes": rec.notes,
        "topics": {t: {"type": ty, "messages": n} for t, (ty, n) in sorted(rec.topics.items())},
        "segments": len(rec.states),
        "first_sequence": min(seqs) if seqs else None,
        "last_sequence": max(seqs) if seqs else None,
        "t_start": rec.states[0].t_start if rec.states else None,
        "t_end": max(s.t_end for s in rec.states) if rec.states else None,
        "status_counts": dict(sorted(statuses.items())),
        "initial_configuration": initial_configuration(rec),
        "final_configuration": (rec.states[-1].configuration or None) if rec.states else None,
        "changes": len(standing),
        "changes_certified": sum(c.certified for c in standing),
        "changes_withdrawn": len(gone),
        "events": [{**c.as_dict(), "withdrawn": c in gone} for c in rec.changes],
        "withdrawals": [w.as_dict() for w in rec.withdrawals],
        "verdicts_withdrawn": sum(s.status == WITHDRAWN for s in states),
        "time_in_configuration": [
            {"configuration": k, "seconds": v, "fraction": v / span if span > 0 else 0.0}
            for k, v in sorted(total.items(), key=lambda kv: (kv[0] == NOT_CERTIFIED, -kv[1]))
        ],
        "timeline": [{"t_start": s.t0, "t_end": s.t1, "configuration": s.configuration, "status": s.status}
                     for s in stretches],
        "min_tension": _extreme(states, taut=True),
        "min_slack_margin": _extreme(states, taut=False),
        "per_cable": _per_cable(states),
        "alarm_counts": dict(sorted(alarms.items())),
        "alarms": [a.as_dict() for a in rec.alarms],
        "uncertain": uncertain_stretches(states),
        "near_taut": near_taut_stretches(states),
        "measurement_bounds": _bounds_dict(stream_bounds(rec.winch)),
        "sequences": {"winch_state": _sequence_accounting([w.sequence for w in rec.winch]),
                      "cable_state": _sequence_accounting(seqs)},
    }


def _bounds_dict(b: MeasurementBounds | None) -> dict[str, Any] | None:
    return None if b is None else {**b._asdict(), "text": b.describe()}


def _sequence_accounting(seqs: Sequence[int]) -> dict[str, Any] | None:
    """Distinct sequence numbers of one recorded stream against the range they span: what the
    bag lacks (a bag can be complete as a file and still miss messages).  A stream that restarted
    (sequence 0 again) is counted over the union of its runs."""
    if not seqs:
        return None
    distinct = set(seqs)
    lo, hi = min(distinct), max(distinct)
    return {"messages": len(seqs), "distinct": len(distinct), "first": lo, "last": hi,
            "missing": hi - lo + 1 - len(distinct), "repeated": len(seqs) - len(distinct)}


# --------------------------------------------------------------------------- text


def _when(d: dict[str, Any]) -> str:
    return f"segment {d['sequence']} [{d['t_start']:.6f}, {d['t_end']:.6f}] s, configuration {d['configuration']}"


def format_text(rec: Recording, summary: dict[str, Any], recert: dict[str, Any] | None = None) -> str:
    """The human-readable report."""
    s = summary
    out = _text_bag(s) + _text_changes(rec, s) + _text_extremes(s) + _text_alarms(s) + _text_stretches(s)
    if recert is not None:
        out.append("")
        out.append(format_recertify(recert))
    return "\n".join(out)


def _text_bag(s: dict[str, Any]) -> list[str]:
    """The report's head: the bag, its files and topics, the segments and sequences recorded."""
    out: list[str] = []
    state = "complete" if s["complete"] else "TRUNCATED"
    ns = f" robot namespace {s['namespace']}:" if s.get("namespace") is not None else ""
    out.append(f"Bag {s['bag']}:{ns} {len(s['files'])} file(s), {state}, read with {s['reader']}")
    for t in s["truncated"]:
        out.append(f"  truncated: {t}")
    if s["truncated"]:
        out.append("  (what follows is what the complete chunks hold; `bagio.recover` rewrites the files)")
    for n in s["notes"]:
        out.append(f"  note: {n}")
    ours = [(t, d) for t, d in s["topics"].items() if d["type"] in OUR_TYPES
            and (s.get("namespace") is None or topic_namespace(t) == s["namespace"])]
    out.append("Topics: " + ", ".join(f"{t} {d['messages']}" for t, d in ours))
    if s["segments"]:
        out.append(f"Segments: {s['segments']} CableStates (sequence {s['first_sequence']}..{s['last_sequence']}), "
                   f"t = {s['t_start']:.6f} .. {s['t_end']:.6f} s simulated; "
                   + ", ".join(f"{k} {v}" for k, v in s["status_counts"].items()))
    else:
        out.append("Segments: no CableState recorded")
    for topic, acc in s["sequences"].items():
        if acc is not None:
            miss = acc["missing"]
            out.append(f"Sequences on {topic}: {acc['distinct']} distinct of {acc['first']}..{acc['last']}, "
                       + (f"{miss} MISSING from the bag" if miss else "none missing")
                       + (f", {acc['repeated']} repeated (restarts or duplicates)" if acc["repeated"] else "")
                       + (f"; STARTS LATE: segments 0..{acc['first'] - 1} are not in the bag (recorded from "
                          "after the stream began)" if acc["first"] > 0 else ""))
    if s["measurement_bounds"] is not None:
        out.append(f"Measurement bounds (winch_state): {s['measurement_bounds']['text']}"
                   + ("; every certificate holds for every history within them" if s["measurement_bounds"]["bounded"]
                      else ""))
    return out


def _text_changes(rec: Recording, s: dict[str, Any]) -> list[str]:
    """The configuration changes: the table, one line each, and the withdrawals."""
    out: list[str] = []
    out.append("")
    out.append("Configuration changes (topic configuration_change):")
    out.append("")
    standing = [c for c, e in zip(rec.changes, s["events"]) if not e["withdrawn"]]
    out.append(configuration_table(s["initial_configuration"], [(c.t_lower, c.after) for c in standing]))
    out.append("")
    out.append(f"Number of changes: {s['changes']} ({s['changes_certified']} certified)"
               + (f"; {s['changes_withdrawn']} more WITHDRAWN (not counted)" if s["changes_withdrawn"] else ""))
    for c, e in zip(rec.changes, s["events"]):
        line = change_line(c.t_lower, c.t_upper, c.before, c.after, value_name(CAUSE_NAMES, c.cause), c.cable,
                           c.certified, c.reason, c.became_taut, c.became_slack)
        out.append(("  WITHDRAWN:" + line) if e["withdrawn"] else line)
    if s["withdrawals"]:
        out.append("")
        out.append(f"Withdrawn (topic withdrawal): {s['verdicts_withdrawn']} verdict(s), {s['changes_withdrawn']} "
                   "change(s); not certified (the next segment did not continue their data)")
        for w in s["withdrawals"][:50]:
            seqs = ",".join(str(q) for q in w["sequences"])
            changes = "; ".join(f"{c['from']} -> {c['to'] or '?'} in [{c['t_lower']:.9f}, {c['t_upper']:.9f}] s"
                                for c in w["changes"]) or "no change"
            out.append(f"  segment(s) {seqs} [{w['t_start']:.6f}, {w['t_end']:.6f}] s "
                       f"({'/'.join(w['statuses']) or '?'}), {changes}; revealed by segment {w['revealed_by']}: "
                       f"{w['reason']}")
    return out


def _text_extremes(s: dict[str, Any]) -> list[str]:
    """The time in each configuration and the smallest certified tension and slack margin."""
    out: list[str] = []
    out.append("")
    out.append("Time in each configuration:")
    for d in s["time_in_configuration"]:
        out.append(f"  {d['configuration']:<14} {d['seconds']:.7f} s  ({100 * d['fraction']:5.1f} %)")
    mt, mm = s["min_tension"], s["min_slack_margin"]
    out.append("")
    if mt is not None:
        out.append(f"Smallest certified tension (taut cable): {mt['value']:.4f} N (enclosure up to {mt['upper']:.4f}), "
                   f"cable {mt['cable']}, {_when(mt)}")
    else:
        out.append("Smallest certified tension: none (no FEASIBLE CableState)")
    if mm is not None:
        out.append(f"Smallest certified slack margin (slack cable): {mm['value']:.6g} m "
                   f"(enclosure up to {mm['upper']:.6g}), cable {mm['cable']}, {_when(mm)}")
    else:
        out.append("Smallest certified slack margin: none (no slack cable in a FEASIBLE CableState)")
    out.append("  per cable (min tension when taut N / min margin when slack m): " + ", ".join(
        f"{d['cable']}: {_fmt(d['min_tension'], '.1f')} / {_fmt(d['min_slack_margin'], '.3g')}"
        for d in s["per_cable"]))
    out.append("")
    return out


def _text_alarms(s: dict[str, Any]) -> list[str]:
    """The alarms recorded (the first 50)."""
    out: list[str] = []
    if s["alarms"]:
        out.append("Alarms (slack_alarm): " + ", ".join(f"{k} {v}" for k, v in s["alarm_counts"].items()))
        for a in s["alarms"][:50]:
            cables = ",".join(str(c) for c in a["cables"]) or "-"
            span = ""
            if a["kind"] in CHANGE_ALARMS and a["t_lower"] is not None:
                span = (f" in {format_enclosure(a['t_lower'], a['t_upper'])} s "
                        + ("certified" if a["certified"] else "NOT certified"))
            out.append(f"  t = {a['t']:.9f} s  {a['kind']} {a['severity']} cables {cables}{span}: {a['message']}")
        if len(s["alarms"]) > 50:
            out.append(f"  ... {len(s['alarms']) - 50} more (see --json / --csv)")
    else:
        out.append("Alarms (slack_alarm): none")
    return out


def _text_stretches(s: dict[str, Any]) -> list[str]:
    """The uncertain and the near-taut stretches."""
    out: list[str] = []
    if s["uncertain"]:
        out.append(f"Uncertain stretches (status not FEASIBLE): {len(s['uncertain'])}")
        for u in s["uncertain"]:
            sts = ", ".join(f"{k} {v}" for k, v in u["statuses"].items())
            out.append(f"  [{u['t_start']:.6f}, {u['t_end']:.6f}] s  segments {u['first_sequence']}.."
                       f"{u['last_sequence']} ({sts})")
            for r in u["reasons"]:
                out.append(f"      {r}")
    else:
        out.append("Uncertain stretches (status not FEASIBLE): none")
    if s["near_taut"]:
        n_seg = sum(u["segments"] for u in s["near_taut"])
        out.append(f"Near-taut stretches (status NEAR_TAUT, pose and tensions certified, the cables listed "
                   f"within the tolerance of taut): {len(s['near_taut'])} ({n_seg} segments)")
        for u in s["near_taut"][:50]:
            cables = ",".join(str(c) for c in u["near_taut_cables"]) or "-"
            out.append(f"  [{u['t_start']:.6f}, {u['t_end']:.6f}] s  segments {u['first_sequence']}.."
                       f"{u['last_sequence']}  {'/'.join(u['configurations'])}  cables {cables} within "
                       f"{u['tolerance']:.3g} m")
    else:
        out.append("Near-taut stretches (status NEAR_TAUT): none")
    return out


def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


# --------------------------------------------------------------------------- re-certification


def _segment(w: Winch) -> WinchSegment:
    return WinchSegment(sequence=w.sequence, start=w.start, duration=w.duration, time_constant=w.time_constant,
                        length=w.length.copy(), velocity=w.velocity.copy(), commanded=w.commanded.copy(),
                        **w.bounds)


def recertify(rec: Recording, case_file: str | None = None, initial: str | None = None,
              settings: Any = None, max_gap_states: int = 100) -> dict[str, Any]:
    """Run the recorded ``winch_state`` segments through the certifier again and compare.

    The tracker is built as the certifier node builds it (``runner.build`` of the case, then the
    initial configuration: ``initial``, else the recording's, else the case's).  Segments are fed
    in recording order through the same stream rules as in the node
    (:class:`cdpr_monitor.stream.StreamMonitor` with ``settings``, default
    :class:`~cdpr_monitor.stream.StreamSettings`, i.e. the node's default tolerances; at most
    ``max_gap_states`` GAP states per gap, as the node's parameter).  Segments after the last
    recorded CableState are not run (the certifier had not got there when the recording
    stopped).  Returns the differences (strings; none for a bag the suite recorded) and figures.
    """
    from . import runner  # (lazy: the compiled kernel, only for --recertify)

    try:
        case = params.load_case(case_file)
    except params.ParamsError as err:
        raise AnalysisError(str(err)) from None
    if not rec.winch:
        raise AnalysisError(f"{rec.path}: topic winch_state: no WinchState recorded, nothing to re-certify")
    setup = runner.build(case)
    tracker, model = setup.tracker, setup.model
    n = model.n_cables
    label = initial or initial_configuration(rec)
    if label:
        try:
            tracker.taut = params.parse_configuration(label, n)
        except params.ParamsError as err:
            raise AnalysisError(f"{rec.path}: initial configuration {label!r}: {err}") from None
    last_seq = max((s.sequence for s in rec.states), default=-1)
    todo = [w for w in rec.winch if w.sequence <= last_seq]  # in recording (reception) order
    skipped = len(rec.winch) - len(todo)
    mon = StreamMonitor(n, Plausibility.of_robot(case.robot), settings or StreamSettings())
    states: list[State] = []
    changes: list[Change] = []
    withdrawals: list[Withdrawn] = []
    last: SegmentReport | None = None  # the last segment given to the tracker
    t0 = time.perf_counter()
    for w in todo:
        seg = _segment(w)
        out = apply(mon.accept(seg), seg, tracker, last, max_gap_states)
        last = out.last
        if out.withdrawn is not None:
            withdrawals.append(withdrawn_of(out.withdrawn, n))
        states += [gap_state(*g) for g in out.gaps]
        if out.report is not None:
            changes += [change_of_event(ev, n) for ev in out.report.events]
            states.append(state_of_report(out.report, n))
    wall = time.perf_counter() - t0
    diffs = _compare(rec, states, changes) + _compare_withdrawals(rec.withdrawals, withdrawals)
    return {"case": case.name, "initial_configuration": label, "segments": len(todo), "skipped": skipped,
            "wall_seconds": wall, "recorded_states": len(rec.states), "recomputed_states": len(states),
            "recorded_events": len(rec.changes), "recomputed_events": len(changes),
            "events": [c.as_dict() for c in changes], "recorded_withdrawals": len(rec.withdrawals),
            "recomputed_withdrawals": len(withdrawals), "withdrawals": [x.as_dict() for x in withdrawals],
            "differences": diffs}


def _compare_withdrawals(recorded: Sequence[Withdrawn], mine: Sequence[Withdrawn]) -> list[str]:
    """Differences between the recorded and the recomputed withdrawals (in order)."""
    diffs = []
    for i, (a, b) in enumerate(zip(recorded, mine)):
        for f in ("sequences", "t_start", "t_end", "statuses", "revealed_by"):  # (reasons quote the stream checks)
            if not same_value(getattr(a, f), getattr(b, f)):
                diffs.append(f"withdrawal {i + 1} (segment(s) {a.sequences}): {f}: recorded "
                             f"{show_value(getattr(a, f))}, recomputed {show_value(getattr(b, f))}")
        if len(a.changes) != len(b.changes) or not all(same_change(x, y) for x, y in zip(a.changes, b.changes)):
            diffs.append(f"withdrawal {i + 1} (segment(s) {a.sequences}): changes: recorded "
                         f"{[c.as_dict() for c in a.changes]}, recomputed {[c.as_dict() for c in b.changes]}")
    for a in recorded[len(mine):]:
        diffs.append(f"withdrawal of segment(s) {a.sequences} recorded but not recomputed")
    for b in mine[len(recorded):]:
        diffs.append(f"withdrawal of segment(s) {b.sequences} recomputed but not recorded")
    return diffs


def _compare(rec: Recording, states: Sequence[State], changes: Sequence[Change]) -> list[str]:
    diffs: list[str] = []
    recorded: dict[int, list[State]] = {}
    for s in rec.states:
        recorded.setdefault(s.sequence, []).append(s)
    mine: dict[int, list[State]] = {}
    for s in states:
        mine.setdefault(s.sequence, []).append(s)
    for seq in sorted(set(recorded) | set(mine)):
        a, b = recorded.get(seq, []), mine.get(seq, [])
        if len(a) != len(b):
            diffs.append(f"segment {seq}: {len(a)} recorded CableState(s), {len(b)} recomputed"
                         + ("" if a or not b else " (its CableState is not in the bag)")
                         + ("" if b or not a else " (its WinchState is not in the bag)"))
        for x, y in zip(a, b):
            for f in STATE_FIELDS:
                u, v = getattr(x, f), getattr(y, f)
                if f == "reason" and x.status == Status.GAP and y.status == Status.GAP:
                    continue  # the node's GAP reasons quote its own stream checks
                if not same_value(u, v):
                    if f == "status":
                        u, v = value_name(STATUS_NAMES, u), value_name(STATUS_NAMES, v)
                    diffs.append(f"segment {seq}: {f}: recorded {show_value(u)}, recomputed {show_value(v)}")
    t_last = max((s.t_end for s in rec.states), default=math.inf)
    mine_events = [c for c in changes if c.t_lower <= t_last]
    for i, (rc, mc) in enumerate(zip(rec.changes, mine_events)):
        for f in CHANGE_FIELDS:
            if not same_value(getattr(rc, f), getattr(mc, f)):
                diffs.append(f"event {i + 1} ({rc.before} -> {rc.after}): {f}: recorded {show_value(getattr(rc, f))}, "
                             f"recomputed {show_value(getattr(mc, f))}")
    for ch in rec.changes[len(mine_events):]:
        diffs.append(f"event at {ch.t_lower!r} s ({ch.before} -> {ch.after}) recorded but not recomputed")
    for ch in mine_events[len(rec.changes):]:
        diffs.append(f"event at {ch.t_lower!r} s ({ch.before} -> {ch.after}) recomputed but not recorded")
    return diffs


def format_recertify(r: dict[str, Any]) -> str:
    """The text of a :func:`recertify` result: the counts compared and every difference."""
    lines = [f"Re-certification (case {r['case']}, initial configuration {r['initial_configuration']}): "
             f"{r['segments']} recorded WinchStates run through the tracker in {r['wall_seconds']:.1f} s; "
             f"{r['recomputed_states']} verdicts and {r['recomputed_events']} events recomputed, "
             f"{r['recorded_states']} and {r['recorded_events']} recorded"
             + (f"; {r['recomputed_withdrawals']} withdrawals recomputed, {r['recorded_withdrawals']} recorded"
                if r["recomputed_withdrawals"] or r["recorded_withdrawals"] else "")]
    if r["skipped"]:
        lines.append(f"  {r['skipped']} WinchStates after the last recorded CableState not run")
    if not r["differences"]:
        lines.append("  differences from the recorded verdicts and events: none")
    else:
        lines.append(f"  DIFFERENCES from the recorded verdicts and events: {len(r['differences'])}")
        lines += [f"    {d}" for d in r["differences"][:100]]
        if len(r["differences"]) > 100:
            lines.append(f"    ... {len(r['differences']) - 100} more (see --json)")
    return "\n".join(lines)


# --------------------------------------------------------------------------- CSV


def write_csv(rec: Recording, out: pathlib.Path) -> list[pathlib.Path]:
    """cable_state.csv, events.csv, alarms.csv in ``out``; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    n = max((s.tension_lo.size for s in rec.states), default=0)
    paths = [out / "cable_state.csv", out / "events.csv", out / "alarms.csv"]
    with open(paths[0], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sequence", "t_start", "t_end", "status", "configuration", "subdivisions",
                    "bounds_t_start", "bounds_t_end",
                    *[f"tension_lo_{k + 1}" for k in range(n)], *[f"tension_hi_{k + 1}" for k in range(n)],
                    *[f"margin_lo_{k + 1}" for k in range(n)], *[f"margin_hi_{k + 1}" for k in range(n)], "reason"])

        def cells(a: np.ndarray) -> list[str]:
            return [repr(float(a[k])) if k < a.size else "" for k in range(n)]

        for s in rec.states:
            w.writerow([s.sequence, repr(s.t_start), repr(s.t_end), s.status_name, s.configuration, s.subdivisions,
                        repr(s.bounds_t_start), repr(s.bounds_t_end), *cells(s.tension_lo), *cells(s.tension_hi),
                        *cells(s.margin_lo), *cells(s.margin_hi), s.reason])
    with open(paths[1], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_lower", "t_upper", "from", "to", "cause", "cable", "certified", "reason", "became_taut",
                    "became_slack"])
        for c in rec.changes:
            w.writerow([repr(c.t_lower), repr(c.t_upper), c.before, c.after, value_name(CAUSE_NAMES, c.cause),
                        c.cable, int(c.certified), c.reason, " ".join(str(k) for k in c.became_taut),
                        " ".join(str(k) for k in c.became_slack)])
    with open(paths[2], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "kind", "severity", "cables", "message", "t_lower", "t_upper", "certified"])
        for a in rec.alarms:
            w.writerow([repr(a.t), value_name(ALARM_KINDS, a.kind), value_name(SEVERITIES, a.severity),
                        " ".join(str(c) for c in a.cables), a.message, repr(a.t_lower), repr(a.t_upper),
                        int(a.certified)])
    return paths


def plot_bag(rec: Recording, out: pathlib.Path, t_max: float | None = None) -> list[pathlib.Path]:
    """The figures of the recording (:func:`cdpr_monitor.figures.plot_states`) in ``out``."""
    if not rec.states:
        raise AnalysisError(f"{rec.path}: topic cable_state: no CableState to plot")
    try:
        return plot_states(rec.states, rec.changes, out, rec.path.name, t_max, stream_bounds(rec.winch))
    except ValueError as err:
        raise AnalysisError(f"{rec.path}: --plots: {err}") from None


# --------------------------------------------------------------------------- CLI


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cdpr-monitor analyze",
        description="Analyse a bag recorded by the cdpr_monitor suite: configuration changes (the paper's "
        "table), time in each configuration, smallest certified tension and slack margin, alarms, "
        "uncertain stretches; optionally re-certify the recorded winch segments.",
        epilog="Several bags (or globs) with --recertify: a batch on dask.distributed, one row per bag "
        "(cdpr-monitor analyze --recertify BAG BAG ... --help lists its options; docs/batch.md).",
    )
    p.add_argument("bag", metavar="BAG", help="rosbag2 bag folder or single .mcap file")
    p.add_argument("--json", action="store_true", help="write one JSON object to stdout instead of text")
    p.add_argument("--plots", metavar="DIR", default=None, help="write PNG figures to DIR")
    p.add_argument("--plot-until", metavar="S", type=float, default=None, help="time span of the figures (s)")
    p.add_argument("--csv", metavar="DIR", default=None, help="write cable_state.csv, events.csv, alarms.csv to DIR")
    p.add_argument("--recertify", action="store_true",
                   help="run the recorded winch_state through the certifier again and report every difference "
                   "from the recorded verdicts and events (exit code 1 if there is one)")
    p.add_argument("--params", metavar="CASE.yaml", default=None,
                   help="case file of the robot and tracker for --recertify (default params/paper_case.yaml)")
    p.add_argument("--initial", metavar="LABEL", default=None,
                   help="initial configuration for --recertify (default: the recording's first CableState)")
    p.add_argument("--namespace", metavar="NS", default=None,
                   help="analyse only the robot of this namespace (e.g. /robot1; / for topics without one); "
                   "default: every robot namespace of the bag, one report each")
    return p


def analyze(args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    """Run the analysis of the parsed arguments; returns the JSON object and the text report.
    A bag of several robot namespaces (and no ``--namespace``) gives one report per namespace:
    ``{"namespaces": [...], "reports": {ns: report}, "truncated": [...]}`` and the reports' texts
    one after the other."""
    namespace = getattr(args, "namespace", None)
    rec = read_bag(args.bag, namespace)
    spaces = robot_namespaces(rec.topics)
    if namespace is None and len(spaces) > 1:
        reports: dict[str, dict[str, Any]] = {}
        texts = [f"Bag {rec.path}: {len(spaces)} robot namespaces ({', '.join(spaces)}): one report each"]
        for ns in spaces:
            sub = argparse.Namespace(**{**vars(args), "namespace": ns})
            folder = ns.strip("/").replace("/", "_") or "_root"
            for key in ("csv", "plots"):
                if getattr(args, key, None) is not None:
                    setattr(sub, key, str(pathlib.Path(getattr(args, key)) / folder))
            reports[ns], text = analyze(sub)
            texts.append(f"\n=== robot namespace {ns} ===\n{text}")
        diffs = [d for r in reports.values() for d in (r.get("recertify") or {}).get("differences", [])]
        combined: dict[str, Any] = {"bag": str(rec.path), "namespaces": spaces, "reports": reports,
                                    "truncated": rec.truncated}
        if args.recertify:
            combined["recertify"] = {"differences": diffs}
        return combined, "\n".join(texts)
    summary = summarize(rec)
    recert = recertify(rec, args.params, args.initial) if args.recertify else None
    if recert is not None:
        summary["recertify"] = recert
    try:
        if args.csv is not None:
            summary["csv"] = [str(p) for p in write_csv(rec, pathlib.Path(args.csv))]
        if args.plots is not None:
            summary["plots"] = [str(p) for p in plot_bag(rec, pathlib.Path(args.plots), args.plot_until)]
    except OSError as err:
        raise AnalysisError(f"{err.filename or ''}: cannot write: {err.strerror or err}") from None
    text = format_text(rec, summary, recert)
    for key in ("csv", "plots"):
        if key in summary:
            text += f"\nWrote {key}: " + ", ".join(summary[key])
    return summary, text


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def main(argv: Sequence[str] | None = None) -> int:
    """``cdpr-monitor analyze`` (``argv`` without the command name).  Exit codes: 0 done, 1
    ``--recertify`` found differences, 2 bad arguments or not an analysable bag."""
    parser = build_parser()
    args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        summary, text = analyze(args)
    except AnalysisError as err:
        print(f"cdpr-monitor analyze: error: {err}", file=sys.stderr)
        return 2
    try:
        if args.json:
            json.dump(summary, sys.stdout, indent=2, default=_json_default)
            print()
        else:
            print(text)
        sys.stdout.flush()
    except BrokenPipeError:  # `... | head`: the reader is gone, not an error of the analysis
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    if summary["truncated"]:
        print(f"cdpr-monitor analyze: warning: {args.bag} is truncated (a file has no summary/footer); "
              "analysed what it holds", file=sys.stderr)
    recert = summary.get("recertify")
    return 1 if recert is not None and recert["differences"] else 0


if __name__ == "__main__":
    sys.exit(main())
