"""The certifier as a managed (lifecycle) node: ``cdpr-run certifier`` in its own process,
driven from this one through the standard lifecycle services (``/certifier/change_state``,
``/certifier/get_state``).  With ``autostart`` false it certifies nothing until configured and
activated, and what arrives meanwhile is counted and reported; deactivated it stops and says
so; with the default (``autostart`` true) it certifies at once.  Every wait is on a condition
(with a generous timeout that only bounds a failure), not a sleep.
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.node import Node

from cdpr_monitor import params, runner
from cdpr_monitor.nodes import common
from cdpr_msgs.msg import CableState, SlackAlarm, WinchState
from helpers.procs import stop_piped as stop
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros

START = 180.0  # s: bounds the start of a certifier process on a loaded machine (kernel loaded)
WAIT = 60.0  # s: bounds any other condition


class Controller(Node):
    """Publishes WinchState (stream QoS), as a user's controller."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("my_controller", **kwargs)
        self.pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())


class LifecycleClient(Node):
    """A client of the certifier's lifecycle services, as a lifecycle manager (nav2's) is."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("test_lifecycle_client", **kwargs)
        self.change = self.create_client(ChangeState, "/certifier/change_state")
        self.get = self.create_client(GetState, "/certifier/get_state")

    def ready(self) -> bool:
        return bool(self.change.service_is_ready() and self.get.service_is_ready())

    def state(self) -> str:
        future = self.get.call_async(GetState.Request())
        wait_for(future.done, WAIT, "get_state's answer")
        return str(future.result().current_state.label)

    def transition(self, transition_id: int) -> bool:
        request = ChangeState.Request()
        request.transition.id = transition_id
        future = self.change.call_async(request)
        wait_for(future.done, START, f"change_state {transition_id}'s answer")  # configure loads the kernel
        return bool(future.result().success)


def certifier_process(venv_dir: Path, *params_: str) -> subprocess.Popen[str]:
    args = [str(venv_dir / "bin" / "cdpr-run"), "certifier", "--ros-args", "-p", "diagnostics_period:=0.1",
            "-p", "stall_timeout:=0.0"]
    for p in params_:
        args += ["-p", p]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))


def segments(duration: float) -> list[WinchState]:
    setup = runner.build(params.load_case())
    return [common.winch_state_msg(s, setup.controller.inner_per_outer) for s in setup.controller.segments(duration)]


def latest(listener: Listener, key: str) -> str | None:
    """The last value of ``key`` in the certifier's diagnostics heard so far."""
    for d in reversed(list(listener.diagnostics)):
        for st in d.status:
            if st.name.endswith("certifier: certification"):
                for kv in st.values:
                    if kv.key == key:
                        return str(kv.value)
    return None


def latest_status(listener: Listener) -> tuple[int, str] | None:
    for d in reversed(list(listener.diagnostics)):
        for st in d.status:
            if st.name.endswith("certifier: certification"):
                level = int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else int(st.level)
                return level, str(st.message)
    return None


def publish(ctl: Controller, msgs: Sequence[WinchState]) -> None:
    for m in msgs:
        ctl.pub.publish(m)


def sequences(listener: Listener, first: int) -> set[int]:
    return {int(s.sequence) for s in list(listener.states) if s.sequence >= first}


