"""ROS 2 nodes of cdpr_monitor: ``winch_sim``, ``certifier``, ``recorder`` and ``bringup``.

The ROS-free library (``cdpr_monitor.runner``, ``tracker``, ...) does the work; these modules
wire it to topics.  :mod:`.common` holds the message conversions and QoS profiles they share.

Importing this package installs :func:`interrupted_while_importing` as ``sys.excepthook`` (unless
another hook is set already): a node's executable imports it before the node's modules, numpy
and rclpy, while its signal handlers are not armed yet.
"""

from __future__ import annotations

import os
import signal
import sys
from types import TracebackType

__all__ = ["interrupted_while_importing"]


def interrupted_while_importing(
    kind: type[BaseException], value: BaseException, tb: TracebackType | None
) -> None:
    """``sys.excepthook``: an uncaught error caused by a KeyboardInterrupt (Ctrl-C while a node's
    modules import; numpy turns it into an ImportError about its C extensions, a misleading
    traceback) ends the process as the interrupt would have: one line on stderr, then killed by
    SIGINT (exit status -2, 130 in a shell).  Any other error goes to the default hook."""
    e: BaseException | None = value
    for _ in range(16):  # (the chain's length, bounded: a cycle cannot hold the process)
        if e is None:
            break
        if isinstance(e, KeyboardInterrupt):
            sys.stderr.write("interrupted while starting\n")
            sys.stderr.flush()
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGINT)
            return
        e = e.__cause__ or e.__context__
    sys.__excepthook__(kind, value, tb)


if sys.excepthook is sys.__excepthook__:
    sys.excepthook = interrupted_while_importing
