"""Any platform geometry (issue 13, item 3): virtual reference points.

* robot files: the automatic choice (NIST RoboCrane, ``params/robot_robocrane.yaml``: planar
  platform, attachment points shared pairwise -> cables 1, 2, 4 and a virtual point),
  declared virtual points, and the refusals that remain, each naming its real reason;
* soundness on the RoboCrane (a circle of radius 1.75 m: 6-, 5- and 4-cable configurations,
  cables sharing attachment and exit points): every sampled verdict holds the 50-digit
  oracle's pose, tensions and margins (``test/oracles/mp_reference.py``, its own pose
  parametrisation, fed the model's reference points only to express its pose in the
  certifier's 12 unknowns), the energy-minimisation oracle (``test/oracles/quasi_static.py``)
  finds the same taut cables, and every certified event bracket holds the oracle's event time;
* the compiled kernel and the numpy reference path agree, and both hold the oracle's
  solution, with four virtual reference points (every affine row a true interval) on CoGiRo
  and with the RoboCrane's automatic choice.
"""

from __future__ import annotations

import dataclasses
import pathlib
from typing import Any

import mpmath
import numpy as np
import pytest
import yaml
from mpmath import mp

from cdpr_monitor import certify, fastcert, runner
from cdpr_monitor.certify import Data, Status
from cdpr_monitor.kinematics import pose_from_unknowns, unknowns_from_pose
from cdpr_monitor.model import Model
from cdpr_monitor.params import ParamsError, configuration_label, load_case, load_robot
from cdpr_monitor.tracker import Cause
from cdpr_monitor.winch import WinchSegment
from oracles.mp_reference import load_robot_yaml, mp_event_time, mp_lengths, mp_solve_configuration
from oracles.quasi_static import equilibrium_by_energy

ROOT = pathlib.Path(__file__).resolve().parents[2]
PARAMS = ROOT / "params"
DATA = ROOT / "test" / "data"
CRANE = PARAMS / "robot_robocrane.yaml"
WIDE = DATA / "robocrane" / "case_robocrane_wide.yaml"
DPS = 50


def mpf(x: float) -> mpmath.mpf:
    return mpmath.mpf(float(x))


def _yaml(path: pathlib.Path) -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load(path.read_text())
    return data


def _write(tmp_path: pathlib.Path, data: dict[str, Any], name: str = "robot.yaml") -> pathlib.Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def oracle_robot(model: Model, path: pathlib.Path) -> dict[str, Any]:
    """The oracle's robot (read from the file itself), its pose expressed in the model's
    unknowns: the reference points as cable indices or platform-frame points."""
    robot = load_robot_yaml(path)
    robot["ref"] = [r if r is not None else [float(v) for v in model.reference_points[i]]
                    for i, r in enumerate(model.reference)]
    return robot


# -- robot files -----------------------------------------------------------------------------


def test_robocrane_automatic_reference_points() -> None:
    robot = load_robot(CRANE)
    model = Model.from_params(robot)
    assert model.reference == (0, 1, 3, None)
    assert "planar platform" in model.reference_choice and "virtual point" in model.reference_choice
    # the virtual point: on the normal through the centroid of b1, b2, b4, at their circumradius
    b = np.asarray(robot.attachment_points)
    g = (b[0] + b[1] + b[3]) / 3.0
    h = max(np.linalg.norm(b[k] - g) for k in (0, 1, 3))
    np.testing.assert_array_equal(model.reference_points[3], g + h * np.array([0.0, 0.0, 1.0]))
    # every cable is attached at a reference point: exact unit rows, shared points included
    for k, i in enumerate((0, 1, 0, 2, 1, 2)):
        e = np.eye(4)[i]
        assert np.array_equal(model.affine.lo[k], e) and np.array_equal(model.affine.hi[k], e), k


def test_declared_virtual_reference_points(tmp_path: pathlib.Path) -> None:
    data = _yaml(CRANE)
    data["robot"]["reference_points"] = [1, 2, 4, [0.0, 0.1, -0.5]]
    model = Model.from_params(load_robot(_write(tmp_path, data)))
    assert model.reference == (0, 1, 3, None)
    np.testing.assert_array_equal(model.reference_points[3], [0.0, 0.1, -0.5])
    assert model.reference_choice.startswith("declared")
    data["robot"]["reference_points"] = [[0.5, 0, 0], [0, 0.5, 0], [-0.5, -0.5, 0], [0, 0, 0.5]]
    model = Model.from_params(load_robot(_write(tmp_path, data)))
    assert model.reference == (None, None, None, None)
    assert float(np.max(model.affine.width())) > 0.0  # no attachment point is a reference point


