"""How long a reply may take to arrive: the adapter's latency timer.

A USB serial adapter holds received bytes until its latency timer runs out (16 ms on FTDI
chips by default) or its buffer fills, so every reply may arrive that much after the servo sent
it. The vendor SDKs wait ``2 x LATENCY_TIMER + 2 ms`` plus the bytes' time for a reply.
"""

from __future__ import annotations

import os

#: The SDKs' own LATENCY_TIMER (ms): their timeout per reply is 2 x this + 2 ms + the bytes.
SDK_LATENCY_MS = 16


def usb_latency_ms(port: str) -> int | None:
    """The kernel's latency timer of a Linux USB serial adapter (FTDI, U2D2: ``ttyUSB*``),
    in ms, or None when the port is not one (or it cannot be read)."""
    if not port.startswith("/dev/"):
        return None
    name = os.path.basename(os.path.realpath(port))
    try:
        with open(f"/sys/bus/usb-serial/devices/{name}/latency_timer") as handle:
            return int(handle.read().strip())
    except (OSError, ValueError):
        return None



def default_latency_ms(port: str, opened=None) -> float:
    """What ``latency_ms`` a bus on ``port`` gets when nobody says.

    ``opened`` is the open pyserial port, when there is one: a port that knows its own
    latency says so in a ``latency_ms`` attribute (a ``sim://`` port does: its simulated
    adapter's). Else the adapter's own latency timer when the kernel tells it (1..16 ms),
    else the SDKs' 16 ms.
    """
    told = getattr(opened, "latency_ms", None)
    if told is not None:
        return float(max(0.0, min(float(told), 1000.0)))
    usb = usb_latency_ms(port)
    if usb is not None:
        return float(max(1, min(SDK_LATENCY_MS, usb)))
    return float(SDK_LATENCY_MS)
