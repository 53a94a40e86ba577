"""Named simulated buses: the one piece of process-wide simulator state, kept explicit.

A ``sim://`` URL without a name (``sim://?protocol=dxl2``) opens a fresh private bus every time
it is opened by pyserial. A URL with a name (``sim://arm?protocol=dxl2``) looks the name up in
:data:`BUSES`: the first open creates the bus from the URL's options, every later open of
``sim://arm`` (with the same options, or with none) reaches that same bus, so a program that
re-creates its port (as the SDKs' ``setBaudRate`` does) or a second open in a test sees the
same servos. A later open with *different* options is an error rather than a surprise.

Tests can also build a bus in Python and publish it under a name for code that only takes a
URL (a CLI command, a driver)::

    from servokin.sim import BUSES
    BUSES.add("arm", bus)          # now --port sim://arm reaches it
    ...
    BUSES.reset()                  # forget every named bus (tests/sim/conftest.py does this)
"""

from __future__ import annotations

from .bus import SimBus
from .options import OptionError, SimOptions, build_bus


class BusRegistry:
    """Name -> :class:`SimBus` (and the options it was made from, when made from a URL)."""

    def __init__(self) -> None:
        self._buses: dict[str, tuple[SimBus, SimOptions | None]] = {}

    def open(self, name: str, options: SimOptions, *, options_given: bool) -> SimBus:
        """The bus called ``name``, created from ``options`` on first use."""
        if name in self._buses:
            bus, made_from = self._buses[name]
            if options_given and made_from is not None and options != made_from:
                raise OptionError(f"sim://{name} is already open with other options "
                                  f"({made_from.describe()}); open it as sim://{name}")
            if options_given and made_from is None:
                raise OptionError(f"sim://{name} was set up in Python; open it as "
                                  f"sim://{name} without options")
            return bus
        bus = build_bus(options, name=name)
        self._buses[name] = (bus, options)
        return bus

    def add(self, name: str, bus: SimBus) -> SimBus:
        """Publish a bus built in Python as ``sim://name``."""
        if name in self._buses:
            raise ValueError(f"a simulated bus called {name!r} exists already")
        bus.name = name
        self._buses[name] = (bus, None)
        return bus

    def get(self, name: str) -> SimBus:
        try:
            return self._buses[name][0]
        except KeyError:
            raise KeyError(f"no simulated bus called {name!r}; named buses: "
                           + (", ".join(self._buses) or "none")) from None

    def __contains__(self, name: object) -> bool:
        return name in self._buses

    def names(self) -> list[str]:
        return sorted(self._buses)

    def remove(self, name: str) -> None:
        self._buses.pop(name, None)

    def reset(self) -> None:
        """Forget every named bus."""
        self._buses.clear()


#: The registry the ``sim://`` handler uses.
BUSES = BusRegistry()
