"""Acquisition at rest (issue 19, item 3): a certifier that starts, restarts or re-acquires while
the platform rests certifies the rest configuration (NEAR_TAUT) at the first segment it certifies.

Before, every acquisition at rest failed ("no configuration certified feasible near the pose guess
(22 not decided)"): no candidate is FEASIBLE there, several are NEAR_TAUT.  The rest data come from
the controller (a 2 cm circle in 0.2 s, then the platform held still: the slack cables settle at
their lengths to ~1e-12 m), fed through :class:`~cdpr_monitor.stream.StreamMonitor` and the tracker
exactly as the certifier node and ``analyze --recertify`` do.  Soundness of the acquired states is
checked against the independent oracles of ``test/oracles`` (50-digit mpmath and the float
quasi-static solvers), not against the code's own output.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import threading
import time
from collections.abc import Iterable, Iterator
from itertools import combinations
from pathlib import Path
from typing import Any

import mpmath
import numpy as np
import pytest

from cdpr_monitor import analysis, runner
from cdpr_monitor.certify import Data, Status
from cdpr_monitor.fastcert import certify_configuration_fast
from cdpr_monitor.kinematics import inverse_kinematics, pose_from_unknowns
from cdpr_monitor.params import Case, load_case
from cdpr_monitor.stream import Plausibility, StreamMonitor
from cdpr_monitor.tracker import Cause, Successor, Tracker
from cdpr_monitor.verdict import SegmentReport
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_solve_configuration
from oracles.quasi_static import equilibrium_by_energy, feasible_six_subsets

PARAMS = Path(__file__).resolve().parents[2] / "params"
DPS = 50
DURATION = 0.9  # s: the circle ends at 0.2 s, every segment from about 0.5 s is NEAR_TAUT
#: the bound stated in docs/algorithm.md ("Acquisition at rest"): the rest configuration is
#: certified at the first segment certified after a gap, a start or a restart
BOUND = 1


def _write_case(folder: Path, centre: str = "[0.0, 0.0, 2.0]") -> Case:
    """A 2 cm circle in 0.2 s, then the platform held still (the trajectory stays at its end)."""
    for name in ("cogiro.yaml", "controller.yaml", "tracker.yaml"):
        (folder / name).write_text((PARAMS / name).read_text())
    (folder / "traj.yaml").write_text(
        f"trajectory:\n  kind: circle\n  centre: {centre}\n  radius: 0.02\n  duration: 0.2\n"
        "  start_angle: 0.0\n  orientation_rpy: [0.0, 0.0, 0.0]\n  timing: constant_speed\n"
        "initial_state:\n  configuration: [1, 3, 4, 6, 7, 8]\n  extra_length:\n    1: 0.001\n    2: 0.001\n"
        "  actuator_velocity: 0.0\n"
    )
    (folder / "case.yaml").write_text(
        "case:\n  name: small_circle_rest\n  robot: cogiro.yaml\n  controller: controller.yaml\n"
        "  trajectory: traj.yaml\n  tracker: tracker.yaml\n"
    )
    return load_case(folder / "case.yaml")


#: segments a start in the segments where the platform comes to rest may take to certify the rest
ENTRY_SEGMENTS = 4


@pytest.fixture(scope="module")
def case(tmp_path_factory: pytest.TempPathFactory) -> Case:
    return _write_case(tmp_path_factory.mktemp("rest_case"))


@pytest.fixture(scope="module")
def segments(case: Case) -> list[WinchSegment]:
    return list(runner.build(case).controller.segments(DURATION))


@pytest.fixture(scope="module")
def rest_from(case: Case, segments: list[WinchSegment]) -> int:
    """The first segment from which the uninterrupted run rests to its end: NEAR_TAUT and
    accepted whole (one near-taut piece, one certification: the platform no longer moves).  The
    segments before it where the platform comes to rest are :func:`test_start_entering_rest`'s."""
    tr = runner.build(case).tracker
    reports = [tr.process(g) for g in segments]
    k = len(reports)
    while k > 0 and reports[k - 1].status == Status.NEAR_TAUT and reports[k - 1].work == 1:
        k -= 1
    assert len(reports) - k >= 300, [r.status for r in reports[-400:]]  # the rest lasts
    return k


