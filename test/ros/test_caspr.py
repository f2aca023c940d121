"""CASPR's model files (issue 21, item 2, and CASPR's trajectory XML of item 1): every robot in
params/caspr/models loaded or refused with the reason, CASPR's conventions (XYZ Euler angles,
attachment references, cable sets, time definitions, the quintic spline), one-line refusals of
out-of-scope models and hostile XML naming the file and the element, case files naming a CASPR
model, and the installed share holding the files.

The expected values are computed here independently of cdpr_monitor.caspr (xml.etree and numpy
on the raw text, rotation matrices built from their axis-angle form), not taken from its output.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from cdpr_monitor import caspr
from cdpr_monitor.params import ParamsError, load_case, load_robot

REPO = Path(__file__).resolve().parents[2]
PARAMS = REPO / "params"
MODELS = PARAMS / "caspr" / "models"

#: every model folder shipped, and what loading its default cable set gives: (cables, reference
#: choice) or the refusal's reason.  The table of docs/caspr.md.
EXPECTED = {
    "CoGiRo": (8, "cables 1, 2, 3, 4 (default)"),
    "FAST": (6, "automatic: cables 1, 5, 3 and the virtual point"),
    "IPAnema_2": (8, "automatic: cables 1, 7, 8, 3"),
    "SEGESTA": (10, "automatic: cables 1, 4, 7, 10"),
    "The_Cable_Robot_Simulator": (8, "cables 1, 2, 3, 4 (default)"),
}


def _axis_angle(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    k = np.array(axis, dtype=float)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def _vec(text: str | None) -> np.ndarray:
    return np.array([float(v) for v in (text or "").split()])


def _raw_cables(folder: Path, cable_set: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Exit points and platform points (joint frame) read straight from the XML text."""
    name = folder.name
    body = ET.parse(folder / f"{name}_bodies.xml").getroot()
    com = _vec(body.find("links/link_rigid/physical/com_location").text)  # type: ignore[union-attr]
    root = ET.parse(folder / f"{name}_cables.xml").getroot()
    wanted = cable_set or root.get("default_cable_set")
    cset = next(s for s in root.findall("cable_set") if s.get("id") == wanted)
    a, b = [], []
    for cable in cset.findall("cable_ideal"):
        atts = {int(x.findtext("link") or -1): _vec(x.findtext("location")) for x in cable.iter("attachment")}
        a.append(atts[0])
        b.append(atts[1] + (com if cable.get("attachment_reference") == "com" else 0.0))
    return np.array(a), np.array(b)


# --------------------------------------------------------------------------- the shipped models


def test_every_shipped_model_is_listed() -> None:
    assert sorted(p.name for p in MODELS.iterdir() if p.is_dir()) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_shipped_model_loads_with_casprs_numbers(name: str) -> None:
    folder = MODELS / name
    robot = caspr.load_caspr_model(folder)
    n, choice = EXPECTED[name]
    assert robot.n_cables == n
    assert robot.reference_choice.startswith(choice), robot.reference_choice
    a, b = _raw_cables(folder)
    np.testing.assert_array_equal(robot.exit_points, a)
    np.testing.assert_array_equal(robot.attachment_points, b)
    body = ET.parse(folder / f"{name}_bodies.xml").getroot()
    assert robot.platform_mass == float(body.findtext("links/link_rigid/physical/mass") or "nan")
    np.testing.assert_array_equal(robot.gravity, [0.0, 0.0, -9.81])
    lo, hi = robot.cable_length_range
    span = max(float(np.linalg.norm(x - y)) for x in a for y in a)
    assert lo == 0.0 and hi == pytest.approx(10.0 * span)


def test_named_cable_sets_and_unknown_ones() -> None:
    ip = MODELS / "IPAnema_2"
    default = caspr.load_caspr_model(ip)
    iros = caspr.load_caspr_model(ip, "IROS_CASPR_2016")
    a, b = _raw_cables(ip, "IROS_CASPR_2016")
    np.testing.assert_array_equal(iros.attachment_points, b)
    assert not np.array_equal(default.attachment_points, iros.attachment_points)
    assert iros.name == "IPAnema_2:IROS_CASPR_2016"
    sim = caspr.load_caspr_model(MODELS / "The_Cable_Robot_Simulator", "normal")
    np.testing.assert_array_equal(sim.attachment_points, _raw_cables(MODELS / "The_Cable_Robot_Simulator", "normal")[1])
    with pytest.raises(caspr.CasprError) as e:
        caspr.load_caspr_model(ip, "nope")
    msg = str(e.value)
    assert "\n" not in msg and "IPAnema_2_cables.xml" in msg and "<cables>" in msg
    assert "unknown cable set 'nope' (cable sets: original, IROS_CASPR_2016)" in msg


