"""Withdrawal end to end (issue 19, item 2), over real loopback DDS: a glitched stream published
to a certifier, recorded, analysed.

The paper case's first 0.12 s with two plausible faults: cable 4 commanded 9.9 m/s over segment
92 (below max_cable_speed 10: segment 92 is certified on its own data, in a configuration the
truth does not have, with a certified change), and -0.9 mm on cable 2's start length at segment
110 (below the old length_tolerance of 1 mm).  The certifier publishes segment 92's verdict
without waiting (latency), then withdraws it and its change when 93 arrives (a
``cdpr_msgs/Withdrawal`` on ``withdrawal``, RELIABLE + TRANSIENT_LOCAL, and a DATA_FAULT ERROR);
segment 110 is a DATA_FAULT and a GAP, and 109's verdict is withdrawn.  A subscriber that comes
after the run still gets both withdrawals; ``cdpr-monitor analyze`` of the recorded bag reports
the withdrawn verdicts and change as withdrawn (not certified, not in the table), and
``--recertify`` recomputes the same withdrawals.  Checked against the independent truth (the
offline run of the un-glitched stream): every verdict and certified change left standing is the
truth's.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from cdpr_monitor import analysis, params, runner
from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.nodes.recorder import Recorder
from cdpr_msgs.msg import CableState, SlackAlarm, WinchState, Withdrawal
from helpers.ros import Listener, Suite
from helpers.waiting import settle, wait_for

pytestmark = pytest.mark.ros

VELOCITY_AT, LENGTH_AT = 92, 110
DURATION = 0.12


class Feeder(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_withdrawal_feeder", **kwargs)
        self.pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())


class Withdrawals(Node):
    """Keeps every Withdrawal (TRANSIENT_LOCAL: also those published before it subscribed)."""

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.got: list[Withdrawal] = []
        self.create_subscription(Withdrawal, common.TOPIC_WITHDRAWAL, self.got.append, common.latched_qos(1000))


def _glitched() -> tuple[list[WinchState], runner.RunResult]:
    case = params.load_case()
    setup = runner.build(case)
    per = setup.controller.inner_per_outer
    msgs = [common.winch_state_msg(s, per) for s in setup.controller.segments(DURATION)]
    cmd = list(msgs[VELOCITY_AT].commanded_velocity)
    cmd[3] = 9.9
    msgs[VELOCITY_AT].commanded_velocity = cmd
    length = list(msgs[LENGTH_AT].length)
    length[1] -= 0.9e-3
    msgs[LENGTH_AT].length = length
    return msgs, runner.run_case(case, DURATION, keep=True)


def test_glitched_stream_is_withdrawn_end_to_end(suite: Suite, tmp_path: Path) -> None:
    bag = tmp_path / "withdrawn"
    recorder = suite.add(Recorder, parameter_overrides=[Parameter("output", value=str(bag))])
    listener = suite.add(Listener)
    early = suite.add(Withdrawals, name="test_withdrawals_early")
    certifier = suite.add(Certifier, parameter_overrides=[Parameter("diagnostics_period", value=0.1)])
    feeder = suite.add(Feeder)
    suite.start()
    pubs = (feeder.pub, certifier.state_pub, certifier.alarm_pub, certifier.change_pub, certifier.withdrawal_pub)
    wait_for(lambda: all(p.get_subscription_count() >= 2 for p in pubs), 30.0, "matching")
    msgs, truth = _glitched()
    for m in msgs:
        feeder.pub.publish(m)
    wait_for(lambda: certifier.received >= len(msgs) and certifier.idle, 240.0, "the certifier")
    wait_for(lambda: len(listener.states) >= len(msgs) and len(early.got) >= 2, 30.0, "the states and withdrawals")
    settle(lambda: (len(listener.states), len(listener.alarms), len(early.got)), what="the outputs")

    # the withdrawals: 92 (a certified change with it) revealed by 93, 109 revealed by 110
    by_seq = {s.sequence: s for s in listener.states}
    assert [(list(w.sequences), w.revealed_by) for w in early.got] == [([VELOCITY_AT], VELOCITY_AT + 1),
                                                                       ([LENGTH_AT - 1], LENGTH_AT)]
    w92 = early.got[0]
    published92 = by_seq[VELOCITY_AT]
    assert published92.status == CableState.FEASIBLE and published92.configuration == "235678"  # false, published
    assert list(w92.statuses) == [CableState.FEASIBLE] and (w92.t_start, w92.t_end) == (published92.t_start,
                                                                                        published92.t_end)
    assert len(w92.changes) == 1 and w92.changes[0].certified and w92.changes[0].configuration_after == "235678"
    assert any(c.t_lower == w92.changes[0].t_lower for c in listener.changes)  # it had been published
    assert "cable 4" in w92.reason
    assert by_seq[VELOCITY_AT + 1].status == CableState.GAP and by_seq[LENGTH_AT].status == CableState.GAP
    assert "length of cable 2" in by_seq[LENGTH_AT].reason
    faults = [a for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT and a.severity == SlackAlarm.ERROR]
    assert any(f"segment {VELOCITY_AT}'s verdict" in a.message and "withdrawn" in a.message for a in faults)
    assert any(f"segment {LENGTH_AT}: length of cable 2" in a.message for a in faults)
    assert not any("QUASI_STATIC" in c.reason or c.cause == c.QUASI_STATIC_END for c in listener.changes)
    wait_for(lambda: any(kv.key == "verdicts_withdrawn" and kv.value == "2" for d in listener.diagnostics
                         for st in d.status for kv in st.values), 10.0, "diagnostics verdicts_withdrawn")

    # what stands is the truth's
    withdrawn = {VELOCITY_AT, LENGTH_AT - 1}
    for s in listener.states:
        if s.status == CableState.FEASIBLE and s.sequence not in withdrawn:
            assert s.configuration == params.configuration_label(truth.reports[s.sequence].taut), s.sequence
    true = [(params.configuration_label(ev.before), params.configuration_label(ev.after), ev.t_lower, ev.t_upper)
            for r in truth.reports for ev in r.events if ev.before and ev.after]
    for c in listener.changes:
        if c.certified and c.configuration_before and not any(c.t_lower == x.t_lower for x in w92.changes):
            assert any((c.configuration_before, c.configuration_after) == t[:2] and c.t_lower <= t[3]
                       and t[2] <= c.t_upper for t in true), (c.configuration_before, c.configuration_after)

    # a subscriber that comes later still gets both (TRANSIENT_LOCAL)
    late = suite.add(Withdrawals, name="test_withdrawals_late")
    wait_for(lambda: len(late.got) >= 2, 30.0, "the late subscriber's withdrawals")
    assert [list(w.sequences) for w in late.got] == [[VELOCITY_AT], [LENGTH_AT - 1]]

    # the bag: withdrawn reported as withdrawn, --recertify recomputes them
    wait_for(lambda: recorder.counts.get("/withdrawal", 0) >= 2
             and recorder.counts.get("/cable_state", 0) >= len(msgs), 30.0, "the recorder")
    recorder.close()
    rec = analysis.read_bag(bag)
    summary = analysis.summarize(rec)
    assert summary["verdicts_withdrawn"] == 2 and summary["changes_withdrawn"] == 1
    assert summary["status_counts"]["WITHDRAWN"] == 2
    gone = [e for e in summary["events"] if e["withdrawn"]]
    assert len(gone) == 1 and gone[0]["to"] == "235678"
    assert summary["changes_certified"] == sum(c.certified for c in listener.changes) - 1
    text = analysis.format_text(rec, summary)
    assert "WITHDRAWN" in text and "Withdrawn (topic withdrawal): 2 verdict(s), 1 change(s)" in text
    table = text.split("Configuration changes")[1].split("Number of changes")[0]
    assert f"{w92.changes[0].t_lower:.7f}" not in table  # the paper's table: only the changes that stand
    assert f"{listener.changes[-1].t_lower:.7f}" in table
    recert = analysis.recertify(rec)
    assert recert["differences"] == [] and recert["recomputed_withdrawals"] == 2