def test_start_entering_rest(case: Case, segments: list[WinchSegment], rest_from: int) -> None:
    """A certifier that starts at a segment in which the platform comes to rest (the run is
    NEAR_TAUT there, but not yet one near-taut piece): the start is not at rest, so no
    first-segment promise; the rest configuration is certified within ENTRY_SEGMENTS segments,
    nothing before it is certified in another configuration, and it is NEAR_TAUT from then on."""
    tr = runner.build(case).tracker
    entry = [k for k in range(rest_from) if tr.process(segments[k]).status == Status.NEAR_TAUT]
    first = next(k for k in range(rest_from) if all(j in entry for j in range(k, rest_from)))
    assert first < rest_from  # the run has segments where the platform comes to rest
    for start in range(first, rest_from):
        t = runner.build(case).tracker
        reports = _feed(t, _monitor(case), segments[start:])
        certified = [k for k in sorted(reports) if reports[k].status == Status.NEAR_TAUT]
        assert certified and certified[0] - start < ENTRY_SEGMENTS, (start, [reports[k].status for k in certified[:3]])
        assert all(reports[k].status == Status.UNCERTAIN for k in sorted(reports) if k < certified[0])
        assert all(reports[k].status == Status.NEAR_TAUT for k in sorted(reports) if k >= certified[0])


def _feed(tracker: Tracker, mon: StreamMonitor, segs: Iterable[WinchSegment]) -> dict[int, SegmentReport]:
    """The segments through the stream rules and the tracker, as the certifier node does."""
    out: dict[int, SegmentReport] = {}
    for g in segs:
        d = mon.accept(g)
        if not d.certify:
            continue
        if d.reacquire:
            tracker.taut = None
        out[g.sequence] = tracker.process(g)
    return out


def _monitor(case: Case) -> StreamMonitor:
    return StreamMonitor(case.robot.exit_points.shape[0], Plausibility.of_robot(case.robot))


def _check_rest_entry(reports: dict[int, SegmentReport], first: int, tracker: Tracker) -> None:
    """The segment ``first`` re-acquires at rest; it and every later one is NEAR_TAUT."""
    keys = sorted(k for k in reports if k >= first)
    assert keys, reports
    rep = reports[keys[0]]
    assert rep.status == Status.NEAR_TAUT, rep.reason
    assert rep.work <= tracker.settings.max_certifications
    acq = [e for e in rep.events if e.cause == Cause.REACQUIRED]
    assert len(acq) == 1, rep.events
    ev = acq[0]
    assert ev.after == rep.taut and ev.t_lower == ev.t_upper == rep.t_start
    assert ev.reason.startswith(f"re-acquired at rest: {''.join(str(c + 1) for c in rep.taut)} certified near-taut")
    region = tracker.acquisition_region
    assert region is not None and region.near_taut and set(region.near_taut) <= set(region.at_length)
    # several configurations differ only in cables within delta of taut: the change is not
    # certified and names them; what is certified is said
    if region.indistinguishable:
        assert not ev.certified and ev.successor == Successor.AMBIGUOUS
        assert set(region.indistinguishable) <= set(ev.candidates)
        assert "not unique" in ev.reason and "which of them holds is not decided" in ev.reason
        assert "taut in every one" in ev.reason
    else:
        assert ev.certified == (ev.successor == Successor.UNIQUE)
    for k in keys:
        r = reports[k]
        assert r.status == Status.NEAR_TAUT, (k, r.reason)
        assert r.taut == rep.taut and r.verdict is not None and r.verdict.status == Status.NEAR_TAUT
        assert r.near_taut_tolerance == tracker.settings.near_taut
    # at the motion's cost after the entry: one certification per segment
    assert max(reports[k].work for k in keys[1:]) == 1
    # the near-taut time is not certified continuity of the configuration
    assert tracker.hole_since is not None and tracker.hole_since <= rep.t_start


# -- the four ways into an acquisition at rest ---------------------------------------------------------------


