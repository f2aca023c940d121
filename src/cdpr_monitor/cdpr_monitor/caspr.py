"""Robots and trajectories from CASPR's model files (CASPR: the MATLAB cable-robot analysis
platform, github.com/darwinlau/CASPR, ``data/model_config/``; copies in ``params/caspr/``).

What is read, with CASPR's own conventions (from its loaders: ``SpatialEulerXYZ``,
``SphericalEulerXYZ``, ``CableModelIdeal``, ``CableAttachmentPoint``, ``JointTrajectory``):

* **bodies file** (root ``<bodies_system>``): one ``<link_rigid>`` with a ``SPATIAL_EULER_XYZ``
  joint: ``q = (x, y, z, a, b, g)``, the position (m, world frame) of the joint frame (= the
  platform frame here) and XYZ Euler angles (rad): ``R = Rx(a) Ry(b) Rz(g)`` (rotations about the
  moving x, then y, then z axes: intrinsic X-Y'-Z''), the rotation platform to world;
  ``<mass>`` (kg), ``<com_location>`` (m, platform frame, from the joint), ``q_initial``,
  ``q_min``/``q_max``.  Inertia is not used (the certifier's model is quasi-static).
* **cables file** (root ``<cables>``): ``cable_set``s (``default_cable_set`` names the default);
  each ``<cable_ideal>`` has two ``<attachment>``s, ``<link>`` 0 = the base (exit point A_i,
  world frame) and ``<link>`` 1 = the platform (attachment point b_i); with
  ``attachment_reference="joint"`` the platform location is in the platform (joint) frame, with
  ``"com"`` it is relative to the centre of mass (b_i = com_location + location); force limits
  ``<force_min>``/``<force_max>`` (N).
* **trajectories file** (root ``<trajectories>``): ``<joint_trajectories>`` holding
  ``quintic_spline_trajectory`` entries: ``<point>``s with ``<q>``, ``<q_dot>``, ``<q_ddot>``;
  ``time_definition`` ``relative`` (each point's ``time`` is the duration since the previous
  point) or ``absolute``; the first point is at t = 0 whatever its ``time`` (as in CASPR).
  Between two points the position follows, per coordinate, the quintic with the points'
  positions, velocities and accelerations; the orientation follows CASPR's
  ``SphericalEulerXYZ`` spline: ``R(t) = R_i exp(s(u) log(R_i^T R_{i+1}))`` with the quintic
  ``s(u) = 10 u^3 - 15 u^4 + 6 u^5`` (CASPR interpolates the axis-angle of the relative rotation,
  not each Euler angle, and refuses non-zero angular ``q_dot`` / ``q_ddot``: so does this module).

Gravity is CASPR's: 9.81 m/s^2 along -z of the world frame.  What CASPR does not give is
derived as :func:`cdpr_monitor.params.load_robot` derives it for a YAML robot without the key:
the cable length range ``[0, 10 D]`` (D = the largest distance between two exit points), the
plausible winch speed, and the 4 reference points (automatic choice).  The robot's tension limits
are the range valid for every cable (largest ``force_min``, smallest ``force_max``; informative).

Out of scope (refused with the reason): planar models, models with more than one link, joints
other than ``SPATIAL_EULER_XYZ``, cables other than ``cable_ideal`` or through more than two
points, a platform not attached to the base frame at its origin; trajectory kinds other than
``quintic_spline_trajectory``.  Every refusal is one line naming the file and the element.
Files are read with :func:`cdpr_monitor.xmlfile.read_xml` (bounded size, no entities).

This module does not import rclpy.
"""

from __future__ import annotations

import math
import os
import pathlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from . import params as _params
from .params import RobotParams
from .waypoints import WaypointsError, WaypointTrajectory
from .xmlfile import XmlFileError, read_xml

__all__ = [
    "GRAVITY",
    "SUPPORTED_JOINT",
    "CasprError",
    "CasprTrajectory",
    "caspr_model_files",
    "joint_range",
    "load_caspr_model",
    "load_caspr_robot",
    "load_caspr_trajectory",
    "rotation_from_euler_xyz",
]