def test_cogiro_matches_the_projects_cogiro_yaml() -> None:
    """CASPR's CoGiRo and params/cogiro.yaml (docs/data/cogiro.md) carry the same numbers."""
    c = caspr.load_caspr_model(MODELS / "CoGiRo")
    y = load_robot(PARAMS / "cogiro.yaml")
    for field in ("exit_points", "attachment_points", "centre_of_mass", "gravity", "home_position"):
        np.testing.assert_array_equal(getattr(c, field), getattr(y, field), err_msg=field)
    assert c.platform_mass == y.platform_mass and c.tension_limits == y.tension_limits
    assert c.reference_indices == y.reference_indices == (0, 1, 2, 3)


# --------------------------------------------------------------------------- conventions


def test_euler_xyz_is_intrinsic_x_then_y_then_z() -> None:
    """CASPR's SphericalEulerXYZ: R = Rx(a) Ry(b) Rz(g), platform to world."""
    a, b, g = 0.3, -0.7, 1.1
    expected = _axis_angle((1, 0, 0), a) @ _axis_angle((0, 1, 0), b) @ _axis_angle((0, 0, 1), g)
    np.testing.assert_allclose(caspr.rotation_from_euler_xyz(np.array([a, b, g])), expected, atol=1e-15)
    # a platform x axis rotated by g about z only: world (cos g, sin g, 0)
    np.testing.assert_allclose(caspr.rotation_from_euler_xyz(np.array([0, 0, g]))[:, 0],
                               [math.cos(g), math.sin(g), 0.0], atol=1e-15)


