"""Alarms by cable (issue 20, item 1): every configuration change names the cables that became
taut and slack, and every cable that leaves the taut set raises a CABLE_BECAME_SLACK alarm naming
it with the change's enclosure and certified flag (one CABLE_BECAME_TAUT INFO per cable that
joins it).

The unit part checks the one field mapping (``analysis.change_of_event`` / ``changed_cables``) and
the certifier's alarms for hand-made events; the end-to-end part runs the 20 s circle with one
process per node (``cdpr-run certifier``, ``cdpr-run winch_sim`` under flow control) and, as the
alarm subscriber, the Python block of docs/nodes.md "Subscribing to slack alarms" verbatim in its
own process, and compares what it printed with the library's tracker run.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from cdpr_monitor import analysis, params, runner
from cdpr_monitor.params import configuration_label
from cdpr_monitor.tracker import Cause, ConfigurationChange, Successor
from cdpr_msgs.msg import ConfigurationChange as ChangeMsg
from cdpr_msgs.msg import SlackAlarm
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

REPO = Path(__file__).resolve().parents[2]

C345678 = (2, 3, 4, 5, 6, 7)
C235678 = (1, 2, 4, 5, 6, 7)


def _docs_snippet() -> str:
    """The Python block of docs/nodes.md under "Subscribing to slack alarms"."""
    text = (REPO / "docs" / "nodes.md").read_text()
    section = text.split("### Subscribing to slack alarms", 1)[1]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m is not None, "no python block under 'Subscribing to slack alarms' in docs/nodes.md"
    return m.group(1)


def test_readme_snippet_is_the_docs_snippet() -> None:
    """README's alarm subscriber is the block the end-to-end test below runs."""
    readme = (REPO / "README.md").read_text().split("To watch the slack alarms", 1)[1]
    m = re.search(r"```python\n(.*?)```", readme, re.S)
    assert m is not None and m.group(1) == _docs_snippet()


LINE = re.compile(r"^(\w+) (\w+) \[([\d, ]*)\] \[(\S+), (\S+)\] s (certified|not certified) (.*)$")


def _parse(out: str) -> list[tuple[str, str, tuple[int, ...], float, float, bool, str]]:
    alarms = []
    for line in out.splitlines():
        m = LINE.match(line)
        if m:
            cables = tuple(int(c) for c in m.group(3).split(",") if c.strip())
            alarms.append((m.group(1), m.group(2), cables, float(m.group(4)), float(m.group(5)),
                           m.group(6) == "certified", m.group(7)))
    return alarms


# --------------------------------------------------------------------------- the field mapping


def _moved(f: analysis.Change) -> tuple[tuple[int, ...], tuple[int, ...]]:
    return f.became_taut, f.became_slack


def test_changed_cables_of_each_kind_of_change() -> None:
    """345678 -> 235678 (cause CABLE_BECAME_TAUT of cable 2): cable 2 taut, cable 4 slack; a
    tension reaching zero; a QUASI_STATIC_END (after unknown): only the cause's cable; REACQUIRED
    and simultaneous changes: nothing."""
    n = 8
    ev = ConfigurationChange(0.1, 0.2, C345678, C235678, Cause.CABLE_BECAME_TAUT, 1, True, "")
    f = analysis.change_of_event(ev, n)
    assert (f.became_taut, f.became_slack, f.cable) == ((2,), (4,), 2)
    c5 = (2, 4, 5, 6, 7)
    ev = ConfigurationChange(0.1, 0.2, C345678, c5, Cause.TENSION_REACHED_ZERO, 3, True, "")
    assert _moved(analysis.change_of_event(ev, n)) == ((), (4,))
    ev = ConfigurationChange(0.1, 0.2, C345678, (), Cause.QUASI_STATIC_END, 3, True, "", Successor.NO_QUASI_STATIC)
    assert _moved(analysis.change_of_event(ev, n)) == ((), (4,))
    ev = ConfigurationChange(0.1, 0.2, C345678, (), Cause.QUASI_STATIC_END, 0, True, "", Successor.NO_QUASI_STATIC)
    assert _moved(analysis.change_of_event(ev, n)) == ((1,), ())
    ev = ConfigurationChange(0.1, 0.1, (), C345678, Cause.REACQUIRED, -1, True, "")
    assert _moved(analysis.change_of_event(ev, n)) == ((), ())
    ev = ConfigurationChange(0.1, 0.2, C345678, (), Cause.UNKNOWN, -1, False, "", Successor.SIMULTANEOUS)
    assert _moved(analysis.change_of_event(ev, n)) == ((), ())