def test_one_gap_at_rest(case: Case, segments: list[WinchSegment], rest_from: int) -> None:
    """One segment missing while the platform rests: NEAR_TAUT before the gap, and from the first
    segment after it on (before: every segment after the gap FAILED)."""
    gap = rest_from + 150
    tr = runner.build(case).tracker
    reports = _feed(tr, _monitor(case), [g for g in segments if g.sequence != gap])
    before = reports[gap - 1]
    assert before.status == Status.NEAR_TAUT
    assert gap not in reports
    assert gap + BOUND in reports
    _check_rest_entry(reports, gap + 1, tr)
    # the configuration tracked into rest is the one re-acquired (a preference among the
    # indistinguishable ones, no claim)
    assert reports[gap + 1].taut == before.taut


@pytest.mark.parametrize("offset", [0, 97, 230])
def test_start_at_rest(case: Case, segments: list[WinchSegment], rest_from: int, offset: int) -> None:
    """The certifier starts while the platform rests (its first segment is not sequence 0: a late
    start, re-acquired): the rest configuration is certified at that first segment, wherever in
    the rest it falls."""
    first = rest_from + offset
    tr = runner.build(case).tracker
    mon = _monitor(case)
    reports = _feed(tr, mon, segments[first:])
    assert sorted(reports) == list(range(first, len(segments)))
    _check_rest_entry(reports, first, tr)


def test_restart_at_rest(case: Case, segments: list[WinchSegment], rest_from: int) -> None:
    """A certifier that tracked into rest is replaced by a new one (killed and restarted) that
    joins the stream later at rest; and the publisher restarts (sequence 0 at t = 0) with the
    platform resting from its first segment: each re-acquires at its first segment."""
    tr = runner.build(case).tracker
    reports = _feed(tr, _monitor(case), segments[: rest_from + 50])
    assert reports[rest_from + 49].status == Status.NEAR_TAUT
    # the restarted certifier: a fresh tracker and stream monitor, the stream 20 segments later
    again = runner.build(case).tracker
    mon = _monitor(case)
    later = _feed(again, mon, segments[rest_from + 70 :])
    _check_rest_entry(later, rest_from + 70, again)
    # the publisher restarts at rest: the last 40 rest segments (they continue each other; a
    # segment repeated would not: its velocities decay) renumbered from sequence 0, t = 0
    renumbered = [dataclasses.replace(g, sequence=k, start=k * g.duration) for k, g in enumerate(segments[-40:])]
    assert mon.restarts == 0
    new_run = _feed(again, mon, renumbered)
    assert mon.restarts == 1
    _check_rest_entry(new_run, 0, again)


def _rest_run(folder: Path, centre: str) -> list[WinchSegment]:
    """The segments of the circle run about another centre (another rest pose)."""
    return list(runner.build(_write_case(folder, centre)).controller.segments(DURATION))


def test_spliced_rest_data_recertified(case: Case, segments: list[WinchSegment], rest_from: int,
                                       tmp_path: Path) -> None:
    """A recording whose rest stretch is followed by the rest of another run 1 cm away, with
    consecutive sequence numbers and times (spliced data), re-certified by ``analyze
    --recertify``: the spliced segment is a discontinuity (GAP) and the next one re-acquires the
    new rest configuration; every other segment is NEAR_TAUT."""
    (tmp_path / "other").mkdir()
    other = _rest_run(tmp_path / "other", "[0.0, 0.01, 2.0]")
    _write_case(tmp_path)
    a = segments[rest_from : rest_from + 100]
    b = [dataclasses.replace(g, sequence=a[-1].sequence + 1 + i, start=a[-1].end + i * a[0].duration)
         for i, g in enumerate(other[rest_from + 100 : rest_from + 200])]
    spliced = a + b
    splice = b[0].sequence
    winch = [analysis.Winch(g.sequence, g.start, g.duration, g.time_constant, np.array(g.length),
                            np.array(g.velocity), np.array(g.commanded)) for g in spliced]
    n = case.robot.exit_points.shape[0]
    z = np.zeros(n)
    # recorded CableStates that say NEAR_TAUT everywhere: the comparison then names every
    # recomputed status that differs
    states = [analysis.State(g.sequence, g.start, g.end, int(Status.NEAR_TAUT), "", (), "", z, z, z, z, 0)
              for g in spliced]
    rec = analysis.Recording(tmp_path / "spliced.mcap", "mcap", [], [], {}, states=states, winch=winch)
    out = analysis.recertify(rec, str(tmp_path / "case.yaml"))  # its first segment is a late start
    status_diffs = [d for d in out["differences"] if ": status: " in d]
    assert status_diffs == [f"segment {splice}: status: recorded 'NEAR_TAUT', recomputed 'GAP'"], status_diffs
    reacquired = [e for e in out["events"] if e["cause"] == "REACQUIRED"]
    assert [e["t_lower"] for e in reacquired] == [a[0].start, b[1].start], reacquired
    assert all("re-acquired at rest" in e["reason"] for e in reacquired)


