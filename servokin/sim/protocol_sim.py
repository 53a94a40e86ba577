"""The ``sim://`` pyserial URL handler: a serial port with simulated servos behind it.

URL form::

    sim://[NAME][?option=value[&option=value...]]

options (the same names as the ``servokin sim-port`` flags; defaults in brackets):

- ``protocol=dxl2|dxl1|feetech``   [dxl2]
- ``ids=1,2,3``                    servo ids, repeats allowed (1,1,1: new servos colliding)
- ``model=NAME[,NAME...]``         one for all or one per id [XL430-W250 / AX-12A / STS3215]
- ``baud=B[,B...]``                the servos' rate, one for all or one per id; ``factory``
                                   for the model's factory rate [1000000]
- ``drop=P``                       drop a reply with probability P [0]
- ``corrupt=P``                    change one byte of a reply with probability P [0]
- ``late=P``, ``late-ms=N``        deliver a reply N ms late with probability P [0, 50]
- ``unplug-after=N``               the port vanishes after N transactions [never]
- ``seed=S``                       seed of the fault generator [random, see bus.faults.seed]
- ``echo=0|1``                     echo every instruction first (half-duplex adapter) [0]
- ``hw-error=ID:KIND[@N][,...]``   latch a hardware fault (overload, overheating, voltage,
                                   ...) in servo ID from the start or after N transactions
- ``voltage=V`` or ``ID:V,...``    input voltage in volts [the model's nominal]
- ``temperature=C`` or ``ID:C,...``  temperature in degrees Celsius [25]
- ``position=T[,T...]``            present position in ticks at power-on, one for all or one
                                   per servo in the order of ``ids`` [the centre tick]
- ``latency-ms=N``                 every reply N ms after its request, like a USB adapter's
                                   latency timer (16 on FTDI by default); not a fault [0]
- ``wire-timing=0|1``              replies no earlier than on a real bus: the request's bytes
                                   at the port's baud rate (10 bits a byte), the servo's Return
                                   Delay Time, the reply's bytes [0 here; 1 on sim-port]
- ``object=ID:TICK[,...]``         an object servo ID's shaft cannot pass at that present
                                   position (what a gripper closes on) [none]
- ``homing-offset=V`` or ``ID:V,...``  the Homing_Offset register, as a LeRobot calibration
                                   leaves it; ``position`` is read with it applied [0]
- ``secondary-id=ID:N[,...]``      the Secondary_ID register: servo ID follows id N (a
                                   joint's second servo; see :mod:`servokin.sim.bus`) [255]
- ``drive-mode=ID:V[,...]``        the Drive_Mode register (bit 0: Reverse mode);
                                   ``position`` is what the servo reads [0]
- ``arm=NAME``                     the arm whose weight the servos carry, registered in
                                   :data:`~servokin.sim.armload.ARMS` (servokin adds it when it
                                   opens an unnamed sim:// port for an arm) [none]
- ``physics=0|1``                  the servos as their firmware runs them (position loop,
                                   motor, friction, backlash, heating, protections) or ideal
                                   [1 when the arm has masses, else 0]
- ``payload=KG``                   a mass at the arm's default tip [the arm file's payload_kg]

Examples: ``sim://``; ``sim://?protocol=feetech&ids=1,2,3,4,5,6``;
``sim://arm?protocol=dxl2&drop=0.05&seed=7``; ``sim://?ids=1,1,1&baud=factory``.

A NAME makes the bus shared: see :mod:`servokin.sim.registry` (re-opening ``sim://NAME``
reaches the same servos; ``BUSES.reset()`` forgets them). Without a name every open makes a
new bus. Either way the open port carries it as ``port.sim_bus``, and closing and re-opening
the same port object keeps it.

Synchronous and in-process: the replies are computed when ``write`` returns (no threads). A
late reply becomes readable once its delay has passed. Without ``wire-timing`` the others are
readable at once; with it, each reply packet becomes readable when its last byte would have
reached a real adapter (so ``read`` waits as on hardware, and a reading loop is paced by the
wire). ``reset_input_buffer`` discards only what has physically arrived (after the servo's
Return Delay Time and the bytes' time on the wire at the port's rate), like a real adapter: a
reply nobody read is still on its way when the next transaction flushes, and is taken as that
transaction's answer, as with real servos. The host's baud rate (``port.baudrate``) is what the
servos are compared with. After ``unplug-after`` transactions, reading (once the buffer is
empty), writing, flushing input and re-opening raise ``SerialException``, as an unplugged
adapter does.
"""

