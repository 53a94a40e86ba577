"""Serving a simulated bus on a pseudo-terminal, so that any program (the unmodified SDKs in
another process included) opens it by path like a real adapter. POSIX only.

    bridge = PtyBridge(bus)
    print(bridge.path)                      # e.g. /dev/pts/7
    bridge.serve(should_stop=lambda: stop)  # until should_stop() is true

What it takes care of (reference §4.9): the slave is put in raw mode at once and kept open by
the bridge for its whole life (otherwise every close/re-open by the client makes the master
report EIO and a naive loop spin); the host's baud rate is read from the terminal settings
(``TCGETS2``) before each request, so servos at another rate do not answer; late replies are
written when their time comes; once the bus is unplugged (``unplug-after``) both ends are
closed (20 ms after the last reply, so it can still be read), the device path vanishes, and
the client's reads fail as with a pulled adapter.
"""

from __future__ import annotations

import array
import errno
import os
import select
import sys
import time
from typing import Callable

from .bus import PortVanished, SimBus

_TCGETS2 = 0x802C542A            # Linux: struct termios2, c_ispeed/c_ospeed at ints 9 and 10
_LAST_REPLY_S = 0.02             # how long the last reply stays readable before the unplug


def _read_baud(fd: int) -> int | None:
    if not sys.platform.startswith("linux"):
        return None
    import fcntl

    buf = array.array("I", [0] * 11)
    try:
        fcntl.ioctl(fd, _TCGETS2, buf, True)
    except OSError:
        return None
    return buf[10] or None


class PtyBridge:
    """A pseudo-terminal whose far end is ``bus``; ``path`` is the device to open."""

    def __init__(self, bus: SimBus) -> None:
        import tty

        self.bus = bus
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        os.set_blocking(self.master, False)
        self._later: list[tuple[float, bytes]] = []
        self._unplug_at: float | None = None
        self.closed = False

    def _send(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            try:
                written = os.write(self.master, view)
                view = view[written:]
            except BlockingIOError:
                select.select([], [self.master], [], 0.05)
            except OSError:
                return                    # nobody there any more

    def serve_once(self, timeout: float) -> None:
        """Wait up to ``timeout`` seconds for the host's bytes; answer them."""
        if self.closed:
            time.sleep(timeout)
            return
        due = [t for t in (self._later[0][0] if self._later else None, self._unplug_at)
               if t is not None]
        if due:
            timeout = max(0.0, min(timeout, min(due) - time.monotonic()))
        readable, _, _ = select.select([self.master], [], [], timeout)
        now = time.monotonic()
        while self._later and self._later[0][0] <= now:
            self._send(self._later.pop(0)[1])
        if self._unplug_at is not None and now >= self._unplug_at:
            self.unplug()
            return
        if not readable:
            return
        try:
            data = os.read(self.master, 4096)
        except BlockingIOError:
            return
        except OSError as error:
            if error.errno == errno.EIO:          # no client right now
                time.sleep(min(timeout, 0.01))
                return
            raise
        baud = _read_baud(self.slave)
        if baud:
            self.bus.host_baud = baud
        try:
            chunks = self.bus.transact(data)
        except PortVanished:
            self.unplug()
            return
        for delay, chunk in chunks:
            if delay <= 0:
                self._send(chunk)
            else:
                self._later.append((time.monotonic() + delay, chunk))
                self._later.sort(key=lambda item: item[0])
        if self.bus.unplugged and self._unplug_at is None:
            # give the host a moment to read the last reply, then pull the plug
            self._unplug_at = time.monotonic() + _LAST_REPLY_S

    def serve(self, should_stop: Callable[[], bool] = lambda: False, poll_s: float = 0.05) -> None:
        """Serve until ``should_stop()`` returns true (checked at least every ``poll_s``)."""
        while not should_stop():
            self.serve_once(poll_s)

    def unplug(self) -> None:
        """Close both ends: the device path vanishes, the client's reads fail."""
        if self.closed:
            return
        self.closed = True
        self._later.clear()
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass

    close = unplug

    def __enter__(self) -> "PtyBridge":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
