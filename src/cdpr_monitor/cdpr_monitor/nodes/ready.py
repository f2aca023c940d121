"""The start handshake: the ``ready`` announcements of certifiers, recorders and joint_input.
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from .runtime import wall_timer
from .topics import TOPIC_READY, ready_qos

ROLE_CERTIFIER = "certifier"
ROLE_RECORDER = "recorder"
ROLE_JOINT_INPUT = "joint_input"


READY_PERIOD = 0.1  # s wall: matched counts re-checked this often by ReadyAnnouncer


class ReadyAnnouncer:
    """Publishes on ``ready`` (TRANSIENT_LOCAL) that ``node`` can take ``winch_state`` from
    segment 0 on, with the number of publishers each of its subscriptions in ``subscriptions``
    (key -> subscription) is matched with, again whenever one changes (checked every
    :data:`READY_PERIOD`).  Create it last in the node's ``__init__``: kernel loaded, bag open,
    subscriptions created.

    Message (diagnostic_msgs/DiagnosticStatus): ``name`` = the node's fully qualified name,
    ``message`` "ready", ``hardware_id`` and key ``role`` = certifier / recorder, then one key
    ``<key>_publishers`` per subscription (its reader-side matched publisher count: what
    decides whether it receives a message published now)."""

    def __init__(self, node: Any, role: str, subscriptions: dict[str, Any]) -> None:
        from diagnostic_msgs.msg import DiagnosticStatus as Status

        self.node = node
        self.role = role
        self.subscriptions = subscriptions
        self.pub = node.create_publisher(Status, TOPIC_READY, ready_qos())
        self._last: tuple[int, ...] | None = None
        self.announce()
        self.timer = wall_timer(node, READY_PERIOD, self.announce)

    def close(self) -> None:
        """Stop announcing: the timer and the publisher are destroyed (a TRANSIENT_LOCAL
        announcement leaves with its publisher, so a node that started later no longer sees it)."""
        self.node.destroy_timer(self.timer)
        self.node.destroy_publisher(self.pub)

    def announce(self) -> None:
        """Publish the ready message when the matched publisher counts changed."""
        counts = tuple(int(sub.get_publisher_count()) for sub in self.subscriptions.values())
        if counts == self._last:
            return
        self._last = counts
        values = [KeyValue(key="role", value=self.role)]
        values += [KeyValue(key=f"{key}_publishers", value=str(n)) for key, n in zip(self.subscriptions, counts)]
        self.pub.publish(DiagnosticStatus(level=DiagnosticStatus.OK, name=self.node.get_fully_qualified_name(),
                                          message="ready", hardware_id=self.role, values=values))