from __future__ import annotations

import re
import time
import urllib.parse
from typing import Mapping

from serial.serialutil import PortNotOpenError, SerialBase, SerialException, Timeout, to_bytes

from .bus import PortVanished, SimBus
from .options import OptionError, from_pairs
from .registry import BUSES

URL_FORM = ("sim://[NAME][?protocol=dxl2|dxl1|feetech&ids=1,2,3&model=NAME&baud=B"
            "&drop=P&corrupt=P&late=P&late-ms=N&unplug-after=N&seed=S&echo=0|1"
            "&hw-error=ID:KIND[@N]&voltage=V&temperature=C&latency-ms=N&position=T"
            "&wire-timing=0|1&object=ID:TICK&homing-offset=ID:V&arm=NAME&physics=0|1"
            "&payload=KG]")

_NAME = re.compile(r"^[A-Za-z0-9_.\-]*$")


def parse_url(url: str):
    """(name or None, options, whether any option was given) for a ``sim://`` URL; raises
    :class:`~servokin.sim.options.OptionError` naming the problem and the expected form."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme.lower() != "sim":
        raise OptionError(f"expected a URL in the form {URL_FORM}, not {url!r}")
    name = parts.netloc
    if parts.path not in ("", "/") or not _NAME.match(name):
        raise OptionError(f"bad bus name {name + parts.path!r} in {url!r} (did you forget "
                          f"the '?' before the options?); expected {URL_FORM}")
    pairs: dict[str, str] = {}
    for key, value in urllib.parse.parse_qsl(parts.query, keep_blank_values=True):
        key = key.strip().lower()
        pairs[key] = f"{pairs[key]},{value}" if key in pairs else value
    try:
        options = from_pairs(pairs)
    except OptionError as error:
        raise OptionError(f"{error}; expected {URL_FORM}") from None
    return (name or None), options, bool(pairs)


def bus_for_url(url: str) -> SimBus:
    """The bus a ``sim://`` URL opens (fresh, or the named one from :data:`BUSES`)."""
    from .options import build_bus

    name, options, given = parse_url(url)
    if name is None:
        return build_bus(options)
    return BUSES.open(name, options, options_given=given)


def with_start_positions(url: str, positions: Mapping[int, tuple[str, int]]) -> str:
    """``url`` with a ``position`` option that starts each servo at ``positions[id]``.

    ``positions`` maps a servo id to ``(model name, ticks)``; a servo of the URL whose id is
    missing there, or whose model is another, starts at its centre tick. The URL is returned
    unchanged when it gives ``position`` itself, names a bus (a named bus is shared: its
    servos are where whoever opened it first put them), or has several servos at one id
    (no arm, but new servos before their setup: they keep the positions that make their
    replies collide, as real ones do).

    Parameters
    ----------
    url : str
        A ``sim://`` URL.
    positions : mapping of int to (str, int)
        Servo id -> (model name, present position in ticks at power-on).

    Returns
    -------
    str
        The URL to open.
    """
    name, options, _ = parse_url(url)
    if name is not None or options.positions or len(set(options.ids)) < len(options.ids):
        return url
    ticks = []
    for i, servo_id in enumerate(options.ids):
        spec = options.spec_for(i)
        model_name, tick = positions.get(servo_id, (None, None))
        if model_name != spec.name or not spec.min_tick <= tick <= spec.max_tick:
            tick = spec.center_tick
        assert tick is not None
        ticks.append(str(int(tick)))
    joiner = "&" if urllib.parse.urlsplit(url).query else ("" if url.endswith("?") else "?")
    return f"{url}{joiner}position={','.join(ticks)}"


#: How long before a reply is due a waiting ``read`` stops sleeping and polls the clock: a
#: sleeping thread wakes late (50-100 us, more on a busy machine), which would hand the reply
#: over later than a real adapter does.
WAKE_EARLY_S = 0.0003