# -- soundness of the acquired rest states against the oracles -------------------------------------------


def test_acquired_rest_state_against_the_oracles(case: Case, segments: list[WinchSegment], rest_from: int) -> None:
    """At the acquisition instant (constant rest lengths: the segment's floats are the exact
    model), every configuration the acquisition names (the acquired one and the
    indistinguishable ones) is NEAR_TAUT for the 50-digit oracle: its box holds the exact pose,
    its tension enclosures the exact tensions (> 0), its near-taut cables' exact margins lie in
    [-delta, delta], the others' are > 0; each other 6-cable configuration certified
    UNFEASIBLE has an exact negative tension or margin.  The float quasi-static solvers agree:
    the 6-cable subsets with positive tensions and margins >= -delta are exactly the named ones,
    and the energy minimum's taut cables include every cable taut in all of them."""
    seg = segments[rest_from + 120]
    assert np.all(seg.velocity == 0.0) or np.max(np.abs(seg.velocity)) < 1e-9
    tr = runner.build(case).tracker
    tr.taut = None
    rep = tr.process(seg)
    assert rep.status == Status.NEAR_TAUT
    region = tr.acquisition_region
    assert region is not None and region.pose_box is not None
    delta = tr.settings.near_taut
    named = [rep.taut, *region.indistinguishable]
    robot = load_robot_yaml(PARAMS / "cogiro.yaml")
    model = tr.model
    p, rot = pose_from_unknowns(model, np.asarray(tr.guess[:12]))
    # the exact model: a segment from s = 0 on, lengths rho0 at s = 0
    rho = [mpmath.mpf(float(r)) for r in seg.length]
    data = Data(model)
    for cand in combinations(range(model.n_cables), 6):
        v = certify_configuration_fast(model, data, cand, seg, 0.0, 0.0, tr.guess[:12], near_taut=delta)
        sol = mp_solve_configuration(robot, cand, rho, p, rot, dps=DPS)
        if cand in named:
            assert v.status == Status.NEAR_TAUT, (cand, v.reason)
            assert v.box is not None and v.tensions is not None and v.margins is not None
            for i in range(12):
                assert mpmath.mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpmath.mpf(v.box.hi[i]), (cand, i)
            for c in cand:
                assert 0 < mpmath.mpf(v.tensions.lo[c]) <= sol.tensions[c] <= mpmath.mpf(v.tensions.hi[c])
            for c in range(model.n_cables):
                if c in cand:
                    continue
                g = sol.margins[c]
                assert mpmath.mpf(v.margins.lo[c]) <= g <= mpmath.mpf(v.margins.hi[c]), (cand, c, g)
                assert (abs(g) <= delta) if c in v.near_taut else (g > 0), (cand, c, g)
            assert set(cand) | set(v.near_taut) == set(region.at_length)
            assert set(region.taut_in_all) <= set(cand)
        elif v.status == Status.UNFEASIBLE:
            assert v.violated
            for c in v.violated:
                exact = sol.tensions[c] if c in cand else sol.margins[c]
                assert exact < 0, (cand, c, exact)
        else:
            assert v.status != Status.FEASIBLE and v.status != Status.NEAR_TAUT, (cand, v.status)
    # the independent float solvers: the 6-cable subsets with positive tensions and every other
    # margin above -delta, near the pose, are exactly the named configurations
    rho_f = [float(r) for r in seg.length]
    found = {tuple(sub) for sub, *_ in feasible_six_subsets(robot, rho_f, p, rot, max_dist=0.01, margin_tol=-delta)}
    assert found == set(named), (found, named)
    # the energy minimum (all cables' unilateral constraints): its active cables are those at
    # length, and every cable taut in all the named configurations carries tension there
    _, _, taut_energy, _ = equilibrium_by_energy(robot, rho_f, p, rot)
    assert set(region.taut_in_all) <= set(taut_energy) <= set(region.at_length), (taut_energy, region)


