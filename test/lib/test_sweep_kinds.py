"""The soundness sweep draws from the trajectory files' kinds too (issue 21, item 1): random
timed waypoints (holds, quaternion orientations, given velocities) and sampled pose tables
(estimated derivatives), checked by the sweep's float reference and by the independent oracle
of test/oracles/quasi_static.py."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from cdpr_monitor.waypoints import WaypointTrajectory, rotation_log
from cdpr_tools import sweep
from helpers.sweep_reference import ROBOTS, OracleReference
from helpers.sweep_reference import report as _report


def test_random_waypoints_hold_turn_and_stay_in_their_box() -> None:
    rng = np.random.default_rng(3)
    centre, half = np.array([0.0, 0.0, 2.0]), np.array([0.6, 0.6, 0.3])
    holds = given = 0
    for _ in range(40):
        traj = sweep.random_waypoints(rng, centre, half, 0.5)
        assert isinstance(traj, WaypointTrajectory) and traj.duration == 0.5
        p0, r0 = traj.pose(0.0)
        np.testing.assert_array_equal(r0, np.eye(3))
        assert np.all(np.abs(p0 - centre) <= 0.5 * half)
        for t in np.linspace(0.0, 0.5, 26):
            p, r = traj.pose(float(t))
            assert np.all(np.abs(p - centre) <= 0.5 * half + 0.05)
            assert np.linalg.norm(rotation_log(r)) <= 0.2
        same = np.all(np.diff(traj.positions, axis=0) == 0.0, axis=1)
        holds += int(same.sum())
        given += int(np.any(traj.position_spline.coefficients[:, 1] != 0.0))
    assert holds >= 5 and given >= 5  # holds and waypoints crossed at speed are drawn
    table = sweep.random_table(rng, centre, half, 0.5)
    assert isinstance(table, WaypointTrajectory) and len(table.times) == 11


@pytest.mark.slow
def test_sweep_of_waypoints_and_tables_has_no_disagreement() -> None:
    t0 = time.perf_counter()
    res = sweep.run_sweep(ROBOTS, 4, 0.05, seed=4, samples_per_segment=3, enumerate_every=10,
                          slack_range=(0.0001, 0.002), kinds=("waypoints", "table"))
    _report("4 trajectories x 0.05 s, kinds waypoints and table, sweep reference", res, time.perf_counter() - t0)
    assert res.runs == 4 and sum("waypoints start" in line for line in res.lines) == 2
    assert sum("table start" in line for line in res.lines) == 2
    assert res.checked_segments >= 100
    assert not res.disagreements, res.summary()
    assert not res.solver_failures, res.summary()


def test_sweep_of_waypoints_against_the_test_oracle() -> None:
    t0 = time.perf_counter()
    res = sweep.run_sweep(ROBOTS, 2, 0.02, seed=6, samples_per_segment=3, reference=OracleReference,
                          enumerate_every=5, kinds=("waypoints", "table"))
    _report("2 trajectories x 0.02 s, kinds waypoints and table, test/oracles/quasi_static.py", res,
            time.perf_counter() - t0)
    assert res.checked_segments >= 20 and res.samples >= 60
    assert not res.disagreements, res.summary()


def test_unknown_kind_is_refused() -> None:
    with pytest.raises(ValueError, match="trajectory kind 'spline'"):
        sweep.random_spec(0, np.random.default_rng(1), Path(ROBOTS[0]), 0.05, kind="spline")
    with pytest.raises(SystemExit):
        sweep.main(["--kinds", "fourier,spline"])