PathLike = str | os.PathLike[str]

#: Gravity acceleration of CASPR's models, m/s^2, world frame (z up).
GRAVITY = (0.0, 0.0, -9.81)
#: The one joint type read (6 degrees of freedom: position and XYZ Euler angles).
SUPPORTED_JOINT = "SPATIAL_EULER_XYZ"
#: CASPR's planar joint types (3 degrees of freedom): refused, out of scope.
PLANAR_JOINTS = ("PLANAR_XY", "PLANAR_XZ", "PLANAR_YZ")
#: Most cables of a cable set read (CASPR's models have 6 to 10): a file within the size bound
#: could otherwise hold thousands, and the reference-point choice is quadratic in their number.
MAX_CABLES = 64


class CasprError(ValueError):
    """A CASPR file that is not read (one line: the file, the element and why)."""


# --------------------------------------------------------------------------- helpers


def _fail(path: pathlib.Path, where: str, why: str) -> CasprError:
    return CasprError(f"{path}: {where}: {why}")


def _read(path: PathLike, root_tag: str) -> tuple[pathlib.Path, ET.Element]:
    p = pathlib.Path(path)
    try:
        root = read_xml(p)
    except XmlFileError as e:
        raise CasprError(str(e)) from None
    if root.tag != root_tag:
        raise _fail(p, f"<{_short(root.tag)}>", f"wrong root element (a CASPR {root_tag} file has <{root_tag}>)")
    return p, root


def _short(text: str, limit: int = 60) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _child(path: pathlib.Path, elem: ET.Element, tag: str, where: str) -> ET.Element:
    found = elem.find(tag)
    if found is None:
        raise _fail(path, where, f"missing element <{tag}>")
    return found


def _numbers(path: pathlib.Path, text: str | None, size: int, where: str) -> np.ndarray:
    """``size`` finite numbers separated by blanks (CASPR's vectors)."""
    parts = (text or "").split()
    if len(parts) != size:
        raise _fail(path, where, f"expected {size} number{'s' if size > 1 else ''}, got {len(parts)} "
                                 f"({_short(text or '')!r})")
    out = []
    for part in parts:
        try:
            v = float(part)
        except ValueError:
            raise _fail(path, where, f"not a number: {_short(part)!r}") from None
        if not math.isfinite(v):
            raise _fail(path, where, f"not a finite number: {_short(part)!r}")
        out.append(v)
    return np.array(out, dtype=np.float64)


def _text_numbers(path: pathlib.Path, elem: ET.Element, tag: str, size: int, where: str) -> np.ndarray:
    child = _child(path, elem, tag, where)
    return _numbers(path, child.text, size, f"{where}/{tag}")


def _attr_numbers(path: pathlib.Path, elem: ET.Element, name: str, size: int, where: str) -> np.ndarray:
    value = elem.get(name)
    if value is None:
        raise _fail(path, where, f"missing attribute {name!r}")
    return _numbers(path, value, size, f"{where} {name}")


def _names(ids: list[str], limit: int = 12) -> str:
    """Ids for a message: at most ``limit`` of them, each cut short (a refusal stays one line)."""
    shown = ", ".join(_short(i, 40) for i in ids[:limit])
    return (shown + f", ... ({len(ids)} in all)" if len(ids) > limit else shown) or "none"


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def rotation_from_euler_xyz(angles: np.ndarray) -> np.ndarray:
    """CASPR's ``SphericalEulerXYZ.RelRotationMatrix``: ``Rx(a) Ry(b) Rz(g)`` (platform to world)
    for the XYZ Euler angles ``(a, b, g)`` (rad; intrinsic x, then y', then z'')."""
    a, b, g = (float(v) for v in angles)
    ca, sa, cb, sb, cg, sg = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(g), math.sin(g)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    rz = np.array([[cg, -sg, 0.0], [sg, cg, 0.0], [0.0, 0.0, 1.0]])
    out: np.ndarray = rx @ ry @ rz
    return out


# --------------------------------------------------------------------------- bodies


