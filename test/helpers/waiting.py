"""Waiting on conditions, not times (the machine may be loaded: a timeout only bounds a
failure). ROS-free."""

from __future__ import annotations

import time
from collections.abc import Callable


def wait_until(cond: Callable[[], object], timeout: float, interval: float = 0.02) -> bool:
    """True as soon as ``cond()`` is true, False once ``timeout`` s have passed without it (``cond``
    is asked every ``interval`` s; an exception it raises ends the wait)."""
    t_end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > t_end:
            return False
        time.sleep(interval)
    return True


def wait_for(cond: Callable[[], object], timeout: float, what: str, interval: float = 0.02) -> None:
    """Wait until ``cond()`` is true; AssertionError naming ``what`` after ``timeout`` s."""
    if not wait_until(cond, timeout, interval):
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def settle(value: Callable[[], object], quiet: float = 0.3, timeout: float = 10.0, what: str = "") -> None:
    """Wait until ``value()`` has not changed for ``quiet`` s (e.g. a message count once
    the last late message has arrived); fails after ``timeout`` s of changes."""
    t_end = time.monotonic() + timeout
    last, since = value(), time.monotonic()
    while time.monotonic() - since < quiet:
        if time.monotonic() > t_end:
            raise AssertionError(f"{what or 'value'} still changing after {timeout} s (last {last!r})")
        time.sleep(0.02)
        now = value()
        if now != last:
            last, since = now, time.monotonic()
