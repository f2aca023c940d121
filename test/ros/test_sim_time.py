"""The nodes on simulated time (``use_sim_time``, issue 20 item 6): ``/diagnostics`` carries the
node clock's time (the ``/clock`` time) and ``frame_id`` ``world``; the nodes' timers run on the
steady clock, so diagnostics go on while the simulation is stopped, and a winch_sim that
publishes ``/clock`` itself starts and runs on simulated time."""

from __future__ import annotations

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from cdpr_monitor.nodes import common
from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.nodes.winch_sim import WinchSim
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros

SIM_TIME = [Parameter("use_sim_time", value=True)]


def _stamps(listener: Listener, since: int = 0) -> list[tuple[int, int, str]]:
    return [(d.header.stamp.sec, d.header.stamp.nanosec, d.header.frame_id) for d in listener.diagnostics[since:]]


def test_diagnostics_stamped_with_the_clock_and_a_frame(suite: Suite) -> None:
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[*SIM_TIME, Parameter("diagnostics_period", value=0.1)])
    clock_node = suite.add(Node, node_name="test_clock")
    pub = clock_node.create_publisher(Clock, common.TOPIC_CLOCK, 10)
    suite.start()
    assert certifier.get_parameter("use_sim_time").value is True

    def clock_and_stamped() -> bool:
        pub.publish(Clock(clock=common.stamp(12.5)))
        return (12, 500_000_000, "world") in _stamps(listener)

    wait_for(clock_and_stamped, 120.0, "a /diagnostics stamped with the /clock time, frame_id world")
    # the simulation stops (no more /clock): the diagnostics period is wall time, they go on
    n = len(listener.diagnostics)
    wait_for(lambda: len(listener.diagnostics) >= n + 3, 120.0, "diagnostics while /clock stands still")
    assert set(_stamps(listener, n)) == {(12, 500_000_000, "world")}


def test_diagnostics_on_system_time_have_a_frame(suite: Suite) -> None:
    listener = suite.add(Listener)
    suite.add(Certifier, parameter_overrides=[Parameter("diagnostics_period", value=0.1)])
    suite.start()
    wait_for(lambda: len(listener.diagnostics) >= 2, 120.0, "diagnostics")
    assert all(frame == "world" and sec > 1_700_000_000 for sec, _, frame in _stamps(listener))


def test_winch_sim_publishing_the_clock_runs_on_simulated_time(suite: Suite) -> None:
    """Every node on simulated time, the clock from winch_sim itself (its pacing timer is on the
    steady clock: on ROS time it would wait for a /clock that only it publishes)."""
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[*SIM_TIME, Parameter("diagnostics_period", value=0.1)])
    sim = suite.add(WinchSim, parameter_overrides=[*SIM_TIME, Parameter("duration", value=0.02),
                                                   Parameter("publish_clock", value=True),
                                                   Parameter("wait_for_recorder", value=False)])
    suite.start()
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "the run on simulated time")
    assert sim.counts[common.TOPIC_CLOCK] == 20
    # the last /clock is the last segment's start, 0.019 s: the certifier's diagnostics say so
    wait_for(lambda: any((sec, ns) == (0, 19_000_000) for sec, ns, _ in _stamps(listener)), 120.0,
             "diagnostics at the simulated time of the last segment")
    assert all(sec == 0 and frame == "world" for sec, _, frame in _stamps(listener))