@dataclass(frozen=True)
class _Body:
    name: str
    mass: float
    com: np.ndarray
    q_initial: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray


def _body(bodies_xml: PathLike) -> tuple[pathlib.Path, _Body]:
    path, root = _read(bodies_xml, "bodies_system")
    links = _child(path, root, "links", "<bodies_system>")
    rigid = [e for e in links if e.tag == "link_rigid"]
    others = sorted({e.tag for e in links if e.tag != "link_rigid"})
    if others:
        raise _fail(path, "<links>", f"link kind <{others[0]}> is out of scope (one <link_rigid> platform only)")
    if len(rigid) != 1:
        raise _fail(path, "<links>", f"{len(rigid)} <link_rigid> elements: multi-link models are out of scope "
                                     "(one rigid platform only)" if rigid else "no <link_rigid> element")
    link = rigid[0]
    where = f"<link_rigid num={link.get('num', '?')!r}>"
    joint = _child(path, link, "joint", where)
    jtype = joint.get("type")
    if jtype is None:
        raise _fail(path, f"{where}/<joint>", "missing attribute 'type'")
    if jtype in PLANAR_JOINTS:
        raise _fail(path, f"{where}/<joint>", f"joint type {jtype}: planar models are out of scope "
                                               f"(only {SUPPORTED_JOINT}, a spatial 6-dof platform)")
    if jtype != SUPPORTED_JOINT:
        raise _fail(path, f"{where}/<joint>", f"joint type {_short(jtype)!r} is out of scope (only {SUPPORTED_JOINT})")
    jw = f"{where}/<joint>"
    q_initial = _attr_numbers(path, joint, "q_initial", 6, jw) if joint.get("q_initial") is not None else np.zeros(6)
    q_min = _attr_numbers(path, joint, "q_min", 6, jw) if joint.get("q_min") is not None else np.full(6, -math.inf)
    q_max = _attr_numbers(path, joint, "q_max", 6, jw) if joint.get("q_max") is not None else np.full(6, math.inf)
    bad = np.flatnonzero(q_min >= q_max)
    if bad.size:
        i = int(bad[0])
        raise _fail(path, jw, f"q_min[{i}] = {q_min[i]:g} is not below q_max[{i}] = {q_max[i]:g}")
    physical = _child(path, link, "physical", where)
    pw = f"{where}/<physical>"
    mass = float(_text_numbers(path, physical, "mass", 1, pw)[0])
    if mass <= 0.0:
        raise _fail(path, f"{pw}/mass", f"expected a positive mass (kg), got {mass:g}")
    com = _text_numbers(path, physical, "com_location", 3, pw)
    parent = link.find("parent")
    if parent is not None:
        num = parent.find("num")
        if num is not None and (num.text or "").strip() not in ("0", ""):
            raise _fail(path, f"{where}/<parent>", "a platform whose parent is another link is out of scope")
        loc = parent.find("location")
        if loc is not None and np.any(_numbers(path, loc.text, 3, f"{where}/<parent>/location") != 0.0):
            raise _fail(path, f"{where}/<parent>/location",
                        "a platform joint away from the base frame's origin is out of scope (expected 0 0 0)")
    name = link.get("name") or ""
    return path, _Body(name, mass, _frozen(com), _frozen(q_initial), _frozen(q_min), _frozen(q_max))


def joint_range(bodies_xml: PathLike) -> tuple[np.ndarray, np.ndarray]:
    """``(q_min, q_max)`` (6,) of the platform joint of a CASPR bodies file: position (m, world
    frame) and XYZ Euler angles (rad); -inf / inf where the file gives none."""
    _, body = _body(bodies_xml)
    return body.q_min, body.q_max


# --------------------------------------------------------------------------- cables