def test_automatic_choice_on_a_spatial_platform(tmp_path: pathlib.Path) -> None:
    """Cables 1 and 2 sharing a point on CoGiRo (3D): four spread attachment points, no
    virtual one; with the file's reference points declared it is refused (real reason)."""
    data = _yaml(PARAMS / "cogiro.yaml")
    data["robot"]["cables"][1]["attachment_point"] = data["robot"]["cables"][0]["attachment_point"]
    del data["robot"]["reference_points"]
    model = Model.from_params(load_robot(_write(tmp_path, data)))
    assert None not in model.reference and len(set(model.reference)) == 4
    assert "cables 1-4: they share attachment points" in model.reference_choice


def _planar_hex(z: float = 0.0) -> dict[str, Any]:
    data = _yaml(PARAMS / "robot_6cable.yaml")
    for c in data["robot"]["cables"]:
        c["attachment_point"][2] = z
    return data


REFUSALS = [
    # (edit of the data, key named, text)
    ("crane: cables 1 and 3 declared", "robot.reference_points",
     "cables 1 and 3 share their attachment point (the platform has 3 distinct attachment points: "
     "cables 1+3, cables 2+5, cables 4+6)"),
    ("hex: planar, cables declared", "robot.reference_points", "the platform is planar"),
    ("hex: 2 distinct points", "robot.cables", "only 2 distinct attachment points"),
    ("hex: collinear points", "robot.cables", "lie (nearly) on one line"),
    ("crane: coplanar virtual points", "robot.reference_points", "are (nearly) coplanar"),
    ("crane: virtual point on cable 1", "robot.reference_points",
     "reference points 1 (cable 1) and 4 (virtual point 4) coincide"),
    ("crane: bad point", "robot.reference_points[3]", "expected a point [x, y, z] (3 numbers), got 2"),
]


@pytest.mark.parametrize(("case", "key", "text"), REFUSALS)
def test_refusals_name_the_real_reason(tmp_path: pathlib.Path, case: str, key: str, text: str) -> None:
    if case.startswith("crane"):
        data = _yaml(CRANE)
        refs = {
            "crane: cables 1 and 3 declared": [1, 2, 4, 3],
            "crane: coplanar virtual points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]],
            "crane: virtual point on cable 1": [1, 2, 4, [0.0, -0.866, 0.0]],
            "crane: bad point": [1, 2, 4, [0.0, 1.0]],
        }[case]
        data["robot"]["reference_points"] = refs
    elif case == "hex: planar, cables declared":
        data = _planar_hex()
    else:
        data = _planar_hex()
        del data["robot"]["reference_points"]
        for k, c in enumerate(data["robot"]["cables"]):
            c["attachment_point"] = ([0.5 * (k % 2), 0.0, 0.0] if case == "hex: 2 distinct points"
                                     else [0.1 * k, 0.0, 0.0])
    with pytest.raises(ParamsError) as info:
        load_robot(_write(tmp_path, data))
    msg = str(info.value)
    assert f"key '{key}'" in msg and text in msg and "robot.yaml" in msg, msg


def test_planar_platform_without_reference_points_is_accepted(tmp_path: pathlib.Path) -> None:
    data = _planar_hex()
    del data["robot"]["reference_points"]
    model = Model.from_params(load_robot(_write(tmp_path, data)))
    assert model.reference[3] is None and model.reference_points[3][2] > 0.1


# -- soundness on the RoboCrane -------------------------------------------------------------


@pytest.fixture(scope="module")
def crane_run() -> runner.RunResult:
    return runner.run_case(load_case(WIDE), 1.2, keep=True)


@pytest.fixture(scope="module")
def crane_robot(crane_run: runner.RunResult) -> dict[str, Any]:
    model = Model.from_params(load_robot(CRANE))
    return oracle_robot(model, CRANE)


def seg_dict(seg: WinchSegment) -> dict[str, Any]:
    return {"rho0": seg.length, "V0": seg.velocity, "Vc": seg.commanded, "t_a": seg.time_constant}