def _write_model(folder: Path, *, joint: str = "SPATIAL_EULER_XYZ", links: int = 1, reference: str = "joint",
                 sets: str = "", mass: str = "2.0", com: str = "0.1 0.2 0.3", cables: str | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    link = (f'<link_rigid num="{{k}}" name="L{{k}}"><joint type="{joint}" q_initial="0 0 1 0 0 0" '
            'q_min="-1 -1 0 -3 -3 -3" q_max="1 1 2 3 3 3"/>'
            f"<physical><mass>{mass}</mass><com_location>{com}</com_location></physical>"
            "<parent><num>0</num><location>0 0 0</location></parent></link_rigid>")
    (folder / f"{folder.name}_bodies.xml").write_text(
        "<bodies_system><links>" + "".join(link.replace("{k}", str(k + 1)) for k in range(links))
        + "</links></bodies_system>")
    base = [(-2, -2, 3), (2, -2, 3), (2, 2, 3), (-2, 2, 3), (-2, 0, 3), (2, 0, 3)]
    plat = [(0.5, 0.0, 0.0), (0.0, 0.5, 0.1), (-0.5, 0.0, 0.3), (0.0, -0.5, 0.6), (0.2, 0.2, 0.0), (-0.2, -0.2, 0.0)]
    body = "".join(
        f'<cable_ideal name="cable {i + 1}" attachment_reference="{reference}"><properties>'
        "<force_min>1</force_min><force_max>100</force_max></properties><attachments>"
        f"<attachment><link>0</link><location>{' '.join(map(str, a))}</location></attachment>"
        f"<attachment><link>1</link><location>{' '.join(map(str, b))}</location></attachment>"
        "</attachments></cable_ideal>" for i, (a, b) in enumerate(zip(base, plat, strict=True)))
    (folder / f"{folder.name}_cables.xml").write_text(
        cables if cables is not None else
        f'<cables default_cable_set="one"><cable_set id="one">{body}</cable_set>{sets}</cables>')
    return folder


def test_attachment_reference_com_adds_the_centre_of_mass(tmp_path: Path) -> None:
    joint = caspr.load_caspr_model(_write_model(tmp_path / "J"))
    com = caspr.load_caspr_model(_write_model(tmp_path / "C", reference="com"))
    np.testing.assert_allclose(com.attachment_points, joint.attachment_points + np.array([0.1, 0.2, 0.3]), atol=1e-15)
    np.testing.assert_array_equal(com.centre_of_mass, [0.1, 0.2, 0.3])
    assert joint.tension_limits == (1.0, 100.0)
    np.testing.assert_array_equal(joint.home_position, [0.0, 0.0, 1.0])


# --------------------------------------------------------------------------- refusals


def _refusal(folder: Path, *words: str, cable_set: str | None = None) -> str:
    with pytest.raises(caspr.CasprError) as e:
        caspr.load_caspr_model(folder, cable_set)
    msg = str(e.value)
    assert "\n" not in msg and len(msg) < 400, msg
    for w in words:
        assert w in msg, msg
    return msg


def test_out_of_scope_models_are_refused_with_the_reason(tmp_path: Path) -> None:
    _refusal(_write_model(tmp_path / "P", joint="PLANAR_XY"), "P_bodies.xml", "<joint>",
             "planar models are out of scope")
    _refusal(_write_model(tmp_path / "M", links=2), "M_bodies.xml", "<links>", "multi-link models are out of scope")
    _refusal(_write_model(tmp_path / "Q", joint="SPATIAL_QUATERNION"), "Q_bodies.xml",
             "joint type 'SPATIAL_QUATERNION' is out of scope (only SPATIAL_EULER_XYZ)")
    spring = _write_model(tmp_path / "S")
    text = (spring / "S_cables.xml").read_text().replace("cable_ideal", "cable_linear_spring")
    (spring / "S_cables.xml").write_text(text)
    _refusal(spring, "S_cables.xml", "cable_linear_spring", "out of scope")
    _refusal(_write_model(tmp_path / "U"), "U_cables.xml", "unknown cable set 'x' (cable sets: one)", cable_set="x")


def test_missing_and_non_numeric_fields_name_file_and_element(tmp_path: Path) -> None:
    _refusal(_write_model(tmp_path / "A", mass="heavy"), "A_bodies.xml", "<physical>/mass", "not a number: 'heavy'")
    _refusal(_write_model(tmp_path / "B", mass="-1"), "B_bodies.xml", "positive mass")
    _refusal(_write_model(tmp_path / "C", com="0 0"), "C_bodies.xml", "com_location", "expected 3 numbers, got 2")
    _refusal(_write_model(tmp_path / "D", com="0 nan 0"), "D_bodies.xml", "not a finite number")
    d = _write_model(tmp_path / "E")
    (d / "E_cables.xml").write_text((d / "E_cables.xml").read_text().replace("<force_max>100</force_max>", "", 1))
    _refusal(d, "E_cables.xml", "<cable_ideal name='cable 1'>/<properties>", "missing element <force_max>")
    f = _write_model(tmp_path / "F")
    (f / "F_bodies.xml").write_text((f / "F_bodies.xml").read_text().replace("<mass>2.0</mass>", ""))
    _refusal(f, "F_bodies.xml", "missing element <mass>")
    g = _write_model(tmp_path / "G", cables='<cables default_cable_set="one"><cable_set id="one"/></cables>')
    _refusal(g, "G_cables.xml", "expected at least 6 cables, got 0")
    many = "<cable_ideal/>" * 5000
    h = _write_model(tmp_path / "H",
                     cables=f'<cables default_cable_set="one"><cable_set id="one">{many}</cable_set></cables>')
    _refusal(h, "H_cables.xml", "<cable_set id='one'>", "5000 cables: more than 64 are not read")


def test_hostile_xml_is_refused_in_one_line(tmp_path: Path) -> None:
    bomb = ('<?xml version="1.0"?><!DOCTYPE bodies_system [<!ENTITY a "aaaaaaaaaa">'
            '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">]>'
            "<bodies_system>&c;</bodies_system>")
    cases = {
        "entities": (bomb, "internal DTD subset"),
        "external": ('<?xml version="1.0"?><!DOCTYPE bodies_system SYSTEM "file:///etc/passwd">'
                     "<bodies_system>&x;</bodies_system>", "not"),
        "huge": ("<bodies_system>" + " " * (2 << 20) + "</bodies_system>", "larger than"),
        "root": ("<cables/>", "<cables>: wrong root element (a CASPR bodies_system file has <bodies_system>)"),
        "broken": ("<bodies_system><links>", "not well-formed"),
        "deep": ("<bodies_system>" + "<a>" * 100 + "</a>" * 100 + "</bodies_system>", "nested more than"),
    }
    for name, (text, why) in cases.items():
        folder = _write_model(tmp_path / name)
        (folder / f"{name}_bodies.xml").write_text(text)
        msg = _refusal(folder, f"{name}_bodies.xml", why)
        assert "&" not in msg or name == "external"


def test_a_wrong_cables_root_and_a_missing_file(tmp_path: Path) -> None:
    folder = _write_model(tmp_path / "R", cables="<bodies_system/>")
    _refusal(folder, "R_cables.xml", "wrong root element")
    (folder / "R_cables.xml").unlink()
    _refusal(folder, "R_cables.xml", "file not found")
    with pytest.raises(caspr.CasprError, match="not a folder"):
        caspr.load_caspr_model(tmp_path / "nothing")


# --------------------------------------------------------------------------- trajectories


def _write_traj(path: Path, body: str, kind: str = "quintic_spline_trajectory", timing: str = "relative") -> Path:
    path.write_text(f'<trajectories><joint_trajectories><{kind} id="t" time_definition="{timing}" '
                    f'time_step="0.01"><points>{body}</points></{kind}></joint_trajectories></trajectories>')
    return path


def _point(q: str, time: str | None = None, qd: str = "0 0 0 0 0 0", qdd: str = "0 0 0 0 0 0") -> str:
    t = f' time="{time}"' if time is not None else ""
    return f"<point{t}><q>{q}</q><q_dot>{qd}</q_dot><q_ddot>{qdd}</q_ddot></point>"


def _quintic(y0: float, v0: float, a0: float, y1: float, v1: float, a1: float, h: float, u: float) -> float:
    """The quintic with the given end values, derivatives (solved here with numpy), at u in [0, h]."""
    m = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, h, h**2, h**3, h**4, h**5], [0, 1, 2 * h, 3 * h**2, 4 * h**3, 5 * h**4],
                  [0, 0, 2, 6 * h, 12 * h**2, 20 * h**3]], dtype=float)
    c = np.linalg.solve(m, [y0, v0, a0, y1, v1, a1])
    return float(sum(c[k] * u**k for k in range(6)))