def _cable_set(path: pathlib.Path, root: ET.Element, cable_set: str | None) -> ET.Element:
    sets = [e for e in root if e.tag == "cable_set"]
    ids = [e.get("id", "") for e in sets]
    wanted = cable_set if cable_set is not None else root.get("default_cable_set")
    if wanted is None:
        raise _fail(path, "<cables>", "no cable set named and no attribute 'default_cable_set' "
                                      f"(cable sets: {_names(ids)})")
    for e, i in zip(sets, ids, strict=True):
        if i == wanted:
            return e
    what = "cable set" if cable_set is not None else "default_cable_set"
    raise _fail(path, "<cables>", f"unknown {what} {_short(wanted)!r} (cable sets: {_names(ids)})")


def _cables(path: pathlib.Path, cset: ET.Element, com: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, tuple[float, float] | None]:
    sw = f"<cable_set id={cset.get('id')!r}>"
    exits, attachments, lows, highs = [], [], [], []
    if len(cset) > MAX_CABLES:
        raise _fail(path, sw, f"{len(cset)} cables: more than {MAX_CABLES} are not read")
    for k, cable in enumerate(list(cset)):
        cw = f"{sw}/<{cable.tag} name={cable.get('name', str(k + 1))!r}>"
        if cable.tag != "cable_ideal":
            raise _fail(path, cw, f"cable kind <{_short(cable.tag)}> is out of scope (only <cable_ideal>)")
        ref = cable.get("attachment_reference")
        if ref not in ("joint", "com"):
            raise _fail(path, cw, f"attachment_reference {ref!r}: expected 'joint' or 'com'")
        props = _child(path, cable, "properties", cw)
        f_min = float(_text_numbers(path, props, "force_min", 1, f"{cw}/<properties>")[0])
        f_max = float(_text_numbers(path, props, "force_max", 1, f"{cw}/<properties>")[0])
        if not 0.0 <= f_min < f_max:
            raise _fail(path, f"{cw}/<properties>",
                        f"expected 0 <= force_min < force_max (N), got {f_min:g}, {f_max:g}")
        lows.append(f_min)
        highs.append(f_max)
        atts = _child(path, cable, "attachments", cw).findall("attachment")
        if len(atts) != 2:
            raise _fail(path, f"{cw}/<attachments>", f"{len(atts)} attachments: cables through more than two "
                        "points are out of scope (expected the base's and the platform's)" if len(atts) > 2
                        else f"{len(atts)} attachment(s): expected 2 (link 0, the base; link 1, the platform)")
        points: dict[int, np.ndarray] = {}
        for j, att in enumerate(atts):
            aw = f"{cw}/<attachment> {j + 1}"
            link = _text_numbers(path, att, "link", 1, aw)[0]
            if link not in (0.0, 1.0) or link in points:
                raise _fail(path, f"{aw}/link", f"link {link:g}: expected one attachment on link 0 (the base) "
                                                "and one on link 1 (the platform)")
            points[int(link)] = _text_numbers(path, att, "location", 3, aw)
        exits.append(points[0])
        attachments.append(points[1] + com if ref == "com" else points[1])
    if len(exits) < _params.MIN_CABLES:
        raise _fail(path, sw, f"expected at least {_params.MIN_CABLES} cables, got {len(exits)}")
    lo, hi = max(lows), min(highs)
    return _frozen(np.vstack(exits)), _frozen(np.vstack(attachments)), ((lo, hi) if lo < hi else None)


# --------------------------------------------------------------------------- robot