def _check_contains(v: certify.Verdict, sol: Any, where: str) -> None:
    assert v.box is not None and v.tensions is not None and v.margins is not None
    for i in range(12):
        assert mpf(v.box.lo[i]) <= sol.B_ref[i] <= mpf(v.box.hi[i]), f"{where}: coordinate {i}"
    for c in range(len(sol.margins)):
        if c in v.taut:
            t = sol.tensions[c]
            assert t > 0 and mpf(v.tensions.lo[c]) <= t <= mpf(v.tensions.hi[c]), f"{where}: tension {c + 1}"
        else:
            g = sol.margins[c]
            assert g > 0 and mpf(v.margins.lo[c]) <= g <= mpf(v.margins.hi[c]), f"{where}: margin {c + 1}"


def test_robocrane_run_certified(crane_run: runner.RunResult) -> None:
    """The whole run certified; 6-, 5- and 4-cable configurations; every change certified."""
    assert dict(crane_run.status_counts) == {"FEASIBLE": 1200}, crane_run.status_counts
    labels = [configuration_label(e.after) for e in crane_run.events]
    assert labels == ["23456", "3456", "13456"], labels
    assert all(e.certified for e in crane_run.events)


def test_robocrane_verdicts_hold_the_oracles(crane_run: runner.RunResult, crane_robot: dict[str, Any]) -> None:
    run = crane_run
    with_events = {k for k, r in enumerate(run.reports) if r.events}
    picks = sorted({j for k in with_events for j in (k - 1, k + 1) if 0 <= j < len(run.reports)}
                   | {int(k) for k in np.linspace(0, len(run.reports) - 1, 10)})
    p, rot = np.array([1.75, 0.0, 1.5]), np.eye(3)
    checked = energy = 0
    for k in picks:
        rep, seg = run.reports[k], run.segments[k]
        v = rep.verdict
        assert v is not None and v.status == Status.FEASIBLE, k
        for s in (v.s_lo, 0.5 * (v.s_lo + v.s_hi), v.s_hi):
            rho = mp_lengths(seg_dict(seg), s, DPS)
            sol = mp_solve_configuration(crane_robot, v.taut, rho, p, rot, dps=DPS)
            p, rot = sol.p_float(), sol.R_float()
            _check_contains(v, sol, f"segment {k}, s = {s!r}, CC {configuration_label(v.taut)}")
            checked += 1
        rho_f = [float(x) for x in rho]
        margin = min([float(sol.margins[c]) for c in range(6) if c not in v.taut], default=1.0)
        if margin > 1e-6 and min(float(t) for t in sol.tensions.values()) > 1e-3:
            _, _, taut_e, _ = equilibrium_by_energy(crane_robot, rho_f, p + 1e-3, rot,
                                                    active_tol=min(1e-7, 0.1 * margin))
            assert tuple(sorted(taut_e)) == v.taut, f"segment {k}: energy oracle finds {sorted(taut_e)}"
            energy += 1
    print(f"\n[test_geometry] RoboCrane: {checked} mp solutions inside verdicts, {energy} energy-oracle agreements")
    assert checked >= 3 * len(picks) and energy >= 8


def test_robocrane_event_brackets_hold_the_oracle(crane_run: runner.RunResult, crane_robot: dict[str, Any]) -> None:
    run = crane_run
    model = Model.from_params(load_robot(CRANE))
    checked = 0
    for k, rep in enumerate(run.reports):
        for ev in rep.events:
            if ev.t_lower <= 1e-6:  # the REACQUIRED change at t = 0 (the declared 123456 is refused)
                continue
            seg = run.segments[k]
            kind = "taut" if ev.cause == Cause.CABLE_BECAME_TAUT else "zero_tension"
            prev = run.reports[k - 1].verdict
            assert prev is not None and prev.z is not None
            pos, rot = pose_from_unknowns(model, np.asarray(prev.z[:12]))
            start = mp_solve_configuration(crane_robot, ev.before, mp_lengths(seg_dict(seg), 0.0, DPS),
                                           pos, rot, dps=DPS)
            with mp.workdps(DPS):
                lo = max(mpf(0), mpf(ev.t_lower) - mpf(seg.start) - mpf(1e-6))
                hi = min(mpf(seg.duration), mpf(ev.t_upper) - mpf(seg.start) + mpf(1e-6))
                t = mp_event_time(crane_robot, ev.before, seg_dict(seg), ev.cable, kind, lo, hi,
                                  start.p, start.R, dps=DPS)
                t_abs = mpf(seg.start) + t
                assert mpf(ev.t_lower) <= t_abs <= mpf(ev.t_upper), (ev, mpmath.nstr(t_abs, 20))
            checked += 1
    assert checked == 2


# -- kernel and reference path with virtual reference points -----------------------------------


