"""The driver interface of a device bridge, and where drivers come from.

A driver is what talks to the hardware (or stands in for it). The bridge
calls, on its own thread and clock (``now_ns``, integer ns):

``open() -> (inputs, outputs)``  lists of :class:`~cosim.device.protocol.Signal`
``read(now_ns) -> values | None``  the outputs now, None if no new sample
``write(values, now_ns)``  apply a command (inputs, INFO order and units)
``safe(values, now_ns)``  apply the safe command at once (local, never delayed)
``close()``  release the hardware (after ``safe``)
``in_effect() -> int | None``  optional: which write is in effect now (1 = the first
    ``write`` call; after ``read``), for a driver that knows when a command takes
    effect (``emulated``: after its latency); None (the default): each write at once.
    The bridge acknowledges a command (SAMPLE ``ack``) when it is in effect.

A driver class is constructed as ``cls(options, config, source)``: ``options``
is the bridge file's ``options:`` mapping (validate it with
:func:`cosim.device.config.validate_options`). Built-ins: ``emulated``
(:mod:`cosim.device.emulated`), ``udp`` (:mod:`cosim.device.udp`); third-party
drivers register an entry point in the group ``cosim.device_drivers``
(``name = "package.module:Class"``).
"""

from __future__ import annotations

import difflib
import importlib
from importlib.metadata import entry_points

from ..errors import UserError

ENTRY_POINT_GROUP = "cosim.device_drivers"
BUILTIN = {"emulated": "cosim.device.emulated:EmulatedDriver",
           "udp": "cosim.device.udp:UdpDriver"}


class Driver:
    """Base class of drivers (see the module docstring)."""

    def __init__(self, options, config, source):
        self.config, self.source = config, source

    def open(self):
        raise NotImplementedError

    def read(self, now_ns: int):
        raise NotImplementedError

    def write(self, values, now_ns: int) -> None:
        raise NotImplementedError

    def safe(self, values, now_ns: int) -> None:
        self.write(values, now_ns)

    def close(self) -> None:
        pass

    def in_effect(self) -> int | None:
        return None

    def stats(self) -> dict:
        """Counters worth printing when the bridge stops."""
        return {}


def available() -> dict[str, str]:
    """Driver name -> ``module:Class``, built-ins first, then entry points."""
    found = dict(BUILTIN)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        found.setdefault(ep.name, ep.value)
    return found


def driver_class(name: str, where: str | None = None) -> type:
    known = available()
    target = known.get(name)
    if target is None:
        close = difflib.get_close_matches(name, known, n=2)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise UserError(f"unknown device driver '{name}'{hint}; known: {', '.join(known)} "
                        f"(third-party drivers: entry point group {ENTRY_POINT_GROUP})", where)
    module, _, attr = target.partition(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as e:
        raise UserError(f"device driver '{name}' ({target}) cannot be loaded: {e}", where) from None