def test_message_and_analysis_carry_the_cables(tmp_path: Path) -> None:
    """The node's message (common.change_msg), the bag record read back (Change.from_msg), the
    text line and the CSV name both cables."""
    from cdpr_monitor.nodes import common
    from cdpr_monitor.report import change_line

    ev = ConfigurationChange(0.0934045019, 0.0934045036, C345678, C235678, Cause.CABLE_BECAME_TAUT, 1, True, "")
    msg = common.change_msg(ev, 8)
    assert (list(msg.cables_taut), list(msg.cables_slack)) == ([2], [4])
    rec = analysis.Change.from_msg(msg)
    assert rec == analysis.change_of_event(ev, 8)
    line = change_line(rec.t_lower, rec.t_upper, rec.before, rec.after, "CABLE_BECAME_TAUT", rec.cable,
                       rec.certified, rec.reason, rec.became_taut, rec.became_slack)
    assert "345678 -> 235678  (cable 2 became taut, cable 4 became slack; cause: cable became taut, cable 2)" in line
    assert rec.as_dict()["became_slack"] == [4]
    assert ChangeMsg.get_fields_and_field_types()["cables_slack"] == "sequence<uint8>"
    fields = SlackAlarm.get_fields_and_field_types()
    assert (fields["t_lower"], fields["t_upper"], fields["certified"]) == ("double", "double", "boolean")
    assert SlackAlarm.CABLE_BECAME_SLACK == SlackAlarm.UNEXPECTED_SLACK == 0
    assert analysis.ALARM_KINDS[SlackAlarm.CABLE_BECAME_TAUT] == "CABLE_BECAME_TAUT"


@pytest.mark.ros
def test_certifier_alarm_per_cable_and_severity(suite: Suite) -> None:
    """The certifier's alarms for hand-made changes: 345678 -> 235678 (WARN for cable 4, INFO for
    cable 2), an uncertified 6 -> 5 change (ERROR: fewer than 6 stay taut, certified False), a
    QUASI_STATIC_END whose cause cable was taut (ERROR) and a REACQUIRED one (no per-cable alarm);
    each with the change's enclosure."""
    from cdpr_monitor.nodes.certifier import Certifier
    from cdpr_monitor.tracker import SegmentReport
    from cdpr_monitor.verdict import Status

    listener = suite.add(Listener)
    certifier = suite.add(Certifier)
    suite.start()
    wait_for(lambda: certifier.alarm_pub.get_subscription_count() >= 1, 30.0, "matching")
    c5 = (1, 2, 4, 5, 6)
    events = [
        ConfigurationChange(0.0934, 0.0935, C345678, C235678, Cause.CABLE_BECAME_TAUT, 1, True, ""),
        ConfigurationChange(0.1, 0.11, C235678, c5, Cause.TENSION_REACHED_ZERO, 7, False, "successor ambiguous",
                            Successor.AMBIGUOUS),
        ConfigurationChange(0.2, 0.21, c5, (), Cause.QUASI_STATIC_END, 4, True, "no quasi-static successor",
                            Successor.NO_QUASI_STATIC),
        ConfigurationChange(0.3, 0.3, (), C345678, Cause.REACQUIRED, -1, True, "re-acquired"),
    ]
    for k, ev in enumerate(events):
        certifier._publish_report(SegmentReport(k, 0.0, 0.001, Status.UNCERTAIN, None, None, (ev,), 1, ""))
    wait_for(lambda: len(listener.changes) >= 4, 30.0, "the changes")
    # every alarm of the four changes (the per-cable ones of QUASI_STATIC_END follow its QUASI_STATIC_LOST)
    wait_for(lambda: sum(a.kind == SlackAlarm.QUASI_STATIC_LOST for a in listener.alarms) >= 1
             and sum(a.kind in (SlackAlarm.CABLE_BECAME_SLACK, SlackAlarm.CABLE_BECAME_TAUT)
                     for a in listener.alarms) >= 4, 30.0, "the alarms")
    per_cable = [(a.kind, a.severity, list(a.cables), a.t_lower, a.t_upper, a.certified) for a in listener.alarms
                 if a.kind in (SlackAlarm.CABLE_BECAME_SLACK, SlackAlarm.CABLE_BECAME_TAUT)]
    slack, taut, warn, error, info = (SlackAlarm.CABLE_BECAME_SLACK, SlackAlarm.CABLE_BECAME_TAUT, SlackAlarm.WARN,
                                      SlackAlarm.ERROR, SlackAlarm.INFO)
    assert per_cable == [
        (slack, warn, [4], 0.0934, 0.0935, True), (taut, info, [2], 0.0934, 0.0935, True),
        (slack, error, [8], 0.1, 0.11, False),
        (slack, error, [5], 0.2, 0.21, True),
    ]
    assert [(list(c.cables_taut), list(c.cables_slack)) for c in listener.changes] == [
        ([2], [4]), ([], [8]), ([], [5]), ([], [])]
    qs = next(a for a in listener.alarms if a.kind == SlackAlarm.QUASI_STATIC_LOST)
    assert (qs.t_lower, qs.t_upper, qs.certified) == (0.2, 0.21, True)


