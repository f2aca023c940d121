"""The certifier's intake: the queue of serialized WinchStates between DDS and the worker thread,
with the bookkeeping of what it refused.

The ``winch_state`` subscription is an ordinary raw one (``create_subscription(..., raw=True)``,
as ros2/demos' ``listener_serialized.py``) on a hidden node of the certifier that its worker
thread spins with an executor of its own: its callback, :meth:`Intake.on_message`, runs in the
worker thread when it takes what waits in DDS (whenever the queue is empty, and every few ms
while it is not) and only appends the CDR bytes and the time it ran to the queue (Fast DDS keeps
at most 5000 samples per reader by default whatever the QoS depth and loses the rest silently;
the nodes' profiles file raises that to 100 000: docs/nodes.md "Intake and alarms").  The
worker then takes them in arrival order (:meth:`Intake.next`); while no worker runs, the
certifier's watch timer takes the arrivals (refused: not active).

The reception time of a WinchState is the wall time (``time.time()``) at which its callback
ran, not the DDS reception time of its sample: rclpy 7.1's EventsExecutor (the nodes' default
executor) fails on a subscription callback that takes the message info (``SystemError: null
argument to internal routine`` at the first message, raw or not; the Python executors pass it),
so the callback takes the message only.  The certifier's lag figures (``lag_wall_*``) therefore
start when the worker takes the message from DDS (while it certifies, a WinchState waits there up
to the certifier's ``TAKE_PERIOD`` and the segment in work); the end-to-end latency of the benchmarks
(publish -> CableState received) includes the time in DDS as before.

Nothing is refused silently: an arrival is refused when the queue holds ``max_queue`` (the
certifier is too slow for the stream) or when the certifier is not active (lifecycle state
unconfigured or inactive); consecutive refused arrivals form one :class:`RefusedRun`, which the
worker reports with the arrival that follows it (or alone once nothing follows).
"""

from __future__ import annotations

import struct
import threading
import time
from collections import deque
from dataclasses import dataclass

from .cdr import header_sequence


@dataclass
class RefusedRun:
    """Consecutive arrivals the intake refused: sequences ``first..last``; ``full`` of them
    because the queue held ``max_queue``, ``inactive`` because the certifier was not active."""

    first: int
    last: int
    full: int = 0
    inactive: int = 0

    @property
    def count(self) -> int:
        """Arrivals in the run."""
        return self.full + self.inactive


#: an item of the queue: (serialized WinchState, reception time.time() s, the run refused just
#: before it or None)
Pending = tuple[bytes, float, RefusedRun | None]


class Intake:
    """The queue of WinchStates waiting for the certifier's worker (at most ``max_queue``).

    Counters (any thread reads them): :attr:`received` (arrivals), :attr:`dropped` (refused:
    queue full), :attr:`inactive` (refused: certifier not active); :attr:`last_rx`:
    ``time.monotonic()`` of the last arrival (0 before any)."""

    def __init__(self, max_queue: int) -> None:
        self.max_queue = max_queue
        self.pending: deque[Pending] = deque()
        self.accepting = False  # True while the certifier is active
        self.received = 0
        self.dropped = 0
        self.inactive = 0
        self.last_rx = 0.0
        self._run: RefusedRun | None = None  # the current run of refused arrivals
        self._lock = threading.Lock()  # _run and the queue's tail (callback and other threads)

    def on_message(self, data: bytes) -> None:
        """The raw subscription's callback (the certifier's worker thread, or its watch timer while
        no worker runs): queue one serialized WinchState with its reception time (now,
        ``time.time()``), or refuse it.  A refused message too short to hold a sequence number is
        counted (``dropped`` or ``inactive``) without a place in a run of sequences."""
        t_rx = time.time()
        self.received += 1
        self.last_rx = time.monotonic()
        with self._lock:
            full = len(self.pending) >= self.max_queue
            if full or not self.accepting:
                try:
                    seq: int | None = header_sequence(data)
                except (struct.error, IndexError):  # a hostile or broken message: no sequence
                    seq = None
                if seq is not None:
                    if self._run is None:
                        self._run = RefusedRun(seq, seq)
                    self._run.last = seq
                run = self._run  # (None: a message without a sequence, and no run: the counters only)
                if self.accepting:
                    self.dropped += 1
                    if run is not None:
                        run.full += 1
                else:
                    self.inactive += 1
                    if run is not None:
                        run.inactive += 1
                return
            before, self._run = self._run, None
            self.pending.append((data, t_rx, before))

    def next(self) -> Pending | None:
        """The oldest waiting WinchState (worker thread), or None."""
        try:
            return self.pending.popleft()
        except IndexError:
            return None

    def take_last_run(self) -> RefusedRun | None:
        """The run of refused arrivals that nothing followed (the queue empty), now reported
        alone; None if there is none or an arrival was queued after it meanwhile (it carries it)."""
        with self._lock:
            if self.pending or self._run is None:
                return None
            run, self._run = self._run, None
            return run

    @property
    def refused_pending(self) -> bool:
        """Whether a run of refused arrivals waits to be reported."""
        return self._run is not None

    @property
    def queued(self) -> int:
        """WinchStates waiting in the queue."""
        return len(self.pending)

    def last_queued(self) -> bytes | None:
        """The newest waiting WinchState, or None."""
        try:
            return self.pending[-1][0]
        except IndexError:
            return None
