"""Key expressions of the cosim bus, layout version 1.

Everything a run puts on the bus lives under ``cosim/v1/<run>/``, so two runs
on one bus never mix::

    cosim/v1/<run>/<component>/in      master -> server: STEP (t, dt, inputs)
    cosim/v1/<run>/<component>/out     server -> master: OUTPUTS after a step
    cosim/v1/<run>/<component>/ctl     master -> server: lifecycle commands
    cosim/v1/<run>/<component>/state   server -> master: replies to ctl
    cosim/v1/<run>/<component>/alive   liveliness token of the server
    cosim/v1/<run>/<component>/master/<id>  liveliness token of a master (hex id)
    cosim/v1/<run>/telemetry/<component>   decimated outputs of a running master
    cosim/v1/<run>/device/<device>/info     device -> proxy: variable list (queryable)
    cosim/v1/<run>/device/<device>/sample   device -> proxy: SAMPLE at the device's rate
    cosim/v1/<run>/device/<device>/command  proxy -> device: COMMAND every macro step
    cosim/v1/<run>/device/<device>/alive    liveliness token of the device bridge
    cosim/v1/<run>/estop                    any put: every device and master of the run safe
    cosim/v1/<run>/events                   master -> viewers: faults and the end status (CTL, JSON)

``<run>`` and ``<component>`` are single key chunks (``[A-Za-z0-9_.-]+``);
``telemetry``, ``device``, ``estop`` and ``events`` are reserved as component names. Every key has
one writer, which is what an ACL enforces (``examples/zenoh/server_acl.json5``): the
master writes ``in``, ``ctl``, ``master/<id>``, telemetry, ``events`` and ``device/*/command``; the
server writes ``out``, ``state`` and ``alive`` (its own, never through a node's
ingress); a device bridge writes its own ``device/<device>/{info,sample,alive}``; any
operator identity may put on ``estop``; anyone authenticated may read. A new key
family names its writer the same way. docs/device_protocol.md describes the device keys.
"""

from __future__ import annotations

import re

from ..errors import UserError

VERSION = 1
ROOT = f"cosim/v{VERSION}"
TELEMETRY = "telemetry"
DEVICE = "device"
ESTOP = "estop"
EVENTS = "events"
RESERVED = (TELEMETRY, DEVICE, ESTOP, EVENTS)
CHANNELS = ("in", "out", "ctl", "state", "alive", "master")
DEVICE_CHANNELS = ("info", "sample", "command", "alive")

_CHUNK = re.compile(r"^[A-Za-z0-9_.-]+$")


def check_chunk(value: str, what: str) -> str:
    """``value`` if it is a valid single key chunk, else UserError."""
    if not isinstance(value, str) or not _CHUNK.match(value):
        raise UserError(f"{what} {value!r} must match [A-Za-z0-9_.-]+ "
                        "(one Zenoh key chunk, no '/', '*', '$', '?', '#')")
    return value


def component_key(run: str, component: str, channel: str) -> str:
    """Key of one channel of a served component."""
    if channel not in CHANNELS:
        raise ValueError(f"unknown channel {channel!r}; one of {', '.join(CHANNELS)}")
    check_chunk(run, "run id")
    check_chunk(component, "component name")
    if component in RESERVED:
        raise UserError(f"component name '{component}' is reserved on the bus")
    return f"{ROOT}/{run}/{component}/{channel}"


def device_key(run: str, device: str, channel: str) -> str:
    """Key of one channel of a device (its bridge) in run ``run``."""
    if channel not in DEVICE_CHANNELS:
        raise ValueError(f"unknown device channel {channel!r}; one of {', '.join(DEVICE_CHANNELS)}")
    check_chunk(run, "run id")
    check_chunk(device, "device name")
    return f"{ROOT}/{run}/{DEVICE}/{device}/{channel}"


def estop_key(run: str) -> str:
    """The run's e-stop key: any put on it sends every device and master of the run safe."""
    check_chunk(run, "run id")
    return f"{ROOT}/{run}/{ESTOP}"


def events_key(run: str) -> str:
    """The run's event key: the master puts each fault and, at the end, its status."""
    check_chunk(run, "run id")
    return f"{ROOT}/{run}/{EVENTS}"


def master_token_key(run: str, component: str, master_id: int | str = "*") -> str:
    """Liveliness key of master ``master_id`` (``*``: all masters) of a component."""
    mid = master_id if isinstance(master_id, str) else f"{master_id:016x}"
    return f"{component_key(run, component, 'master')}/{mid}"


def telemetry_key(run: str, component: str = "*") -> str:
    """Key (or, with ``*``, key expression) of a run's telemetry."""
    check_chunk(run, "run id")
    if component != "*":
        check_chunk(component, "component name")
    return f"{ROOT}/{run}/{TELEMETRY}/{component}"


def parse_telemetry_key(key: str) -> tuple[str, str]:
    """``(run, component)`` of a telemetry key; ValueError otherwise."""
    parts = str(key).split("/")
    if len(parts) != 5 or "/".join(parts[:2]) != ROOT or parts[3] != TELEMETRY:
        raise ValueError(f"not a cosim telemetry key: {key!r}")
    return parts[2], parts[4]