@pytest.mark.slow
def test_lifecycle_transitions_from_another_process(suite: Suite, venv_dir: Path) -> None:
    """autostart false: unconfigured and inactive -> no CableState, the arrivals counted;
    configure + activate -> certifies (the earlier arrivals reported as dropped); deactivate ->
    stops, says so in the log and /diagnostics; activate again -> certifies, with GAP states for
    what arrived while inactive."""
    listener = suite.add(Listener)
    ctl = suite.add(Controller)
    client = suite.add(LifecycleClient)
    msgs = segments(0.3)
    proc = certifier_process(venv_dir, "autostart:=false")
    try:
        suite.start()
        wait_for(lambda: (client.ready() and ctl.pub.get_subscription_count() >= 1
                          and latest(listener, "lifecycle_state") is not None) or proc.poll() is not None,
                 START, "the certifier's services, subscription and diagnostics")
        assert proc.poll() is None, stop(proc)
        assert client.state() == "unconfigured"
        level, message = latest_status(listener) or (0, "")
        assert level == 1 and "unconfigured: not certifying" in message, message

        publish(ctl, msgs[:50])  # unconfigured: counted, not certified
        wait_for(lambda: latest(listener, "segments_inactive") == "50", WAIT, "50 arrivals counted while unconfigured")
        assert client.transition(Transition.TRANSITION_CONFIGURE)
        assert client.state() == "inactive"
        publish(ctl, msgs[50:100])  # configured, inactive: counted, not certified
        wait_for(lambda: latest(listener, "segments_inactive") == "100", WAIT, "100 arrivals counted")
        assert latest(listener, "lifecycle_state") == "inactive"
        assert not listener.states and latest(listener, "segments_certified") == "0"
        level, message = latest_status(listener) or (0, "")
        assert level == 1 and "inactive: not certifying" in message, message

        assert client.transition(Transition.TRANSITION_ACTIVATE)
        assert client.state() == "active"
        publish(ctl, msgs[100:200])
        wait_for(lambda: sequences(listener, 100) >= set(range(100, 200)), WAIT, "CableStates of 100..199")
        assert listener.states[-1].status == CableState.FEASIBLE, listener.states[-1].reason
        wait_for(lambda: any("100 segment(s) 0..99 dropped: 100 arrived while the certifier was not active"
                             in a.message for a in listener.alarms), WAIT, "the report of the arrivals while inactive")

        assert client.transition(Transition.TRANSITION_DEACTIVATE)
        assert client.state() == "inactive"
        wait_for(lambda: latest(listener, "lifecycle_state") == "inactive", WAIT, "diagnostics: inactive")
        level, message = latest_status(listener) or (0, "")
        assert level == 1 and "inactive: not certifying" in message, message
        publish(ctl, msgs[200:250])
        wait_for(lambda: latest(listener, "segments_inactive") == "150", WAIT, "50 more counted while inactive")
        assert not sequences(listener, 200)

        assert client.transition(Transition.TRANSITION_ACTIVATE)
        publish(ctl, msgs[250:300])
        wait_for(lambda: sequences(listener, 200) >= set(range(200, 300)), WAIT, "states of 200..299")
        gap = [s for s in listener.states if 200 <= s.sequence < 250]
        assert gap and all(s.status == CableState.GAP for s in gap)
        assert any("50 segment(s) 200..249 dropped: 50 arrived while the certifier was not active" in a.message
                   and a.kind == SlackAlarm.DATA_FAULT for a in listener.alarms)
        wait_for(lambda: latest(listener, "segments_behind") == "0" and latest(listener, "lifecycle_state") == "active",
                 WAIT, "diagnostics caught up")
    finally:
        out = stop(proc)
    assert "inactive: not certifying" in out, out
    assert "Traceback" not in out, out


@pytest.mark.slow
def test_autostart_default_certifies_at_once(suite: Suite, venv_dir: Path) -> None:
    """``cdpr-run certifier`` with the defaults: active at once, every segment certified."""
    listener = suite.add(Listener)
    ctl = suite.add(Controller)
    client = suite.add(LifecycleClient)
    msgs = segments(0.1)
    proc = certifier_process(venv_dir)
    try:
        suite.start()
        wait_for(lambda: (client.ready() and ctl.pub.get_subscription_count() >= 1 and listener.hears_one())
                 or proc.poll() is not None, START, "the certifier process")
        assert proc.poll() is None, stop(proc)
        assert client.state() == "active"
        publish(ctl, msgs)
        wait_for(lambda: sequences(listener, 0) >= set(range(len(msgs))), WAIT, "a CableState for every segment")
        assert all(s.status == CableState.FEASIBLE for s in listener.states)
        assert latest(listener, "segments_inactive") in (None, "0")
    finally:
        out = stop(proc)
    assert "Traceback" not in out, out