def with_arm(url: str, arm_name: str) -> str:
    """``url`` with ``arm=arm_name`` (the arm whose weight its servos carry), unless the URL
    names a bus (its servos are whoever made them first's) or an arm itself."""
    name, options, _ = parse_url(url)
    if name is not None or options.arm is not None:
        return url
    joiner = "&" if urllib.parse.urlsplit(url).query else ("" if url.endswith("?") else "?")
    return f"{url}{joiner}arm={urllib.parse.quote(arm_name, safe='')}"


def _sleep_until(deadline_s: float) -> None:
    """Return at ``deadline_s`` (``time.monotonic()``), not before, and as soon after as the
    scheduler allows: sleep to shortly before it, then poll."""
    left = deadline_s - time.monotonic()
    if left > WAKE_EARLY_S:
        time.sleep(left - WAKE_EARLY_S)
    while time.monotonic() < deadline_s:
        pass


class _BadURL(SerialException, ValueError):
    """A sim:// URL with a bad option."""


#: The reply timeout a driver needs on sim:// (ms), told by the open port as ``latency_ms``:
#: the in-process simulator answers before ``write`` returns, so a reply that is not there at
#: once never comes (a dropped reply then costs ~3 ms, not the SDKs' 34). A bus with
#: ``latency-ms=N`` (a simulated adapter's latency timer) tells N, as a real adapter whose
#: latency timer the kernel reports.
SIM_LATENCY_MS = 0.5