def test_relative_and_absolute_times_and_the_spline(tmp_path: Path) -> None:
    pts = [("0 0 1 0 0 0", None, "0 0 0 0 0 0", "0 0 0 0 0 0"),
           ("1 2 1.5 0.2 -0.1 0.4", "2.0", "0.5 0 -0.2 0 0 0", "0 0.1 0 0 0 0"),
           ("1.5 2 1 0 0 0", "1.0", "0 0 0 0 0 0", "0 0 0 0 0 0")]
    rel = caspr.load_caspr_trajectory(_write_traj(tmp_path / "r.xml", "".join(_point(*p) for p in pts)), "t")
    absolute = [(q, {"2.0": "2.0", "1.0": "3.0"}.get(t or "", t), qd, qdd) for q, t, qd, qdd in pts]
    ab = caspr.load_caspr_trajectory(_write_traj(tmp_path / "a.xml", "".join(_point(*p) for p in absolute),
                                                 timing="absolute"), "t")
    np.testing.assert_array_equal(rel.times, [0.0, 2.0, 3.0])
    np.testing.assert_array_equal(ab.times, rel.times)
    assert rel.duration == 3.0
    q = [_vec(p[0]) for p in pts]
    qd = [_vec(p[2]) for p in pts]
    qdd = [_vec(p[3]) for p in pts]
    for t in (0.0, 0.3, 1.0, 1.7, 2.0, 2.4, 3.0, 5.0):
        i = 0 if t < 2.0 else 1
        t0, t1 = rel.times[i], rel.times[i + 1]
        u = min(t, t1) - t0
        expected_p = [_quintic(q[i][c], qd[i][c], qdd[i][c], q[i + 1][c], qd[i + 1][c], qdd[i + 1][c], t1 - t0, u)
                      for c in range(3)]
        # CASPR's orientation: R_i times the axis-angle of R_i^T R_{i+1}, angle scaled by the
        # quintic time law s(u / h) = 10 x^3 - 15 x^4 + 6 x^5
        ri, rj = (caspr.rotation_from_euler_xyz(q[k][3:]) for k in (i, i + 1))
        rel_rot = ri.T @ rj
        angle = math.acos(max(-1.0, min(1.0, (np.trace(rel_rot) - 1) / 2)))
        axis = np.array([rel_rot[2, 1] - rel_rot[1, 2], rel_rot[0, 2] - rel_rot[2, 0], rel_rot[1, 0] - rel_rot[0, 1]])
        x = u / (t1 - t0)
        s = 10 * x**3 - 15 * x**4 + 6 * x**5
        expected_r = ri @ _axis_angle(tuple(axis / np.linalg.norm(axis)), s * angle)
        for traj in (rel, ab):
            p, r = traj.pose(t)
            np.testing.assert_allclose(p, expected_p, atol=1e-12, err_msg=f"t = {t}")
            np.testing.assert_allclose(r, expected_r, atol=1e-12, err_msg=f"t = {t}")
    # at a point the Euler angles give the rotation exactly as CASPR's RelRotationMatrix
    np.testing.assert_allclose(rel.pose(2.0)[1], caspr.rotation_from_euler_xyz(q[1][3:]), atol=1e-15)


