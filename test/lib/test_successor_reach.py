"""Successors near the pose (issue 19, item 5): a FEASIBLE successor candidate counts only if
its certified pose box lies within ``successor_reach`` of the pose at the change and, with fewer
than 6 cables, its equilibrium is not unstable (float second-order test,
``statics.stability_float``); the work bound's segments are counted by the tracker.

* Run 2 of ``python -m cdpr_tools.sweep --seed 40 --trajectories 10 --duration 0.5``: the
  continuous change 12367 -> 123467 near 0.40738 s was AMBIGUOUS (and the segment
  OVERCONSTRAINED, the track lost) because a 13467 box about 2 m away, an unstable equilibrium,
  was certified feasible.  Now it is certified UNIQUE and names 13467 as not counted.  The
  independent energy minimiser of ``test/oracles/quasi_static.py`` confirms both facts: started
  near the pose at the change it finds 123467; started at the 13467 equilibrium (slightly
  moved) it does not stay there (it is no local minimum of the energy: unstable).
* ``stability_float`` against the same minimiser on stable 5- and 4-cable equilibria (the
  RoboCrane circle: 23456, 3456, 13456; the high-gain paper circle: 12568).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cdpr_monitor import params, runner, statics
from cdpr_monitor.kinematics import pose_from_unknowns
from cdpr_monitor.params import configuration_label
from cdpr_monitor.tracker import Cause, Successor, Tracker, TrackerSettings
from cdpr_monitor.verdict import Status
from cdpr_tools import sweep
from oracles.quasi_static import equilibrium_by_energy

PARAMS = Path(__file__).resolve().parents[2] / "params"
ROBOTS = [PARAMS / "cogiro.yaml", PARAMS / "robot_6cable.yaml"]
C5, C6, FAR = (0, 1, 2, 5, 6), (0, 1, 2, 3, 5, 6), (0, 2, 3, 5, 6)  # 12367, 123467, 13467


def _spec(seed: int, index: int, duration: float) -> sweep.RunSpec:
    rng = np.random.default_rng(seed)
    for i in range(index + 1):
        spec = sweep.random_spec(i, rng, ROBOTS[i % 2], duration)
    return spec


def _oracle_robot(spec: sweep.RunSpec) -> dict:
    return sweep.robot_dict(params.load_robot(spec.robot_file))


@pytest.fixture(scope="module")
def seed40() -> tuple[sweep.RunSpec, Tracker, list, list]:
    """Run 2 of the seed 40 sweep up to 0.41 s (the tracker alone), default settings."""
    spec = _spec(40, 2, 0.5)
    _, ctl, trk, _ = sweep.start_run(spec, TrackerSettings())
    segs, reps = [], []
    for _ in range(410):
        seg = ctl.next_segment()
        segs.append(seg)
        reps.append(trk.process(seg))
    return spec, trk, segs, reps


def test_seed40_change_certified_far_unstable_candidate_not_counted(seed40) -> None:
    spec, trk, segs, reps = seed40
    found = [(k, e) for k, r in enumerate(reps) for e in r.events if e.before == C5]
    assert len(found) == 1, [e for r in reps for e in r.events]
    k, ev = found[0]
    assert ev.after == C6 and ev.cause == Cause.CABLE_BECAME_TAUT and ev.cable == 3
    assert ev.certified and ev.successor == Successor.UNIQUE, ev
    assert abs(ev.t_lower - 0.4073762) < 1e-6
    assert "not counted as successors: 13467 certified feasible but" in ev.reason
    assert "from the pose (successor_reach 0.01 m)" in ev.reason and "unstable" in ev.reason
    assert reps[k].status == Status.FEASIBLE and reps[k].taut == C6
    assert all(r.status == Status.FEASIBLE for r in reps[k:])
    # the independent energy minimiser, from the pose at the end of the change's segment
    robot = _oracle_robot(spec)
    v = reps[k].verdict
    assert v is not None and v.z is not None
    p, rot = pose_from_unknowns(trk.model, v.z)
    rho = segs[k].length_at(segs[k].duration)
    _, _, taut, _ = equilibrium_by_energy(robot, rho, p, rot)
    assert tuple(sorted(taut)) == C6


def test_seed40_far_candidate_is_an_unstable_equilibrium(seed40) -> None:
    """13467 certified at the change is an equilibrium about 2 m away: stability_float says
    unstable, and the energy minimiser started there (moved by 1 mm) leaves it for an
    equilibrium of lower energy; without the reach and the stability test the change is
    AMBIGUOUS (the failure of issue 19)."""
    spec, trk, segs, reps = seed40
    k = next(i for i, r in enumerate(reps) if any(e.before == C5 for e in r.events))
    ev = next(e for e in reps[k].events if e.before == C5)
    s = ev.t_successor - segs[k].start
    w = trk._certify(FAR, segs[k], s, s, trk.guess)  # from C6's pose: Newton finds the far branch too
    if w.z is None or w.box is None:
        pytest.skip("the far 13467 solution is not reached from this guess")
    lam = statics.stability_float(trk.model, w.z[:12], np.asarray(FAR))
    assert lam < 0.0
    robot = _oracle_robot(spec)
    p, rot = pose_from_unknowns(trk.model, w.z)
    rho = segs[k].length_at(s)
    weight = float(np.linalg.norm(trk.model.weight.mid()))
    com = trk.model.com_affine_mid @ trk.model.reference_points

    def energy(pp: np.ndarray, rr: np.ndarray) -> float:
        return weight * float((pp + rr @ com)[2])

    rng = np.random.default_rng(1)
    left = 0
    for _ in range(4):
        q = p + 1e-3 * rng.standard_normal(3)
        p2, r2, taut2, _ = equilibrium_by_energy(robot, rho, q, rot)
        if tuple(sorted(taut2)) != FAR and energy(p2, r2) < energy(p, rot) - 1e-6:
            left += 1
    assert left >= 1


def test_seed40_change_ambiguous_without_reach(seed40, monkeypatch: pytest.MonkeyPatch) -> None:
    """The same run with every candidate counted (the behaviour before issue 19): AMBIGUOUS."""
    spec = seed40[0]
    monkeypatch.setattr(Tracker, "_set_aside", lambda self, v, pose: "")
    _, ctl, trk, _ = sweep.start_run(spec, TrackerSettings())
    events = []
    for _ in range(410):
        events += trk.process(ctl.next_segment()).events
    ev = next(e for e in events if e.before == C5)
    assert ev.successor == Successor.AMBIGUOUS and not ev.certified and FAR in ev.candidates


@pytest.mark.parametrize("case, configs", [
    ("test/data/robocrane/case_robocrane_wide.yaml", ["23456", "3456", "13456"]),
    ("params/case_paper_high_gain.yaml", ["12568"]),
])
def test_stable_fewer_cable_equilibria(case: str, configs: list[str]) -> None:
    """Every 5- and 4-cable configuration these runs enter is stable by stability_float (its
    certificate halfway between the change and the next one), and the energy minimiser started at its pose
    stays in it (same taut set, within 1 mm: the minimiser's tolerance along the free
    direction)."""
    root = Path(__file__).resolve().parents[2]
    setup = runner.build(params.load_case(root / case))
    robot = sweep.robot_dict(params.load_case(root / case).robot)
    seen: list[str] = []
    for seg in setup.controller.segments(1.2 if "robocrane" in case else 1.556):
        rep = setup.tracker.process(seg)
        for i, ev in enumerate(rep.events):
            if not (ev.certified and 0 < len(ev.after) < 6):
                continue
            # halfway to the next change (at the change the new cable's tension is 0)
            until = rep.events[i + 1].t_lower if i + 1 < len(rep.events) else seg.end
            s = 0.5 * (ev.t_successor + until) - seg.start
            v = setup.tracker._certify(ev.after, seg, s, s, setup.tracker.guess)
            assert v.status == Status.FEASIBLE and v.z is not None
            lam = statics.stability_float(setup.model, v.z[:12], np.asarray(ev.after))
            label = configuration_label(ev.after)
            assert lam > 0.0, (label, lam)
            p, rot = pose_from_unknowns(setup.model, v.z)
            p2, _, taut, _ = equilibrium_by_energy(robot, seg.length_at(s), p, rot)
            assert tuple(sorted(taut)) == ev.after and float(np.max(np.abs(p2 - p))) < 1e-3, (label, taut)
            seen.append(label)
    assert set(seen) >= set(configs), seen


def test_work_bound_segments_counted() -> None:
    """A bound too small for the paper's event segment at 0.093 s: the tracker counts the
    segments that reach it and keeps the last one's sequence number and end time."""
    setup = runner.build(params.load_case())
    trk = setup.tracker
    trk.settings = replace(trk.settings, max_certifications=4)
    hit = []
    for seg in setup.controller.segments(0.1):
        rep = trk.process(seg)
        if "work bound of 4 certifications reached" in rep.reason:
            hit.append(seg)
    assert hit and trk.work_bound_segments == len(hit)
    assert trk.work_bound_last == (hit[-1].sequence, hit[-1].end)


