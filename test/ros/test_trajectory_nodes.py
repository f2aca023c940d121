"""winch_sim and the certifier on a trajectory file that is not the circle (issue 21, item 1):
the `trajectory_file` parameter with the CSV figure of eight; the changes published are the
offline run's (`runner.run_case`), so the node follows the same trajectory_from_params."""

from __future__ import annotations

from pathlib import Path

import pytest
from rclpy.parameter import Parameter

from cdpr_monitor import params, runner
from cdpr_monitor.nodes.certifier import Certifier
from cdpr_monitor.nodes.winch_sim import WinchSim
from cdpr_msgs.msg import CableState
from helpers.ros import Listener, Suite
from helpers.waiting import wait_for

pytestmark = pytest.mark.ros

PARAMS = Path(__file__).resolve().parents[2] / "params"
DURATION = 0.22  # s: four certified changes of the figure of eight's start


def test_winch_sim_follows_a_csv_trajectory_file(suite: Suite) -> None:
    traj = str(PARAMS / "trajectory_figure_eight.yaml")
    listener = suite.add(Listener)
    certifier = suite.add(Certifier, parameter_overrides=[Parameter("trajectory_file", value=traj)])
    sim = suite.add(WinchSim, parameter_overrides=[
        Parameter("trajectory_file", value=traj), Parameter("duration", value=DURATION),
        Parameter("wait_for_subscribers", value=1), Parameter("start_delay", value=0.3),
        Parameter("wait_for_recorder", value=False),
    ])
    assert sim.case.trajectory.kind == "csv"
    suite.start()
    wait_for(lambda: sim.all_acknowledged and certifier.idle, 120.0, "the certifier to catch up")
    wait_for(lambda: len(listener.states) >= sim.total, 60.0, "every CableState")
    offline = runner.run_case(params.load_case(PARAMS / "case_figure_eight.yaml"), DURATION)
    assert len(offline.events) == 4 and all(e.certified for e in offline.events)
    wait_for(lambda: len(listener.changes) >= len(offline.events), 60.0, "the changes")
    got = [(c.t_lower, c.t_upper, c.configuration_after, c.certified) for c in listener.changes]
    want = [(e.t_lower, e.t_upper, params.configuration_label(e.after), e.certified) for e in offline.events]
    assert got == want
    assert all(s.status == CableState.FEASIBLE for s in listener.states)