def _traj_refusal(path: Path, *words: str, tid: str = "t", q_range: tuple[np.ndarray, np.ndarray] | None = None
                  ) -> None:
    with pytest.raises(caspr.CasprError) as e:
        caspr.load_caspr_trajectory(path, tid, q_range)
    msg = str(e.value)
    assert "\n" not in msg and len(msg) < 400 and path.name in msg, msg
    for w in words:
        assert w in msg, msg


def test_trajectory_refusals(tmp_path: Path) -> None:
    two = _point("0 0 1 0 0 0") + _point("1 0 1 0 0 0", "1.0")
    _traj_refusal(_write_traj(tmp_path / "k.xml", two, kind="cubic_spline_trajectory"),
                  "trajectory kind <cubic_spline_trajectory> is not supported (only quintic_spline_trajectory)")
    _traj_refusal(_write_traj(tmp_path / "i.xml", two), "no trajectory 'x' (trajectories: t)", tid="x")
    _traj_refusal(_write_traj(tmp_path / "d.xml", two, timing="sometimes"), "time_definition 'sometimes'")
    _traj_refusal(_write_traj(tmp_path / "one.xml", _point("0 0 1 0 0 0")), "fewer than two points (1)")
    _traj_refusal(_write_traj(tmp_path / "w.xml", _point("0 0 1 0 0 0") + _point("1 0 1 0 0 0", "0.0")),
                  "<point> 2", "times not increasing")
    spin = _point("0 0 1 0 0 0") + _point("1 0 1 0 0 0", "1", qd="0 0 0 0.1 0 0")
    _traj_refusal(_write_traj(tmp_path / "a.xml", spin),
                  "<point> 2", "non-zero angular q_dot / q_ddot")
    _traj_refusal(_write_traj(tmp_path / "n.xml", _point("0 0 1 0 0 0") + _point("1 0 x 0 0 0", "1")),
                  "<point> 2/q", "not a number: 'x'")
    _traj_refusal(_write_traj(tmp_path / "t.xml", _point("0 0 1 0 0 0") + _point("1 0 1 0 0 0")),
                  "missing attribute 'time'")
    _traj_refusal(_write_traj(tmp_path / "q.xml", two), "<point> 2/q",
                  "coordinate 1 = 1 outside the robot's joint range",
                  q_range=(np.array([-0.5, -0.5, 0.0, -3, -3, -3]), np.array([0.5, 0.5, 2.0, 3, 3, 3])))
    many = "".join(f'<quintic_spline_trajectory id="t{k}" time_definition="relative"/>' for k in range(100))
    (tmp_path / "many.xml").write_text(f"<trajectories><joint_trajectories>{many}</joint_trajectories></trajectories>")
    _traj_refusal(tmp_path / "many.xml", "no trajectory 'x' (trajectories: t0, t1,", "(100 in all)", tid="x")
    (tmp_path / "root.xml").write_text("<cables/>")
    _traj_refusal(tmp_path / "root.xml", "wrong root element")


