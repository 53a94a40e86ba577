"""The port layer: what servokin knows of a port from its URL, and who knows it.

A ``--port`` value is a device path (``/dev/ttyUSB0``, ``COM3``) or a URL. What stands behind a
URL is decided by the handler of its scheme, the way pyserial's ``serial_for_url`` dispatches
to ``serial.urlhandler.protocol_<scheme>``: this module only finds the handler; each handler
parses its own URL and documents its form at the top of its module. :func:`port_spec` gives
the answer as one :class:`PortSpec` (is it simulated, which protocol it says it speaks, the
device under it, a simulated bus's name), and the spec's methods ask the handler what an
opening needs (the bus class for the scheme, the start positions of servos the opening
creates, a port that survives re-opening).

Handlers are named in :data:`SCHEME_HANDLERS` as ``"package.module:NAME"`` and imported only
when a URL of that scheme is looked at, so this layer imports none of them: the simulator
serves ``mock://`` and ``sim://`` from its own package, and :func:`register_scheme` adds
another (a third-party driver, a test's fake). It sits below the buses, which ask it which
class serves a URL and which pyserial package handles it, and so below the simulator, whose
handlers build on :class:`SchemeHandler`; above the calibration, whose type its hooks take
(for the type checker only: nothing of servokin is imported here at run time).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping, NamedTuple

if TYPE_CHECKING:
    from .calibration import Calibration

#: URL scheme (lower case, without ``://``) -> ``"package.module:NAME"`` of its handler, a
#: :class:`SchemeHandler` instance imported when a URL of that scheme is first looked at.
SCHEME_HANDLERS: dict[str, str] = {
    "mock": "servokin.sim.port_mock:HANDLER",
    "sim": "servokin.sim.port_sim:HANDLER",
    "spy": "servokin.portspec:WRAPPED_DEVICE",
    "alt": "servokin.portspec:WRAPPED_DEVICE",
}


class SharedPort(NamedTuple):
    """A port to open again and again (at another rate, after a reset) that reaches the same
    servos each time: the URL to open, the port as the user gave it (for messages), extra bus
    options by protocol, the name of the simulated bus behind it, and what to call when done
    (None: nothing)."""

    url: str
    label: str
    bus_options: dict[str, dict[str, Any]]
    bus_name: str | None
    cleanup: Callable[[], None] | None


@dataclass(frozen=True)
class PortSpec:
    """What a port's URL says, as its scheme's handler reads it.

    Parameters
    ----------
    url : str
        The port as given.
    scheme : str or None
        The URL scheme in lower case (``"sim"``, ``"socket"``); None for a device path.
    device : str or None
        The device path under the port (the path itself, or the port a ``spy://`` or
        ``alt://`` URL wraps); None when no local device is named.
    simulated : bool
        Simulated servos answer (``mock://``, ``sim://``): nobody can move them by hand.
    in_memory : bool
        The simulator's in-memory bus (``mock://``): no bytes, no port, nothing kept after the
        process ends.
    protocol : str or None
        The protocol the port says it speaks (a ``sim://`` URL's ``protocol`` option); None
        when the calibration decides, and for a malformed URL.
    sim_bus_name : str or None
        The name of a shared simulated bus (``sim://NAME``).
    problem : str or None
        Why the URL is malformed, in words; opening the port raises for it.
    handler : SchemeHandler
        The handler that read it (its methods answer the questions below).
    """

    url: str
    scheme: str | None
    device: str | None = None
    simulated: bool = False
    in_memory: bool = False
    protocol: str | None = None
    sim_bus_name: str | None = None
    problem: str | None = None
    handler: "SchemeHandler" = field(kw_only=True, repr=False, compare=False)

    @property
    def bus_class(self) -> str | None:
        """``"package.module:Class"`` of the bus that serves this port whatever the protocol
        (``mock://``: the simulator's mock bus), or None: the protocol's driver."""
        return self.handler.bus_class

    @property
    def pyserial_package(self) -> str | None:
        """The package pyserial finds this scheme's ``protocol_<scheme>`` module in (None:
        pyserial's own, or a device path)."""
        return self.handler.pyserial_package

    def start_at_rest(self, arm, calibration: "Calibration",
                      bus_options: Mapping[str, Any] | None = None) -> tuple[str, dict[str, Any]]:
        """(URL, bus options) under which the simulated servos an opening of this port creates
        start at ``arm``'s rest pose, as far as the calibrated ranges allow.

        Parameters
        ----------
        arm : Arm
            The arm whose rest pose (``arm.rest_deg``, degrees) the servos take.
        calibration : Calibration
            Its calibration (bound to the arm here).
        bus_options : mapping, optional
            Options the caller gives the bus; a start position given there (or in the URL)
            is left as it is.

        Returns
        -------
        (str, dict)
            The URL to open and the bus options. Real ports, shared simulated buses (whose
            servos are where they are) and malformed URLs come back unchanged.
        """
        bound, rest = _at_rest(arm, calibration)
        options = self.handler.rest_options(self, bound, rest, dict(bus_options or {}), arm=arm)
        return self.handler.rest_url(self, bound, rest, arm=arm), options

    def rest_options(self, arm, calibration: "Calibration") -> dict[str, Any]:
        """The bus options alone of :meth:`start_at_rest` (the URL as it is): what a bus
        opened on this very URL needs for its servos to start at rest."""
        bound, rest = _at_rest(arm, calibration)
        return self.handler.rest_options(self, bound, rest, {}, arm=arm)

    def shared(self, purpose: str, *, sim_buses: Mapping[str, Any] | None = None,
               name: str | None = None) -> SharedPort:
        """This port, made to reach the same servos every time it is opened (see
        :class:`SharedPort`).

        Parameters
        ----------
        purpose : str
            What it is for (``"setup"``): names a simulated bus made up for it.
        sim_buses : mapping of str to simulated bus, optional
            For an in-memory port: the simulated bus to put behind each protocol.
        name : str, optional
            The name to publish an unnamed simulated bus under (default: made up from
            ``purpose``).

        Returns
        -------
        SharedPort
        """
        return self.handler.shared(self, purpose, sim_buses=sim_buses, name=name)

    def simulated_bus(self, bus) -> Any:
        """The simulated servos behind ``bus`` (open on this port), for moving them from
        outside (a simulated hand); None for a real port."""
        return self.handler.simulated_bus(self, bus)

    def new_servo_bench(self, calibration: "Calibration",
                        clock: Callable[[], float] | None = None) -> Any:
        """A simulated bench that plugs a brand-new servo in for each joint being set up
        (``.buses``: the simulated bus by protocol; ``.connect(target)``: the next servo), or
        None where a person plugs real servos in."""
        return self.handler.new_servo_bench(self, calibration, clock)

    def arm_at_rest(self, arm, calibration: "Calibration") -> dict[str, Any] | None:
        """Simulated buses (by protocol) holding the calibrated arm at its rest pose, for
        openers that re-open this port at several rates; None when the port brings its own
        servos (a real port, ``sim://``)."""
        bound, rest = _at_rest(arm, calibration)
        return self.handler.arm_at_rest(self, bound, rest, arm=arm)


def rest_ticks(arm, calibration: "Calibration") -> dict[int, int]:
    """The arm's rest pose in ticks, ``{servo_id: tick}``, inside the calibrated ranges:
    where the simulated servos an opening creates start."""
    return calibration.bind(arm).angles_to_ticks(arm.rest_deg)[0]


def _at_rest(arm, calibration: "Calibration") -> tuple["Calibration", dict[int, int]]:
    bound = calibration.bind(arm)
    return bound, rest_ticks(arm, bound)


class SchemeHandler:
    """What a URL scheme means to servokin. The base class is a port that brings real
    servos (a device path, ``socket://``, any pyserial URL servokin knows nothing more of);
    a handler of simulated servos overrides what differs. Subclasses parse their own URLs."""

    #: the bus class that serves the scheme whatever the protocol (None: the driver)
    bus_class: str | None = None
    #: the package holding pyserial's ``protocol_<scheme>`` module (None: pyserial's own)
    pyserial_package: str | None = None

    def parse(self, url: str, scheme: str | None) -> PortSpec:
        """The :class:`PortSpec` of ``url``; never raises (a malformed URL says so in
        ``problem``, and opening it raises)."""
        return PortSpec(url, scheme, device=url if scheme is None else None, handler=self)

    def rest_options(self, spec: PortSpec, calibration: "Calibration",
                     rest_ticks: Mapping[int, int], bus_options: dict[str, Any], *,
                     arm: Any = None) -> dict[str, Any]:
        """``bus_options`` with what makes the servos an opening creates start at
        ``rest_ticks`` (ticks by servo id) and, simulated, carry ``arm``'s weight."""
        return bus_options

    def rest_url(self, spec: PortSpec, calibration: "Calibration",
                 rest_ticks: Mapping[int, int], *, arm: Any = None) -> str:
        """The URL that makes the servos an opening creates start at ``rest_ticks`` (and,
        simulated, carry ``arm``'s weight)."""
        return spec.url

    def shared(self, spec: PortSpec, purpose: str, *, sim_buses: Mapping[str, Any] | None,
               name: str | None) -> SharedPort:
        return SharedPort(spec.url, spec.url, {}, None, None)

    def simulated_bus(self, spec: PortSpec, bus) -> Any:
        return None

    def new_servo_bench(self, spec: PortSpec, calibration: "Calibration",
                        clock: Callable[[], float] | None) -> Any:
        return None

    def arm_at_rest(self, spec: PortSpec, calibration: "Calibration",
                    rest_ticks: Mapping[int, int], *, arm: Any = None) -> dict[str, Any] | None:
        return None


class WrappedDevice(SchemeHandler):
    """pyserial's wrappers of a local port, ``spy://PORT[?options]`` and
    ``alt://PORT[?class=...]``: real servos on the device PORT."""

    def parse(self, url: str, scheme: str | None) -> PortSpec:
        device = url.split("://", 1)[1].split("?", 1)[0] or None
        return PortSpec(url, scheme, device=device, handler=self)


#: the handler of device paths and of URLs of schemes without one of their own
REAL_PORT = SchemeHandler()
#: the handler of ``spy://`` and ``alt://``
WRAPPED_DEVICE = WrappedDevice()

_resolved: dict[str, SchemeHandler] = {}


def register_scheme(scheme: str, target: str) -> None:
    """Let the handler ``target`` (``"package.module:NAME"``, a :class:`SchemeHandler`)
    answer for URLs of ``scheme`` (``"mock"``, without ``://``)."""
    if ":" not in target:
        raise ValueError(f"a scheme handler is named 'package.module:NAME', not {target!r}")
    SCHEME_HANDLERS[scheme.lower()] = target
    _resolved.pop(scheme.lower(), None)


def scheme_of(url: str) -> str | None:
    """The scheme of a URL in lower case (``"sim"``), or None for a device path."""
    text = str(url)
    return text.split("://", 1)[0].lower() if "://" in text else None


def handler_for(scheme: str | None) -> SchemeHandler:
    """The handler of ``scheme`` (imported now); :data:`REAL_PORT` for None and for schemes
    without a handler of their own."""
    if scheme is None:
        return REAL_PORT
    handler = _resolved.get(scheme)
    if handler is None:
        target = SCHEME_HANDLERS.get(scheme)
        if target is None:
            return REAL_PORT
        module_name, _, name = target.partition(":")
        handler = _resolved[scheme] = getattr(importlib.import_module(module_name), name)
    return handler


def port_spec(url: str | PortSpec) -> PortSpec:
    """What servokin knows of the port ``url`` (a device path or a URL), from its scheme's
    handler.

    Parameters
    ----------
    url : str or PortSpec
        A ``--port`` value (a spec is returned as it is).

    Returns
    -------
    PortSpec
    """
    if isinstance(url, PortSpec):
        return url
    text = str(url)
    scheme = scheme_of(text)
    return handler_for(scheme).parse(text, scheme)
