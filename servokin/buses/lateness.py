"""Late replies: how late a reply may still come on a port, and until when a request that
failed may still be answered.

A status packet that comes after the SDK stopped waiting for it is not lost: it lands in the
input of a later request, and where it has that request's shape (the same servo, as many
bytes: two 1-byte reads of one servo) the SDKs take it as that request's answer. The flush
before every request discards only what has arrived by then. So after a request fails,
nothing more is sent until its reply can no longer come: its whole packet timeout and the
port's worst lateness (:class:`LateReplies`), discarding whatever arrives meanwhile. The
worst lateness starts from what the port states (a simulated adapter knows its own) or
:data:`DEFAULT_LATE_REPLY_MS`, and grows to what is seen: every reply that turns up late is
measured against the timeout of the request that failed.

Only a request to a servo that has answered on this bus before can be answered late: a
ping of an id where nobody is (a scan) waits only for the line to go quiet.
"""

from __future__ import annotations

import time
from typing import Any

#: How much later than its timeout a reply may still come when the port does not say (ms): a
#: bound chosen, not measured on hardware: a USB adapter on a loaded host (scheduler stalls,
#: a busy hub) and the simulator's late replies of 120 ms fit inside it. It grows to what a
#: port shows (:meth:`LateReplies.seen`).
DEFAULT_LATE_REPLY_MS = 150.0
#: The longest lateness learned or stated (ms): beyond it a reply is taken for lost.
MAX_LATE_REPLY_MS = 1000.0
#: What is added to a lateness seen, so that the next one a little later still fits (ms).
LEARN_MARGIN_MS = 20.0


class LateReplies:
    """One port's late replies: the worst lateness (stated, default or learned), the servos
    that have answered (only they can answer late), and until when the last failed request
    may still be answered (wall clock, the SDKs' time base).

    Parameters
    ----------
    late_reply_ms : float
        How much later than its timeout a reply may come on this port, ms.
    """

    def __init__(self, late_reply_ms: float = DEFAULT_LATE_REPLY_MS) -> None:
        self.worst_ms = min(MAX_LATE_REPLY_MS, max(0.0, float(late_reply_ms)))
        self.heard: set[int] = set()
        #: until when the failed request's reply may come (None: no wait due), and when its
        #: timeout ended (kept after the wait: a reply seen later is measured against it)
        self._due: float | None = None
        self._timeout_end: float | None = None
        #: late replies seen (their arrival measured), and the latest of them (ms)
        self.seen_count = 0
        self.latest_ms = 0.0

    def answered(self, servo_id: int | None) -> None:
        """A status packet from ``servo_id`` answered its request."""
        if servo_id is not None:
            self.heard.add(servo_id)

    def failed(self, servo_id: int | None, started_s: float | None,
               timeout_s: float | None) -> None:
        """A request to ``servo_id`` (None: a group, of servos known to be there) that went
        out at ``started_s`` with the packet timeout ``timeout_s`` (wall clock, seconds)
        failed: its reply may still come until that timeout and the worst lateness have
        passed. A servo that never answered cannot answer late."""
        if servo_id is not None and servo_id not in self.heard:
            return
        if started_s is None or timeout_s is None:
            started_s, timeout_s = time.time(), 0.0
        end = started_s + timeout_s
        due = end + self.worst_ms / 1000.0
        self._timeout_end = end
        if self._due is None or due > self._due:
            self._due = due

    @property
    def due_s(self) -> float | None:
        """Until when (wall clock) a failed request may still be answered; None: none can."""
        return self._due

    def seen(self, arrived_s: float) -> None:
        """A reply that answers no pending request arrived at ``arrived_s`` (wall clock):
        taken to be the last failed request's, this late; the worst lateness grows to fit
        the next one like it."""
        if self._timeout_end is None:
            return
        late_ms = max(0.0, (arrived_s - self._timeout_end) * 1000.0)
        self.seen_count += 1
        self.latest_ms = late_ms
        wanted = min(MAX_LATE_REPLY_MS, late_ms + LEARN_MARGIN_MS)
        if wanted > self.worst_ms:
            self.worst_ms = wanted
            if self._due is not None:
                self._due = max(self._due, self._timeout_end + wanted / 1000.0)
        self._timeout_end = None        # it came: the next reply seen is another's

    def settled(self) -> None:
        """The wait is over: no failed request can be answered any more."""
        self._due = None

    def wait_out(self, port: Any, window_s: float, give_up_windows: int) -> int:
        """Read and discard what arrives on ``port`` (a pyserial port) until no failed
        request can still be answered (:attr:`due_s`) and the line has been quiet for
        ``window_s``, or ``give_up_windows`` windows and the worst lateness have passed (a
        line that never goes quiet: noise, an echo). The first reply that arrives while
        one was due is measured (:meth:`seen`). Returns the bytes discarded."""
        poll_s = min(0.001, window_s / 4)
        start = last = time.monotonic()
        discarded = 0
        measured = False
        try:
            while True:
                waiting = port.in_waiting
                now = time.monotonic()
                due = self.due_s
                if waiting:
                    port.read(waiting)
                    discarded += waiting
                    last = now
                    if due is not None and not measured:
                        self.seen(time.time())     # the failed request's reply, this late
                        measured = True
                elif now - last >= window_s and (due is None or time.time() >= due):
                    break
                if now - start >= give_up_windows * window_s + self.worst_ms / 1000.0:
                    break
                time.sleep(poll_s)
        finally:
            self.settled()
        return discarded