def test_casprs_own_trajectories_load() -> None:
    """Every trajectory of the shipped files loads, inside its robot's joint range."""
    loaded = {}
    for folder in sorted(MODELS.iterdir()):
        bodies, _, trajs = caspr.caspr_model_files(folder)
        root = ET.parse(trajs).getroot()
        for e in root.iter("quintic_spline_trajectory"):
            tr = caspr.load_caspr_trajectory(trajs, e.get("id", ""), caspr.joint_range(bodies))
            loaded[(folder.name, tr.id)] = tr.duration
            first = _vec(e.find("points/point/q").text)  # type: ignore[union-attr]
            p, r = tr.pose(0.0)
            np.testing.assert_array_equal(p, first[:3])
            np.testing.assert_allclose(r, caspr.rotation_from_euler_xyz(first[3:]), atol=1e-15)
    assert loaded == {("CoGiRo", "general_1"): 4.0, ("CoGiRo", "general_2"): 4.0, ("CoGiRo", "general_3"): 4.0,
                      ("CoGiRo", "long_stable"): 18.0, ("IPAnema_2", "traj_1"): 1.0, ("IPAnema_2", "traj_z_up"): 1.0,
                      ("IPAnema_2", "traj_y_up_slow"): 5.0, ("The_Cable_Robot_Simulator", "traj_1"): 8.0}


# --------------------------------------------------------------------------- case files


def test_a_case_file_names_a_caspr_model(tmp_path: Path) -> None:
    for name in ("controller.yaml", "tracker.yaml", "trajectory_circle.yaml"):
        (tmp_path / name).write_text((PARAMS / name).read_text())
    models = (PARAMS / "caspr" / "models").resolve()
    (tmp_path / "case.yaml").write_text(
        f"case:\n  name: c\n  robot: {models / 'IPAnema_2'}\n  cable_set: IROS_CASPR_2016\n"
        "  controller: controller.yaml\n  trajectory: trajectory_circle.yaml\n  tracker: tracker.yaml\n")
    case = load_case(tmp_path / "case.yaml")
    assert case.robot.name == "IPAnema_2:IROS_CASPR_2016" and case.robot.n_cables == 8
    (tmp_path / "bad.yaml").write_text((tmp_path / "case.yaml").read_text().replace("IROS_CASPR_2016", "nope"))
    with pytest.raises(ParamsError) as e:
        load_case(tmp_path / "bad.yaml")
    msg = str(e.value)
    assert "\n" not in msg and "key 'case.robot'" in msg and "unknown cable set 'nope'" in msg
    (tmp_path / "yaml.yaml").write_text(
        "case:\n  name: c\n  robot: controller.yaml\n  cable_set: x\n  controller: controller.yaml\n"
        "  trajectory: trajectory_circle.yaml\n  tracker: tracker.yaml\n")
    with pytest.raises(ParamsError, match=r"key 'case\.cable_set': a cable set is chosen only for a CASPR model"):
        load_case(tmp_path / "yaml.yaml")


@pytest.mark.parametrize("case_file", ["case_caspr_cogiro.yaml", "case_caspr_ipanema2.yaml"])
def test_shipped_caspr_cases_load(case_file: str) -> None:
    """The shipped CASPR cases load: a CASPR robot and a trajectory file of kind ``caspr``."""
    case = load_case(PARAMS / case_file)
    assert case.robot.source.startswith("CASPR model")
    assert case.trajectory.kind == "caspr" and case.trajectory.duration > 0.0


def test_installed_share_holds_the_caspr_files(install_dir: Path) -> None:
    """setup.py's data_files install params/caspr/** (what `ros2 run` finds in the share)."""
    share = install_dir / "cdpr_monitor" / "share" / "cdpr_monitor" / "params" / "caspr"
    shipped = sorted(p.relative_to(PARAMS / "caspr") for p in (PARAMS / "caspr").rglob("*") if p.is_file())
    installed = sorted(p.relative_to(share) for p in share.rglob("*") if p.is_file())
    assert installed == shipped
    robot = caspr.load_caspr_model(share / "models" / "CoGiRo")
    assert robot.n_cables == 8