def test_default_work_bound_holds_seed36_run2() -> None:
    """Run 2 of the seed 36 sweep: its segments near 0.022 s need hundreds of certifications
    (tensions >= 150 N, margins >= 5.9 mm; up to 992 before the step rule's ceiling,
    tracker.StepCeiling, 550 with it, 285 with the moving centre of the Krawczyk test over an
    interval); with the former default of 200 they were 38 UNCERTAIN segments ("work bound of
    200 certifications reached"; 1 since the moving centre), with the default chosen from the
    measured distribution (1000, docs/performance.md) none reaches the bound."""
    settings = TrackerSettings()
    assert settings.max_certifications == 1000
    _, ctl, trk, _ = sweep.start_run(_spec(36, 2, 0.5), settings)
    reps = [trk.process(ctl.next_segment()) for _ in range(60)]
    assert 200 < max(r.work for r in reps) < 1000
    assert trk.work_bound_segments == 0 and not any("work bound" in r.reason for r in reps)
    assert sum(r.status == Status.FEASIBLE for r in reps) >= 58, [r.reason for r in reps if r.reason]
    _, ctl, trk, _ = sweep.start_run(_spec(36, 2, 0.5), replace(settings, max_certifications=200))
    for _ in range(60):
        trk.process(ctl.next_segment())
    assert trk.work_bound_segments >= 1