def test_pure_rest_from_the_first_segment(case: Case) -> None:
    """Every cable exactly at its inverse-kinematics length (rounded) from t = 0, the
    configuration to be acquired: NEAR_TAUT from segment 0, the rest region stated."""
    setup = runner.build(case)
    p, rot = setup.trajectory.pose(0.0)
    rho = inverse_kinematics(setup.model, p, rot)
    zero = np.zeros(setup.model.n_cables)
    segs = [WinchSegment(k, k * 1e-3, 1e-3, 0.005, rho, zero, zero) for k in range(30)]
    tr = setup.tracker
    tr.taut = None
    reports = _feed(tr, _monitor(case), segs)
    _check_rest_entry(reports, 0, tr)
    region = tr.acquisition_region
    assert region is not None and region.radius > 0.0 and "has a feasible pose" in region.statement


def test_wide_search_at_rest_is_ambiguous(case: Case, segments: list[WinchSegment], rest_from: int) -> None:
    """The wide search at rest finds FEASIBLE branches rotated by about 100 degrees besides the
    near-taut rest configuration at the guess: ambiguous, nothing acquired, both named (before,
    the rest configuration did not count: a single rotated branch would have been taken)."""
    tr = runner.build(case).tracker
    tr.taut = None
    assert tr.acquire(segments[rest_from + 100], 0.0, "wide") is None
    acq, region = tr.acquisition, tr.acquisition_region
    assert acq is not None and region is not None and region.branches
    assert not acq.certified and acq.successor == Successor.AMBIGUOUS
    assert "and certified near-taut at the pose guess: " in acq.reason
    assert all(b.rotation_deg > 30.0 for b in region.branches)  # the rest pose itself is not FEASIBLE


