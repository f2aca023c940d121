"""The certifier's ``cable_markers`` (visualization_msgs/MarkerArray, frame ``world``): each
cable a LINE_LIST from its exit point to its attachment point (taut green, slack grey, not
certified orange), the platform a CUBE (the box of its attachment points), at the mid pose of the
certified box (display only, not certified)."""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..certify import Status
from ..kinematics import attachment_points_world, quaternion_from_rotation
from ..model import Model
from ..tracker import SegmentReport
from .cdr import MarkerArrayCdr, stamp_ns
from .messages import stamp
from .topics import FRAME

GREEN = ColorRGBA(r=0.1, g=0.8, b=0.1, a=1.0)
GREY = ColorRGBA(r=0.5, g=0.5, b=0.5, a=0.6)
ORANGE = ColorRGBA(r=1.0, g=0.55, b=0.0, a=1.0)
PLATFORM = ColorRGBA(r=0.2, g=0.4, b=0.9, a=0.5)

_STAMP = struct.Struct("<iI")
_COLOR = struct.Struct("<4f")
_POINT = struct.Struct("<3d")
_POSE = struct.Struct("<7d")


def _rgba(c: ColorRGBA) -> tuple[float, float, float, float]:
    return (c.r, c.g, c.b, c.a)


class CableMarkers:
    """The MarkerArray of ``model``'s cables and platform, built once; :meth:`update` updates it."""

    def __init__(self, model: Model) -> None:
        self.model = model
        self.n_cables = model.n_cables
        out = MarkerArray()
        for i in range(self.n_cables):
            m = Marker()
            m.header.frame_id = FRAME
            m.ns = "cables"
            m.id = i
            m.type = Marker.LINE_LIST
            m.action = Marker.ADD
            m.pose.orientation.w = 1.0
            m.scale.x = 0.02
            a = model.exit_points[i]
            m.points = [Point(x=float(a[0]), y=float(a[1]), z=float(a[2])), Point()]
            out.markers.append(m)
        pts = model.attachment_points
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        self._platform_centre = 0.5 * (lo + hi)
        m = Marker()
        m.header.frame_id = FRAME
        m.ns = "platform"
        m.id = 0
        m.type = Marker.CUBE
        m.action = Marker.ADD
        m.scale.x, m.scale.y, m.scale.z = (float(max(v, 0.02)) for v in hi - lo)
        out.markers.append(m)
        self._markers = out
        self._cdr = MarkerArrayCdr(out)

    def _scene(self, rep: SegmentReport, position: np.ndarray, rotation: np.ndarray,
               certified: bool) -> _Scene:
        """What :meth:`update` and :meth:`serialize` show of segment ``rep`` at the mid pose."""
        b = attachment_points_world(self.model, position, rotation).tolist()
        taut = set(rep.taut) if rep.taut is not None else set()
        sure = certified and rep.status == Status.FEASIBLE
        colors = [(GREEN if i in taut else GREY) if sure else ORANGE for i in range(self.n_cables)]
        centre = np.asarray(position + rotation @ self._platform_centre, dtype=np.float64).tolist()
        return _Scene(rep.t_end, b, colors, (*centre, *quaternion_from_rotation(rotation)),
                      PLATFORM if sure else ORANGE)

    def update(self, rep: SegmentReport, position: np.ndarray, rotation: np.ndarray,
               certified: bool) -> MarkerArray:
        """Cables (exit point -> attachment point; taut green, slack grey, uncertain orange) and
        the platform (box of its attachment points) at the mid pose (``position`` m, ``rotation``
        3x3, world frame) of segment ``rep``.

        The same MarkerArray object every call (updated in place: publishing serializes it)."""
        out = self._markers
        scene = self._scene(rep, position, rotation, certified)
        t = stamp(scene.t)
        cables = out.markers
        for i in range(self.n_cables):
            m = cables[i]
            m.header.stamp = t
            m.color = scene.colors[i]
            p = m.points[1]
            p.x, p.y, p.z = scene.attachments[i]
        m = cables[self.n_cables]
        m.header.stamp = t
        p, o = m.pose.position, m.pose.orientation
        p.x, p.y, p.z, o.x, o.y, o.z, o.w = scene.platform_pose
        m.color = scene.platform_color
        return out

    def serialize(self, rep: SegmentReport, position: np.ndarray, rotation: np.ndarray, certified: bool) -> bytes:
        """The serialized MarkerArray of :meth:`update` (CDR bytes to publish), written into a copy
        of the bytes of the markers as built (:class:`~.cdr.MarkerArrayCdr`) without updating the
        message: rclpy's conversion and serialization of the message cost about 0.5 ms, updating
        it 0.06 ms, this 0.02 ms (CoGiRo, 9 markers)."""
        scene = self._scene(rep, position, rotation, certified)
        writer = self._cdr
        out = bytearray(writer.template)
        sec, nanosec = stamp_ns(scene.t)
        places, n = writer.places, self.n_cables
        for i in range(n):
            at = places[i]
            _STAMP.pack_into(out, at.stamp, sec, nanosec)
            _COLOR.pack_into(out, at.color, *_rgba(scene.colors[i]))
            _POINT.pack_into(out, at.points[1], *scene.attachments[i])
        at = places[n]
        _STAMP.pack_into(out, at.stamp, sec, nanosec)
        _POSE.pack_into(out, at.pose, *scene.platform_pose)
        _COLOR.pack_into(out, at.color, *_rgba(scene.platform_color))
        return bytes(out)


class _Scene(NamedTuple):
    """The cables and the platform of one segment as the markers show them: time (s, the
    segment's end), attachment points (m, world), colours, platform pose (x, y, z, qx, qy, qz,
    qw) and colour."""

    t: float
    attachments: list[list[float]]
    colors: list[ColorRGBA]
    platform_pose: tuple[float, ...]
    platform_color: ColorRGBA
