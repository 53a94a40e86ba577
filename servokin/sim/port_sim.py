"""What ``sim://`` means to servokin: simulated servos behind the vendor SDKs, byte for byte.

URL form (every option, its values and defaults: :mod:`.protocol_sim`, pyserial's handler of
the scheme, which opens the port)::

    sim://[NAME][?option=value[&option=value...]]

What servokin reads of it here:

- the protocol the port speaks: its ``protocol`` option (``dxl2`` by default), which chooses
  among an arm's calibrations;
- NAME: a shared bus, reached by every opening of ``sim://NAME`` in the process
  (:data:`~servokin.sim.registry.BUSES`); its servos are where whoever opened it first put
  them. Without a name every opening makes new servos, which start at the arm's rest pose
  (a ``position`` option added to the URL) unless the URL gives ``position`` itself, and
  carry the arm's weight (an ``arm`` option naming it in :data:`~servokin.sim.armload.ARMS`:
  ``physics`` and ``payload`` in the URL say how, :mod:`.options`);
- a port to open again and again (setup, doctor, the simulated hand) is given a made-up name
  for as long as it is needed, so that every opening reaches the same servos.

Registered with the port layer as :data:`HANDLER` (:data:`servokin.portspec.SCHEME_HANDLERS`).
"""

from __future__ import annotations

import itertools
import urllib.parse
from typing import Any, Mapping

from ..portspec import PortSpec, SchemeHandler, SharedPort
from .options import OptionError
from .protocol_sim import parse_url, with_arm, with_start_positions
from .registry import BUSES

_names = itertools.count(1)


class SimScheme(SchemeHandler):
    """The ``sim://`` handler."""

    pyserial_package = "servokin.sim"

    def parse(self, url: str, scheme: str | None) -> PortSpec:
        try:
            name, options, _ = parse_url(url)
        except OptionError as error:
            return PortSpec(url, scheme, simulated=True, problem=str(error), handler=self)
        # a named bus that is open already speaks what its servos speak, whatever the
        # URL's default (a bus built in Python is named without options)
        protocol = BUSES.get(name).protocol if name and name in BUSES else options.protocol
        return PortSpec(url, scheme, simulated=True, protocol=protocol,
                        sim_bus_name=name, handler=self)

    def rest_url(self, spec: PortSpec, calibration, rest_ticks: Mapping[int, int], *,
                 arm: Any = None) -> str:
        if spec.problem is not None:
            return spec.url     # opening it says what is wrong, as for any other port
        from .armload import ARMS

        models = calibration.models
        ticks = dict(rest_ticks)
        for joint, second in calibration.secondaries:     # where the joint's servo is
            ticks[second.servo_id] = ticks[joint.servo_id]
        try:
            url = with_start_positions(spec.url, {i: (models[i], t) for i, t in ticks.items()})
            if arm is not None and _weighs(arm, url):
                url = with_arm(url, ARMS.register(arm, calibration))
            return url
        except OptionError:
            return spec.url

    def shared(self, spec: PortSpec, purpose: str, *, sim_buses: Mapping[str, Any] | None,
               name: str | None) -> SharedPort:
        parts = urllib.parse.urlsplit(spec.url)
        if parts.netloc:
            return SharedPort(spec.url, spec.url, {}, parts.netloc, None)
        if name is None:
            name = f"{purpose}-{next(_names)}"
            while name in BUSES:
                name = f"{purpose}-{next(_names)}"
        named = urllib.parse.urlunsplit(("sim", name, parts.path, parts.query, ""))
        made_up = name
        return SharedPort(named, spec.url, {}, name, lambda: BUSES.remove(made_up))

    def simulated_bus(self, spec: PortSpec, bus) -> Any:
        return BUSES.get(spec.sim_bus_name) if spec.sim_bus_name else None


def _weighs(arm, url: str) -> bool:
    """Whether the servos behind ``url`` are to carry ``arm``'s weight: it has masses or a
    payload, or the URL asks for physics or a payload."""
    if getattr(arm, "has_masses", False) or getattr(arm, "payload_kg", 0.0):
        return True
    _, options, _ = parse_url(url)
    return bool(options.physics or options.payload_kg)


#: the handler the port layer finds for ``sim://``
HANDLER = SimScheme()
