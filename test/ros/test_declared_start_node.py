"""The certifier's declared start and work bound as a subscriber sees them (issue 19, items 1, 5).

* ``initial_configuration: '145678'`` on the paper's circle (the truth is 345678; cable 3's
  margin is -0.047 m at t = 0): nothing is published in 145678's name (no change from it, no
  CableState with it, /diagnostics ``configuration: unknown`` before the first segment), an
  ERROR DATA_FAULT alarm names cable 3 and its margin, the certifier acquires 345678 at t = 0.
* A tracker file with ``max_certifications: 4``: the segments that reach the bound are counted
  in /diagnostics with the last one's sequence number.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from rclpy.parameter import Parameter

from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.nodes.winch_sim import WinchSim
from cdpr_msgs.msg import CableState, ConfigurationChange, SlackAlarm
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros

PARAMS = Path(__file__).resolve().parents[2] / "params"


def _values(listener: Listener) -> dict[str, str]:
    return {kv.key: kv.value for kv in listener.diagnostics[-1].status[0].values}


def _sim(suite: Suite, duration: float) -> WinchSim:
    return suite.add(WinchSim, parameter_overrides=[
        Parameter("duration", value=duration), Parameter("wait_for_subscribers", value=1),
        Parameter("start_delay", value=0.3), Parameter("wait_for_recorder", value=False),
    ])


def test_wrong_declared_start_is_refused_with_an_alarm(suite: Suite) -> None:
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[
        Parameter("initial_configuration", value="145678"), Parameter("diagnostics_period", value=0.1)])
    before = {kv.key: kv.value for kv in certifier.diagnostics().status[0].values}
    assert before["configuration"] == "unknown"
    assert before["declared_start"] == "145678 declared, not yet certified"
    sim = _sim(suite, 0.02)
    suite.start()
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "the certifier to catch up")
    wait_for(lambda: len(listener.states) >= sim.total, 10.0, "every CableState")
    wait_for(lambda: any(a.kind == SlackAlarm.DATA_FAULT for a in listener.alarms), 10.0, "the alarm")
    alarm = next(a for a in listener.alarms if a.kind == SlackAlarm.DATA_FAULT)
    assert alarm.severity == SlackAlarm.ERROR and list(alarm.cables) == [3] and alarm.t == 0.0
    assert alarm.message.startswith(
        "declared configuration 145678 refused at t = 0 s: cable 3's slack margin is [-0.04")
    assert all(s.configuration != "145678" for s in listener.states)
    assert all(s.status == CableState.FEASIBLE and s.configuration == "345678" for s in listener.states)
    wait_for(lambda: len(listener.changes) >= 1, 10.0, "the REACQUIRED change")
    assert all(c.configuration_before != "145678" for c in listener.changes)
    first = listener.changes[0]
    assert first.cause == ConfigurationChange.REACQUIRED and first.configuration_after == "345678"
    assert "refused" in first.reason
    n = len(listener.diagnostics)
    wait_for(lambda: len(listener.diagnostics) > n, 10.0, "diagnostics after the run")
    values = _values(listener)
    assert values["configuration"] == "345678" and "refused" in values["declared_start"]
    assert "cable 3" in values["last_fault"] and values["faults"] == "1" and certifier.faults == 1


def test_work_bound_segments_in_diagnostics(suite: Suite, tmp_path: Path) -> None:
    text = (PARAMS / "tracker.yaml").read_text()
    small, n_sub = re.subn(r"max_certifications: \d+", "max_certifications: 4", text)
    assert n_sub == 1
    (tmp_path / "tracker.yaml").write_text(small)
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[
        Parameter("tracker_file", value=str(tmp_path / "tracker.yaml")), Parameter("diagnostics_period", value=0.1)])
    sim = _sim(suite, 0.1)
    suite.start()
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "the certifier to catch up")
    wait_for(lambda: len(listener.states) >= sim.total, 10.0, "every CableState")
    hit = [s for s in listener.states if "work bound of 4 certifications reached" in s.reason]
    assert hit
    n = len(listener.diagnostics)
    wait_for(lambda: len(listener.diagnostics) > n, 10.0, "diagnostics after the run")
    values = _values(listener)
    assert int(values["work_bound_segments"]) == len(hit)
    assert int(values["work_bound_last_sequence"]) == hit[-1].sequence
    assert float(values["work_bound_last_t_end_s"]) == pytest.approx(hit[-1].t_end, abs=1e-9)