# --------------------------------------------------------------------------- end to end, 20 s circle


@pytest.mark.ros
@pytest.mark.slow
def test_circle_20s_one_slack_alarm_per_cable_that_left(tmp_path: Path, venv_dir: Path) -> None:
    """The 20 s circle, one process per node, the docs' subscriber: 11 changes, one
    CABLE_BECAME_SLACK per cable that left the taut set (right cable, the library's enclosure,
    which contains the change), one CABLE_BECAME_TAUT per cable that joined it, none else."""
    duration = 20.0
    offline = runner.run_case(params.load_case(), duration)
    expected_slack, expected_taut = [], []
    for ev in offline.events:
        f = analysis.change_of_event(ev, 8)
        expected_slack += [(c, f.t_lower, f.t_upper, f.certified) for c in f.became_slack]
        expected_taut += [(c, f.t_lower, f.t_upper, f.certified) for c in f.became_taut]
    assert len(offline.events) == 11 and len(expected_slack) == 11 and all(e[3] for e in expected_slack)
    n_segments = round(duration / 0.001)

    script = tmp_path / "alarms.py"
    script.write_text(_docs_snippet())
    env = dict(os.environ)
    logs = {name: open(tmp_path / f"{name}.log", "w") for name in ("certifier", "winch_sim", "alarms")}  # noqa: SIM115
    run = str(venv_dir / "bin" / "cdpr-run")
    procs: dict[str, subprocess.Popen[bytes]] = {}
    suite = Suite()
    try:
        listener = suite.add(Listener)
        suite.start()
        procs["alarms"] = subprocess.Popen([sys.executable, str(script)], stdout=logs["alarms"],
                                           stderr=subprocess.STDOUT, env=env)
        procs["certifier"] = subprocess.Popen([run, "certifier"], stdout=logs["certifier"],
                                              stderr=subprocess.STDOUT, env=env)
        # flow control (rate 0): as fast as the certifier acknowledges, whatever the machine's load
        procs["winch_sim"] = subprocess.Popen(
            [run, "winch_sim", "--ros-args", "-p", f"duration:={duration}", "-p", "rate:=0.0",
             "-p", "wait_for_recorder:=false"],
            stdout=logs["winch_sim"], stderr=subprocess.STDOUT, env=env)

        def alive() -> None:
            for name, p in procs.items():
                assert p.poll() is None, f"{name} exited:\n{(tmp_path / f'{name}.log').read_text()}"

        def done() -> bool:  # from /diagnostics: the Listener's own cable_state may miss some under load
            alive()
            values = [kv for d in listener.diagnostics[-1:] for st in d.status for kv in st.values]
            return any(kv.key == "segments_processed" and int(kv.value) >= n_segments for kv in values)

        wait_for(done, 900.0, "the certifier's CableState of the last segment")

        def printed() -> list[tuple[str, str, tuple[int, ...], float, float, bool, str]]:
            return [a for a in _parse((tmp_path / "alarms.log").read_text()) if a[0].startswith("CABLE_BECAME")]

        wait_for(lambda: len(printed()) >= len(expected_slack) + len(expected_taut), 60.0,
                 "the docs' subscriber to print the per-cable alarms")
        wait_for(lambda: len(listener.changes) >= len(offline.events), 60.0, "the configuration changes")
    finally:
        for name in ("winch_sim", "certifier", "alarms"):
            p = procs.get(name)
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for f in logs.values():
            f.close()
        suite.close()
    assert procs["alarms"].returncode == 0, (tmp_path / "alarms.log").read_text()  # Ctrl-C: a clean exit

    # the changes: 11, each naming the cables that became taut and slack as the library does
    got = [(m.configuration_before, m.configuration_after, list(m.cables_taut), list(m.cables_slack))
           for m in listener.changes]
    want = [(configuration_label(ev.before), configuration_label(ev.after), list(f.became_taut), list(f.became_slack))
            for ev in offline.events for f in [analysis.change_of_event(ev, 8)]]
    assert got == want
    assert got[0] == ("345678", "235678", [2], [4])

    alarms = _parse((tmp_path / "alarms.log").read_text())
    slack = [(a[2][0], a[3], a[4], a[5]) for a in alarms if a[0] == "CABLE_BECAME_SLACK"]
    taut = [(a[2][0], a[3], a[4], a[5]) for a in alarms if a[0] == "CABLE_BECAME_TAUT"]
    assert all(len(a[2]) == 1 for a in alarms if a[0].startswith("CABLE_BECAME")), alarms
    print(f"\n[test_cable_alarms] 20 s circle: {len(listener.changes)} changes, {len(slack)} CABLE_BECAME_SLACK "
          f"alarms, {len(taut)} CABLE_BECAME_TAUT; first slack alarm: cable {slack[0][0]} in "
          f"[{slack[0][1]!r}, {slack[0][2]!r}] s")
    # one per cable that left, the right cable, the library's certified enclosure (which contains
    # the change: test_soundness checks the brackets against the 50-digit oracle), none false
    assert slack == expected_slack
    assert taut == expected_taut
    for a in alarms:
        if a[0] == "CABLE_BECAME_SLACK":
            assert a[1] == "WARN", a  # 6 cables stay taut at every change of the circle
            assert math.isfinite(a[3]) and a[3] <= a[4]
            assert f"cable {a[2][0]} became slack" in a[6], a
    # the enclosures contain the change: the independent 50-digit event time (test/oracles, as
    # test_soundness computes it) of every change of the first 0.2 s lies in its slack alarm's
    import mpmath

    from helpers.soundness import mp_event as _mp_event
    from oracles.mp_reference import load_robot_yaml

    short = runner.run_case(params.load_case(), 0.2, keep=True)
    robot = load_robot_yaml(REPO / "params" / "cogiro.yaml")
    checked = 0
    for ev in short.events:
        k, t_local, _ = _mp_event(short, robot, ev)
        with mpmath.workdps(50):
            t = mpmath.mpf(short.segments[k].start) + t_local
            for cable, lo, hi, _ in slack:
                if (lo, hi) == (ev.t_lower, ev.t_upper):
                    assert mpmath.mpf(lo) <= t <= mpmath.mpf(hi), (cable, lo, hi, mpmath.nstr(t, 20))
                    checked += 1
    assert checked == len(short.events) == 4