class Serial(SerialBase):
    """A serial port whose far end is a :class:`~servokin.sim.bus.SimBus`."""

    BAUDRATES = (4800, 9600, 14400, 19200, 38400, 57600, 76800, 115200, 128000, 230400,
                 250000, 460800, 500000, 576000, 921600, 1000000, 1152000, 2000000, 2500000,
                 3000000, 3500000, 4000000, 4500000)

    is_open: bool                                    # set by SerialBase

    def __init__(self, *args, **kwargs) -> None:
        self.sim_bus: SimBus | None = None
        self._rx: list[list] = []
        self._later: list[tuple[float, float, bytes]] = []
        super().__init__(*args, **kwargs)

    @property
    def latency_ms(self) -> float | None:
        """How late a reply may come (ms): what a driver should allow for, like the latency
        timer of a real adapter. None until the port has been opened."""
        if self.sim_bus is None:
            return None
        adapter = self.sim_bus.faults.config.latency_ms
        return max(SIM_LATENCY_MS, min(adapter, 1000.0))

    @property
    def late_reply_ms(self) -> float | None:
        """How much later than its timeout a reply may come (ms): the ``late-ms`` of the
        late replies this simulated adapter injects, 0 without them. None until opened."""
        if self.sim_bus is None:
            return None
        config = self.sim_bus.faults.config
        return float(config.late_ms) if config.late > 0 else 0.0

    # -- opening -------------------------------------------------------------------------

    def open(self) -> None:
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        if self.is_open:
            raise SerialException("Port is already open.")
        if self.sim_bus is None:
            try:
                self.sim_bus = bus_for_url(self._port)
            except OptionError as error:
                # pyserial's URL handlers raise SerialException; also a ValueError, so that
                # callers can tell a bad URL (bad input) from a port that fails
                raise _BadURL(str(error)) from None
        if self.sim_bus.unplugged:
            raise SerialException(f"could not open port {self._port}: the simulated adapter "
                                  f"was unplugged")
        self._rx.clear()
        self._later.clear()
        self.is_open = True
        self._reconfigure_port()

    def close(self) -> None:
        # the bus stays attached: re-opening this port object reaches the same servos
        self.is_open = False

    def _reconfigure_port(self) -> None:
        if self.sim_bus is not None:
            self.sim_bus.host_baud = self._baudrate

    # -- data ----------------------------------------------------------------------------
    #
    # ``_rx`` holds the readable replies as [bytes, arrival time] in order, ``_later`` those
    # not yet readable as (readable time, arrival time, bytes). Without wire timing a reply
    # is readable at once (the simulator is synchronous: a host that reads has in effect
    # waited for it), but it only *arrives* on the physical wire after the servo's return
    # delay and the bytes' time at the host's rate; ``reset_input_buffer`` discards what has
    # arrived, not what is still on its way. So a reply the host never reads (the SDK's
    # unicast Action, a TxOnly write to one id) lands after the next flush and is taken as
    # the next answer, as on real hardware (the SDK's unicast Action reply), while a late
    # reply that came during a timeout is flushed.

    def _arrive(self) -> None:
        """Move late replies whose time has come into the input buffer."""
        now = time.monotonic()
        later = self._later
        while later and later[0][0] <= now:
            _, arrives, data = later.pop(0)
            self._rx.append([data, arrives])

    def _check_plugged(self, what: str) -> None:
        if self.sim_bus is not None and self.sim_bus.unplugged:
            self._later.clear()
            raise SerialException(f"{what} failed: the simulated adapter was unplugged "
                                  f"(device disconnected)")

    def _waiting(self) -> int:
        return sum(len(item[0]) for item in self._rx)

    @property
    def in_waiting(self) -> int:
        if not self.is_open:
            raise PortNotOpenError()
        if self._later:
            self._arrive()
        if not self._rx:
            self._check_plugged("in_waiting")
        return self._waiting()

    def read(self, size: int = 1) -> bytes:
        if not self.is_open:
            raise PortNotOpenError()
        if self._later:
            self._arrive()
        rx = self._rx
        if self._timeout != 0 and self._waiting() < size:
            timeout = Timeout(self._timeout)
            while self._waiting() < size:
                if not self._later:
                    if timeout.is_infinite:
                        break        # nothing more will ever come: do not hang forever
                    time.sleep(timeout.time_left())
                    break
                wait = self._later[0][0] - time.monotonic()
                left = timeout.time_left()
                if left is not None and wait > left:
                    time.sleep(left)
                    self._arrive()
                    break
                _sleep_until(self._later[0][0])
                self._arrive()
        if not rx:
            self._check_plugged("read")
            return b""
        first = rx[0][0]
        if len(first) >= size and len(rx) == 1 or len(first) > size:
            if len(first) == size:
                rx.pop(0)
                return first
            rx[0][0] = first[size:]
            return first[:size]
        out = bytearray()
        while rx and len(out) < size:
            data = rx[0][0]
            take = size - len(out)
            if len(data) <= take:
                out += data
                rx.pop(0)
            else:
                out += data[:take]
                rx[0][0] = data[take:]
        return bytes(out)

    def write(self, data) -> int:
        if not self.is_open:
            raise PortNotOpenError()
        data = to_bytes(data)
        bus = self.sim_bus
        assert bus is not None                       # an open port has its bus
        now = time.monotonic()
        try:
            deliveries = bus.exchange(data, now)
        except PortVanished:
            self._check_plugged("write")
        if self._later:
            self._arrive()
        if bus.wire_timing and deliveries:
            done = time.monotonic()
            bus.late_by_compute += sum(1 for d in deliveries if d.readable_s < done)
        for readable, arrives, chunk in deliveries:
            if readable <= now:
                self._rx.append([chunk, arrives])
            else:
                self._later.append((readable, arrives, chunk))
        if len(self._later) > 1:
            self._later.sort(key=lambda item: item[0])
        return len(data)

    def reset_input_buffer(self) -> None:
        if not self.is_open:
            raise PortNotOpenError()
        self._check_plugged("reset_input_buffer")
        if self._later:
            self._arrive()
        if self._rx:
            now = time.monotonic()
            self._rx = [item for item in self._rx if item[1] > now]

    def reset_output_buffer(self) -> None:
        if not self.is_open:
            raise PortNotOpenError()

    def flush(self) -> None:
        if not self.is_open:
            raise PortNotOpenError()

    # -- modem lines: nothing to do ------------------------------------------------------------

    def _update_break_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    @property
    def cts(self) -> bool:
        return True

    @property
    def dsr(self) -> bool:
        return True

    @property
    def ri(self) -> bool:
        return False

    @property
    def cd(self) -> bool:
        return True