def load_caspr_robot(bodies_xml: PathLike, cables_xml: PathLike, cable_set: str | None = None) -> RobotParams:
    """The robot of a CASPR bodies file and cables file (``cable_set``: the named cable set,
    default the file's ``default_cable_set``); :class:`CasprError` (one line naming the file and
    the element) for anything not read or out of scope.  Frames and units as
    :class:`~cdpr_monitor.params.RobotParams` (see the module docstring for CASPR's)."""
    bpath, body = _body(bodies_xml)
    cpath, root = _read(cables_xml, "cables")
    cset = _cable_set(cpath, root, cable_set)
    exit_points, attachment_points, limits = _cables(cpath, cset, body.com)
    sec = _params._Section(cpath, "<top level>", {})
    try:
        refs, virtual, choice = _params._automatic_reference(sec, attachment_points)
    except _params.ParamsError as e:
        why = e.reason or str(e)  # the reason alone: the file and key are the cable set's here
        raise _fail(cpath, f"<cable_set id={cset.get('id')!r}>", why) from None
    span = float(np.max(np.linalg.norm(exit_points[:, None, :] - exit_points[None, :, :], axis=-1)))
    home = body.q_initial[:3] if np.all(body.q_initial[3:] == 0.0) else None
    set_id = cset.get("id", "")
    stem = bpath.stem.removesuffix("_bodies")
    return RobotParams(
        name=f"{stem}:{set_id}" if cable_set is not None else stem,
        source=f"CASPR model {_short(body.name)!r} ({bpath.name}, {cpath.name}, cable set {set_id!r})",
        exit_points=exit_points,
        attachment_points=attachment_points,
        platform_mass=body.mass,
        centre_of_mass=body.com,
        gravity=_frozen(np.array(GRAVITY)),
        reference_indices=refs,
        tension_limits=limits,
        home_position=_frozen(home) if home is not None else None,
        path=str(cpath),
        cable_length_range=(0.0, _params.DEFAULT_LENGTH_FACTOR * span),
        max_cable_speed=_params.DEFAULT_MAX_CABLE_SPEED,
        virtual_points=virtual,
        reference_choice=choice,
    )


def caspr_model_files(folder: PathLike) -> tuple[pathlib.Path, pathlib.Path, pathlib.Path]:
    """``(bodies, cables, trajectories)`` files of a CASPR model folder ``NAME/`` (``NAME_bodies.xml``,
    ``NAME_cables.xml``, ``NAME_trajectories.xml``; the last need not exist)."""
    d = pathlib.Path(folder)
    return d / f"{d.name}_bodies.xml", d / f"{d.name}_cables.xml", d / f"{d.name}_trajectories.xml"


def load_caspr_model(folder: PathLike, cable_set: str | None = None) -> RobotParams:
    """The robot of a CASPR model folder (:func:`caspr_model_files`, :func:`load_caspr_robot`)."""
    d = pathlib.Path(folder)
    if not d.is_dir():
        raise CasprError(f"{d}: not a folder (a CASPR model folder NAME/ holds NAME_bodies.xml and NAME_cables.xml)")
    bodies, cables, _ = caspr_model_files(d)
    for f in (bodies, cables):
        if not f.is_file():
            raise CasprError(f"{f}: file not found "
                             "(a CASPR model folder NAME/ holds NAME_bodies.xml and NAME_cables.xml)")
    return load_caspr_robot(bodies, cables, cable_set)


# --------------------------------------------------------------------------- trajectories


@dataclass(frozen=True)
class CasprTrajectory:
    """A CASPR ``quintic_spline_trajectory`` as a desired platform trajectory
    (:class:`~cdpr_monitor.trajectory.Trajectory`): times (N,) s from 0, joint-space points
    ``q`` (N, 6): position (m, world frame) and XYZ Euler angles (rad)."""

    id: str
    path: str
    times: np.ndarray
    q: np.ndarray
    waypoints: WaypointTrajectory

    @property
    def duration(self) -> float:
        """Time of the last point, s."""
        return float(self.times[-1])

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (position (3,), m, world frame; rotation (3, 3), platform to world) at ``t``
        (s); the first pose before 0, the last after :attr:`duration`."""
        return self.waypoints.pose(t)

    def velocity(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(linear velocity (3,), m/s, world frame; angular velocity (3,), rad/s, platform frame)."""
        return self.waypoints.velocity(t)


def _trajectory_element(path: pathlib.Path, root: ET.Element, trajectory_id: str) -> ET.Element:
    joint = root.find("joint_trajectories")
    groups = [g for g in root if g.tag in ("joint_trajectories", "operational_trajectories")]
    for g in groups:
        for e in g:
            if e.get("id") == trajectory_id:
                if g.tag != "joint_trajectories":
                    raise _fail(path, f"<{e.tag} id={trajectory_id!r}>",
                                "operational-space trajectories are out of scope (joint_trajectories only)")
                if e.tag != "quintic_spline_trajectory":
                    raise _fail(path, f"<{_short(e.tag)} id={trajectory_id!r}>", f"trajectory kind <{_short(e.tag)}> "
                                "is not supported (only quintic_spline_trajectory)")
                return e
    ids = [e.get("id", "?") for e in joint] if joint is not None else []
    raise _fail(path, "<joint_trajectories>", f"no trajectory {_short(trajectory_id)!r} "
                f"(trajectories: {_names(ids)})")


