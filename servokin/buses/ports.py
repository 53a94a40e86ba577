"""Opening serial ports by URL, for the drivers and the tests.

The vendor SDKs' ``PortHandler.setupPort`` calls ``serial.Serial(port=...)``, which on POSIX
opens a device path only: ``sim://``, ``socket://``, ``spy://`` and ``loop://`` fail with
ENOENT (both SDKs' ``port_handler.py``, ``setupPort``). This module gives three ways around it, from the cleanest:

``open_port(url, baudrate)``
    A pyserial port for any URL or device path (``serial.serial_for_url``), opened with the
    SDKs' settings (8N1, ``timeout=0``). ``sim://`` URLs work without importing the simulator
    first.

``dynamixel_port_handler(url_or_port)`` / ``feetech_port_handler(url_or_port)``
    A ``PortHandler`` of the SDK, subclassed so that its port comes from ``open_port``, or
    is the already-open port object you pass in. ``setBaudRate`` changes the rate of the port
    it has (``port.baudrate = ...``) instead of creating a new ``Serial``, and ``openPort``
    after ``closePort`` re-opens the same object, so whatever sits behind the port (a simulated
    bus, a TCP connection) survives both. Everything else is the SDK's own code.

``url_serial_module()``
    A stand-in for the ``serial`` module inside an SDK's ``port_handler`` whose
    ``Serial(port=...)`` goes through ``serial_for_url``, for code that creates the stock
    ``PortHandler`` itself (the SDKs' examples do). In a test::

        monkeypatch.setattr(dynamixel_sdk.port_handler, "serial", ports.url_serial_module())

    The stock ``setBaudRate`` then opens a new port object each time; a simulated bus survives
    that only when it is named (``sim://NAME?...``, see :mod:`servokin.sim.registry`).

Nothing here imports an SDK until a port handler is asked for.

**One owner per port.** A local device is opened with pyserial's ``exclusive=True`` on
POSIX, whatever names it: a device path, or a pyserial URL that wraps one (``spy://DEVICE``,
``alt://DEVICE``, ``hwgrep://REGEXP``: :func:`local_device` resolves it): an advisory
``flock`` on the device, which the kernel drops when the owning process ends however it ends,
so a killed process never leaves a stale lock. A second process that opens the same device,
under any of those names, gets :class:`~servokin.errors.PortBusyError` naming the owner (its
pid and command line, from ``/proc/locks`` on Linux) before anything is sent or the port's
settings are touched. (Windows opens serial ports exclusively anyway.)
"""

from __future__ import annotations

import importlib
import os
from types import SimpleNamespace
from typing import Any

import serial

from ..errors import PortBusyError
from ..portspec import port_spec

SDK_SETTINGS = {"bytesize": serial.EIGHTBITS, "parity": serial.PARITY_NONE,
                "stopbits": serial.STOPBITS_ONE, "timeout": 0}


def _list_handler_package(url) -> None:
    # pyserial finds a scheme's handler (package.protocol_<scheme>) itself once its package is
    # in serial.protocol_handler_packages; the port layer says which package that is
    # (sim://: the simulator's), so nothing of it is imported here.
    if not isinstance(url, str) or "://" not in url:
        return
    package = port_spec(url).pyserial_package
    if package is not None and package not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(package)


def is_device_path(url) -> bool:
    """Whether ``url`` names a device (``/dev/ttyUSB0``, ``COM3``) rather than a URL."""
    return isinstance(url, str) and "://" not in url