def test_acquire_command_at_rest(case: Case, capsys: pytest.CaptureFixture[str]) -> None:
    """``cdpr-monitor acquire --time 0.6 --json`` at rest: the near-taut acquisition's fields."""
    import json

    from cdpr_monitor import cli

    assert cli.main(["acquire", "--params", case.path, "--time", "0.6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["acquired"] and out["near_taut_cables"] and not out["certified"]
    assert out["successor"] == "AMBIGUOUS" and len(out["indistinguishable"]) == 3
    assert out["at_length"] == list(range(1, 9)) and set(out["taut_in_all"]) < set(out["at_length"])
    assert out["reason"].startswith(f"re-acquired at rest: {out['acquired']} certified near-taut")


# -- the node: a certifier process killed and restarted while the platform rests ---------------------------


def _rest_stream(segs: list[WinchSegment]) -> Iterator[WinchSegment]:
    """The run's segments, then the rest continued for ever: each next segment starts where the
    previous one's model ends (its float evaluation, continuous under the stream rules; the last
    segment repeated would not be: its velocities decay), numbered on."""
    yield from segs
    last = segs[-1]
    k = last.sequence + 1
    while True:
        last = dataclasses.replace(last, sequence=k, start=k * last.duration, length=last.length_at(last.duration),
                                   velocity=last.velocity_at(last.duration))
        yield last
        k += 1


@pytest.mark.ros
@pytest.mark.slow
def test_certifier_killed_and_restarted_at_rest(case: Case, segments: list[WinchSegment], rest_from: int,
                                                suite: Any, venv_dir: Path) -> None:
    """``cdpr-run certifier`` tracks a winch stream into rest, is killed with SIGKILL, and a new
    certifier process starts while the platform rests (the stream goes on): every CableState of
    the new certifier is NEAR_TAUT (before: FAILED, every one), and its REACQUIRED change
    (configuration_change keeps it for late subscribers) says what it certified."""
    from rclpy.node import Node

    from cdpr_monitor.nodes import common
    from cdpr_msgs.msg import CableState, ConfigurationChange, WinchState
    from helpers.procs import stop_piped as stop
    from helpers.ros import Listener
    from helpers.waiting import settle, wait_for

    class Winch(Node):
        def __init__(self, **kwargs: Any) -> None:
            super().__init__("rest_winch", **kwargs)
            self.pub = self.create_publisher(WinchState, common.TOPIC_WINCH_STATE, common.stream_qos())

    def certifier() -> subprocess.Popen[str]:
        return subprocess.Popen(
            [str(venv_dir / "bin" / "cdpr-run"), "certifier", "--ros-args", "-p", f"case_file:={case.path}",
             "-p", "diagnostics_period:=0.1", "--log-level", "error"],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))

    listener = suite.add(Listener)
    winch = suite.add(Winch)
    done = threading.Event()
    published = [0]

    def publish() -> None:  # about 1 kHz until the test has seen enough
        for seg in _rest_stream(segments):
            if done.is_set():
                return
            winch.pub.publish(common.winch_state_msg(seg, 10))
            published[0] = seg.sequence
            time.sleep(1e-3)  # the scenario, not a wait: a stream at about 1 kHz

    first = certifier()
    second: subprocess.Popen[str] | None = None
    thread = threading.Thread(target=publish, daemon=True)
    try:
        suite.start()
        wait_for(lambda: winch.pub.get_subscription_count() >= 1 or first.poll() is not None, 180.0,
                 "the first certifier's subscription")
        assert first.poll() is None, stop(first)
        thread.start()
        wait_for(lambda: any(st.sequence >= rest_from + 50 for st in listener.states) or first.poll() is not None,
                 180.0, "the first certifier to track into rest")
        assert first.poll() is None, stop(first)
        first.send_signal(signal.SIGKILL)
        first.communicate(timeout=30)
        settle(lambda: len(listener.states), what="the first certifier's last CableStates")
        killed_at = max(st.sequence for st in listener.states)
        assert [st.status for st in listener.states if st.sequence >= rest_from][-20:] == [CableState.NEAR_TAUT] * 20
        n_kill = len(listener.states)
        second = certifier()

        def fresh() -> list[CableState]:
            return [st for st in listener.states[n_kill:] if st.sequence > killed_at]

        def restarted() -> list[ConfigurationChange]:
            return [c for c in listener.changes if c.cause == ConfigurationChange.REACQUIRED
                    and c.t_lower > killed_at * 1e-3]

        wait_for(lambda: len(fresh()) >= 200 or second.poll() is not None, 300.0, "the second certifier's CableStates")
        assert second.poll() is None, stop(second)
        wait_for(lambda: bool(restarted()), 30.0, "the second certifier's REACQUIRED change")
    finally:
        done.set()
        if thread.is_alive():
            thread.join(timeout=10)
        for proc in (first, second):
            if proc is not None:
                out = stop(proc)
    assert second is not None and second.returncode == 0, out
    assert "Traceback" not in out, out
    states = fresh()
    assert all(st.status == CableState.NEAR_TAUT for st in states), [(st.sequence, st.reason) for st in states
                                                                    if st.status != CableState.NEAR_TAUT][:5]
    assert all(st.near_taut_cables and st.configuration for st in states)
    (acq,) = restarted()
    assert acq.t_lower == acq.t_upper and not acq.taut_before and not acq.certified
    assert acq.reason.startswith(f"re-acquired at rest: {acq.configuration_after} certified near-taut")
    # the new certifier's first certified segment is the acquisition's
    assert min(st.sequence for st in states) >= round(acq.t_lower / 1e-3)
    assert all(st.configuration == acq.configuration_after for st in states)