def load_caspr_trajectory(trajectories_xml: PathLike, trajectory_id: str,
                          q_range: tuple[np.ndarray, np.ndarray] | None = None) -> CasprTrajectory:
    """The ``quintic_spline_trajectory`` ``trajectory_id`` of a CASPR trajectories file (see the
    module docstring for the interpolation); :class:`CasprError` naming the file and the element
    for anything not read.  ``q_range``: ``(q_min, q_max)`` (6,) of the robot's joint
    (:func:`joint_range`): a point outside it is refused."""
    path, root = _read(trajectories_xml, "trajectories")
    elem = _trajectory_element(path, root, str(trajectory_id))
    tw = f"<quintic_spline_trajectory id={trajectory_id!r}>"
    timing = elem.get("time_definition")
    if timing not in ("relative", "absolute"):
        raise _fail(path, tw, f"time_definition {timing!r}: expected 'relative' or 'absolute'")
    points = _child(path, elem, "points", tw).findall("point")
    if len(points) < 2:
        raise _fail(path, f"{tw}/<points>", f"fewer than two points ({len(points)})")
    times: list[float] = []
    qs: list[np.ndarray] = []
    qds: list[np.ndarray] = []
    qdds: list[np.ndarray] = []
    for k, pt in enumerate(points):
        pw = f"{tw}/<point> {k + 1}"
        q = _text_numbers(path, pt, "q", 6, pw)
        qd = _text_numbers(path, pt, "q_dot", 6, pw) if pt.find("q_dot") is not None else np.zeros(6)
        qdd = _text_numbers(path, pt, "q_ddot", 6, pw) if pt.find("q_ddot") is not None else np.zeros(6)
        if np.any(qd[3:] != 0.0) or np.any(qdd[3:] != 0.0):  # CASPR asserts exact zeros
            raise _fail(path, pw, "non-zero angular q_dot / q_ddot: CASPR's orientation spline (SphericalEulerXYZ) "
                                  "supports zero angular velocities and accelerations only")
        if q_range is not None:
            out = np.flatnonzero((q < q_range[0]) | (q > q_range[1]))
            if out.size:
                i = int(out[0])
                raise _fail(path, f"{pw}/q", f"coordinate {i + 1} = {q[i]:g} outside the robot's joint range "
                                             f"[{q_range[0][i]:g}, {q_range[1][i]:g}] (q_min, q_max)")
        if k == 0:
            t = 0.0
        else:
            raw = pt.get("time")
            if raw is None:
                raise _fail(path, pw, "missing attribute 'time'")
            dt = float(_numbers(path, raw, 1, f"{pw} time")[0])
            t = dt if timing == "absolute" else times[-1] + dt
            if not t > times[-1]:
                raise _fail(path, pw, f"times not increasing: t = {t:g} s after {times[-1]:g} s "
                                      f"(time_definition {timing})")
        times.append(t)
        qs.append(q)
        qds.append(qd)
        qdds.append(qdd)
    t_arr, q_arr, qd_arr, qdd_arr = (np.array(a) for a in (times, qs, qds, qdds))
    rotations = np.stack([rotation_from_euler_xyz(q[3:]) for q in q_arr])
    try:
        wp = WaypointTrajectory.through(t_arr, q_arr[:, :3], rotations, velocities=qd_arr[:, :3],
                                        accelerations=qdd_arr[:, :3])
    except WaypointsError as e:
        raise _fail(path, tw, str(e)) from None
    return CasprTrajectory(id=str(trajectory_id), path=str(path), times=_frozen(t_arr), q=_frozen(q_arr), waypoints=wp)
