"""The certifier's ``cable_markers`` (visualization_msgs/MarkerArray, frame ``world``): each
cable a LINE_LIST from its exit point to its attachment point (taut green, slack grey, not
certified orange), the platform a CUBE (the box of its attachment points), at the mid pose of the
certified box (display only, not certified)."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..certify import Status
from ..kinematics import attachment_points_world
from ..model import Model
from ..tracker import SegmentReport
from .messages import pose_msg, stamp
from .topics import FRAME

GREEN = ColorRGBA(r=0.1, g=0.8, b=0.1, a=1.0)
GREY = ColorRGBA(r=0.5, g=0.5, b=0.5, a=0.6)
ORANGE = ColorRGBA(r=1.0, g=0.55, b=0.0, a=1.0)
PLATFORM = ColorRGBA(r=0.2, g=0.4, b=0.9, a=0.5)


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

    def update(self, rep: SegmentReport, position: np.ndarray, rotation: np.ndarray,
               certified: bool) -> MarkerArray:
        """Cables (exit point -> attachment point; taut green, slack grey, uncertain orange) and
        the platform (box of its attachment points) at the mid pose (``position`` m, ``rotation``
        3x3, world frame) of segment ``rep``.

        The same MarkerArray object every call (updated in place: publishing serializes it)."""
        out = self._markers
        t = stamp(rep.t_end)
        b = attachment_points_world(self.model, position, rotation).tolist()
        taut = set(rep.taut) if rep.taut is not None else set()
        sure = certified and rep.status == Status.FEASIBLE
        cables = out.markers
        for i in range(self.n_cables):
            m = cables[i]
            m.header.stamp = t
            m.color = (GREEN if i in taut else GREY) if sure else ORANGE
            p = m.points[1]
            p.x, p.y, p.z = b[i]
        m = cables[self.n_cables]
        m.header.stamp = t
        m.pose = pose_msg(position + rotation @ self._platform_centre, rotation)
        m.color = PLATFORM if sure else ORANGE
        return out