def lock_owner(path: str) -> str | None:
    """Who holds the ``flock`` on the device ``path``: ``"pid N: command line"`` (Linux,
    from ``/proc/locks`` and ``/proc/N/cmdline``), ``"pid N"`` when the command line cannot
    be read, or None when the system does not tell."""
    try:
        st = os.stat(path)
        with open("/proc/locks") as handle:
            lines = handle.read().splitlines()
    except OSError:
        return None
    wanted = (os.major(st.st_dev), os.minor(st.st_dev), st.st_ino)
    for line in lines:
        fields = line.split()
        # "1: FLOCK  ADVISORY  WRITE 4242 00:19:7 0 EOF" (a blocked waiter's line has "->"
        # in the second field: not an owner)
        if len(fields) < 6 or fields[1] != "FLOCK":
            continue
        try:
            major, minor, inode = fields[5].split(":")
            where = (int(major, 16), int(minor, 16), int(inode))
            pid = int(fields[4])
        except ValueError:
            continue
        if where != wanted:
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as handle:
                words = handle.read().split(b"\0")
        except OSError:
            return f"pid {pid}"
        command = " ".join(w.decode(errors="replace") for w in words if w)
        return f"pid {pid}: {command}" if command else f"pid {pid}"
    return None


def lock_holder(path: str) -> tuple[int, str] | None:
    """(pid, command line) of the process that holds the ``flock`` on the device ``path``
    (the command line "" when it cannot be read), or None when the system does not tell."""
    owner = lock_owner(path)
    if owner is None:
        return None
    head, _, command = owner.partition(": ")
    try:
        return int(head.split()[1]), command
    except (IndexError, ValueError):
        return None


def usb_serial_number(device: str) -> str | None:
    """The USB serial number of the adapter at ``device`` (``/dev/ttyUSB0``, ``COM3``), or
    None when it has none or is no USB adapter (pyserial's ``list_ports``)."""
    if not is_device_path(device):
        return None
    from serial.tools import list_ports

    real = os.path.realpath(device)
    for info in list_ports.comports():
        if info.device in (device, real) and info.serial_number:
            return info.serial_number
    return None


def find_by_serial_number(serial_number: str) -> str | None:
    """The device path of the adapter with this USB serial number now, or None (an adapter
    plugged back in may come back on another path: ``/dev/ttyUSB1`` instead of ``0``)."""
    from serial.tools import list_ports

    for info in list_ports.comports():
        if info.serial_number == serial_number:
            return info.device
    return None


#: pyserial URL schemes that wrap a local device (the device is then what is locked)
WRAPPING_SCHEMES = ("spy", "alt", "hwgrep")


def local_device(url) -> str | None:
    """The local device a port name opens: a device path itself, the device that a
    ``spy://`` or ``alt://`` URL wraps, the first port a ``hwgrep://REGEXP`` URL finds (its
    ``n=N`` option: the Nth); None for ports without one (``sim://``, ``socket://``...)."""
    if not isinstance(url, str):
        return None
    if is_device_path(url):
        return url
    spec = port_spec(url)
    if spec.scheme in ("spy", "alt"):
        return spec.device
    if spec.scheme == "hwgrep":
        from serial.tools import list_ports

        regexp, *options = url.split("://", 1)[1].split("&")
        nth = 0
        for option in options:
            name, _, value = option.partition("=")
            if name == "n" and value.isdigit():
                nth = max(0, int(value) - 1)
        found = sorted(list_ports.grep(regexp))
        return found[nth][0] if nth < len(found) else None
    return None


def _busy(path: str, error: BaseException, label: str | None = None) -> PortBusyError:
    owner = lock_owner(path)
    if owner and owner.split(":")[0] == f"pid {os.getpid()}":
        who = f"this process ({owner}): it is open twice"
    else:
        who = f"another process ({owner})" if owner else "another process"
    name = path if label is None or label == path else f"{label} ({path})"
    return PortBusyError(f"{name} is in use by {who}; nothing was sent", port=label or path,
                         owner=owner, hint="stop the other program, or wait until it is done")


def _is_lock_failure(error: BaseException) -> bool:
    return "exclusively lock" in str(error)


def open_port(url: str, baudrate: int = 1_000_000, **settings) -> serial.SerialBase:
    """An open pyserial port for ``url`` (a device path or any pyserial URL).

    Settings default to what the SDKs use (8N1, non-blocking reads); pass others as keywords.
    A local device, by its path or a URL that wraps it (:func:`local_device`), is opened
    exclusively (POSIX): :class:`~servokin.errors.PortBusyError` when another process has it.
    """
    _list_handler_package(url)
    options = {**SDK_SETTINGS, **settings}
    device = local_device(url)
    if device is not None and os.name == "posix":
        options.setdefault("exclusive", True)
    try:
        return serial.serial_for_url(url, baudrate=baudrate, **options)
    except serial.SerialException as error:
        if _is_lock_failure(error):
            raise _busy(device or url, error, label=url) from None
        raise