def _virtual_cogiro_setup() -> runner.Setup:
    case = load_case(PARAMS / "paper_case.yaml")
    robot = load_robot(DATA / "robot_cogiro_virtual_refs.yaml")
    return runner.build(dataclasses.replace(case, robot=robot))


@pytest.mark.parametrize("which", ["cogiro, 4 virtual points", "robocrane, automatic"])
def test_kernel_and_reference_agree_and_hold_the_oracle(which: str, crane_run: runner.RunResult) -> None:
    if which.startswith("cogiro"):
        setup = _virtual_cogiro_setup()
        assert setup.model.reference == (None, None, None, None)
        path = DATA / "robot_cogiro_virtual_refs.yaml"
        segs = list(setup.controller.segments(0.12))
        run = [setup.tracker.process(s) for s in segs]
        # the run itself: the paper's first changes, all certified
        events = [e for r in run for e in r.events]
        assert [configuration_label(e.after) for e in events] == ["235678", "125678"], events
        assert all(e.certified for e in events)
        p0 = np.array([1.0, 0.0, 2.0])
    else:
        setup = runner.build(load_case(WIDE))
        path = CRANE
        segs, run = crane_run.segments, crane_run.reports
        p0 = np.array([1.75, 0.0, 1.5])
    robot = oracle_robot(setup.model, path)
    rng = np.random.default_rng(13)
    quiet = [k for k in range(1, len(run)) if not run[k].events]  # one configuration throughout
    picks = sorted(int(k) for k in rng.choice(quiet, size=8, replace=False))
    p, rot = p0, np.eye(3)
    for k in picks:
        seg, rep = segs[k], run[k]
        assert rep.taut is not None and rep.verdict is not None and rep.verdict.z is not None
        guess = rep.verdict.z[:12] if len(rep.taut) == 6 else rep.verdict.z
        a, b = sorted(float(x) for x in rng.uniform(0.0, seg.duration, 2))
        vr = certify.certify_configuration_reference(setup.model, Data(setup.model), rep.taut, seg, a, b, guess)
        vf = fastcert.certify_configuration_fast(setup.model, Data(setup.model), rep.taut, seg, a, b, guess)
        assert vr.status == vf.status == Status.FEASIBLE, (k, vr.reason, vf.reason)
        assert vr.box is not None and vf.box is not None
        assert np.all(np.maximum(vr.box.lo, vf.box.lo) <= np.minimum(vr.box.hi, vf.box.hi))
        for s in (a, b):
            sol = mp_solve_configuration(robot, rep.taut, mp_lengths(seg_dict(seg), s, DPS), p, rot, dps=DPS)
            p, rot = sol.p_float(), sol.R_float()
            _check_contains(vr, sol, f"{which}: reference, segment {k}")
            _check_contains(vf, sol, f"{which}: kernel, segment {k}")


def test_unknowns_of_a_virtual_point() -> None:
    """unknowns_from_pose puts the virtual point where the platform carries it."""
    model = Model.from_params(load_robot(CRANE))
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    x = unknowns_from_pose(model, np.array([0.1, 0.2, 1.5]), rot)
    np.testing.assert_allclose(x[9:], np.array([0.1, 0.2, 1.5]) + rot @ model.reference_points[3])


def test_cable_state_of_a_five_cable_verdict(crane_run: runner.RunResult) -> None:
    """A 5-cable verdict's box carries the multipliers after the 12 unknowns: the pose and
    position box of the published CableState use the 12 (the node failed on it before)."""
    from cdpr_monitor.kinematics import position_box
    from cdpr_monitor.nodes import common

    model = Model.from_params(load_robot(CRANE))
    rep = next(r for r in crane_run.reports if r.taut is not None and len(r.taut) == 5 and not r.events)
    assert rep.verdict is not None and rep.verdict.box is not None and rep.verdict.box.lo.size == 17
    msg = common.cable_state_msg(rep, model)
    assert msg.configuration == configuration_label(rep.taut)
    half = position_box(model, rep.verdict.box).rad()
    assert (msg.position_half_width.x, msg.position_half_width.y, msg.position_half_width.z) == tuple(half)
    p, _ = pose_from_unknowns(model, rep.verdict.box.mid())
    assert (msg.pose.position.x, msg.pose.position.y, msg.pose.position.z) == tuple(p)
    # float64[12]: the half widths of the 12 unknowns, not of the multipliers
    assert list(msg.attachment_box_half_width) == list(rep.verdict.box[:12].rad())