def reopen(port: serial.SerialBase) -> None:
    """Open a closed port object again (its lock too): PortBusyError when another process
    took the device meanwhile."""
    try:
        port.open()
    except serial.SerialException as error:
        if _is_lock_failure(error):
            raise _busy(str(port.port), error) from None
        raise


def _url_setup_port(self, cflag_baud) -> bool:
    # The SDK's setupPort, with the port taken from open_port (or given) and kept.
    ser = self.ser
    if ser is None:
        self.ser = open_port(self.port_name, self.baudrate)
    else:
        if ser.baudrate != self.baudrate:
            ser.baudrate = self.baudrate
        if not ser.is_open:
            reopen(ser)
    self.is_open = True
    self.ser.reset_input_buffer()
    self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
    return True


def _make_handler_class(module_name: str, class_name: str) -> type:
    base: Any = importlib.import_module(module_name).PortHandler

    class UrlPortHandler(base):
        __doc__ = (f"{module_name}.PortHandler that opens URLs through serial_for_url and "
                   f"keeps its port object across setBaudRate and close/open.")

        def __init__(self, port) -> None:
            if isinstance(port, str):
                base.__init__(self, port)
                return
            if not hasattr(port, "read") or not hasattr(port, "write"):
                raise TypeError(f"expected a URL, a device path or an open serial port, "
                                f"not {port!r}")
            base.__init__(self, getattr(port, "port", None) or repr(port))
            self.ser = port
            self.baudrate = port.baudrate
            self.is_open = bool(port.is_open)
            self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0

        setupPort = _url_setup_port

        # When the last request that expects a reply went out and how long the SDK waits
        # for it (wall clock, seconds: the SDKs' time base), so that a bus knows until when
        # a failed request may still be answered.
        request_started_s: float | None = None
        request_timeout_s: float | None = None

        def setPacketTimeout(self, packet_length) -> None:  # noqa: N802 - the SDKs' name
            base.setPacketTimeout(self, packet_length)
            self._note_request()

        def setPacketTimeoutMillis(self, msec) -> None:  # noqa: N802
            base.setPacketTimeoutMillis(self, msec)
            self._note_request()

        def _note_request(self) -> None:
            self.request_started_s = self.packet_start_time / 1000.0
            self.request_timeout_s = self.packet_timeout / 1000.0

    UrlPortHandler.__name__ = UrlPortHandler.__qualname__ = class_name
    return UrlPortHandler


# Classes are made on first use (so importing this module imports no SDK); they hold no state.
_CLASSES: dict[str, type] = {}


def _handler_class(sdk: str) -> type:
    if sdk not in _CLASSES:
        module, name = {"dynamixel": ("dynamixel_sdk", "DynamixelUrlPortHandler"),
                        "feetech": ("scservo_sdk", "FeetechUrlPortHandler")}[sdk]
        _CLASSES[sdk] = _make_handler_class(module, name)
    return _CLASSES[sdk]


def dynamixel_port_handler(port) -> object:
    """A ``dynamixel_sdk.PortHandler`` for a URL, a device path or an open port object.
    Call ``openPort()`` (or ``setBaudRate(b)``) as usual; a port object passed in open stays
    as it is."""
    return _handler_class("dynamixel")(port)


def feetech_port_handler(port) -> object:
    """A ``scservo_sdk.PortHandler`` for a URL, a device path or an open port object."""
    return _handler_class("feetech")(port)


def url_serial_module() -> SimpleNamespace:
    """A stand-in for the ``serial`` module whose ``Serial(port=...)`` opens URLs."""

    def url_serial(port=None, **settings):
        return open_port(port, **settings)

    names = {name: getattr(serial, name) for name in dir(serial) if not name.startswith("_")}
    return SimpleNamespace(**{**names, "Serial": url_serial})
