"""The device protocol, version 1 (docs/device_protocol.md has the byte layout).

A device (its bridge) declares liveliness on ``.../device/<name>/alive``,
answers queries on ``.../info`` with an INFO message (JSON body: its variable
list), publishes SAMPLEs on ``.../sample`` at its own rate and takes COMMANDs
from ``.../command``. Messages are bus codec messages (:mod:`cosim.bus.codec`,
44-byte header + float64 values); per kind the header fields mean:

========  ==================  ==============================  ===========================
kind      seq                 t_ns                            dt_ns
========  ==================  ==============================  ===========================
COMMAND   command count, 1..  the master's step time, ns      the master's step, ns
SAMPLE    sample count, 1..   the device's clock, ns          *ack*: seq of the last
                                                              command applied (0: none)
========  ==================  ==============================  ===========================

``schema`` is :func:`values_schema` of the variable names (0: unchecked, for
devices that cannot hash). ``flags`` on a COMMAND: :data:`SAFE` (apply the
safe command); on a SAMPLE the device's state bits :data:`SAFE`,
:data:`WATCHDOG`, :data:`ESTOP`, :data:`LIMIT`. Values: the inputs (COMMAND)
or outputs (SAMPLE) in INFO order, in their INFO units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..bus import codec
from ..bus.codec import COMMAND, INFO, SAMPLE, CodecError
from ..component import Real, Variable
from ..errors import UserError

PROTOCOL = 1

# flags (header offset 6, uint16)
SAFE = 1        # COMMAND: apply the safe command; SAMPLE: the device holds its safe command
WATCHDOG = 2    # SAMPLE: commands stopped coming, the device went safe by itself
ESTOP = 4       # SAMPLE: e-stop received (latched until the bridge restarts)
LIMIT = 8       # SAMPLE: a command broke a limit and was refused (latched)
FLAG_NAMES = {SAFE: "safe", WATCHDOG: "watchdog", ESTOP: "estop", LIMIT: "limit"}


def flag_text(flags: int) -> str:
    return "+".join(n for bit, n in FLAG_NAMES.items() if flags & bit) or "ok"


def values_schema(names) -> int:
    """The ``schema`` header field of a COMMAND (input names) or SAMPLE (output names)."""
    return codec.schema_hash(names)


@dataclass(frozen=True)
class Signal:
    """One device variable: ``name`` (a Python identifier), SI ``unit``, range."""

    name: str
    unit: str = ""
    min: float | None = None
    max: float | None = None
    description: str = ""

    def as_dict(self) -> dict:
        return {"name": self.name, "unit": self.unit, "min": self.min, "max": self.max,
                "description": self.description}

    def variable(self, causality: str, start: float = 0.0) -> Variable:
        return Real(self.name, causality, start, self.unit, self.description,
                    min=self.min, max=self.max)


@dataclass
class DeviceInfo:
    """What a device declares once: its inputs (commands), outputs (samples), rate (Hz),
    watchdog (s: commands silent this long -> safe) and safe command (input values)."""

    name: str
    inputs: list[Signal]
    outputs: list[Signal]
    rate: float
    watchdog: float
    safe: dict[str, float] = field(default_factory=dict)

    def __post_init__(self):
        self.input_schema = values_schema(s.name for s in self.inputs)
        self.output_schema = values_schema(s.name for s in self.outputs)

    def safe_values(self) -> list[float]:
        return [float(self.safe.get(s.name, 0.0)) for s in self.inputs]

    def as_json(self) -> dict:
        return {"protocol": PROTOCOL, "device": self.name, "rate": self.rate,
                "watchdog": self.watchdog, "safe": dict(self.safe),
                "inputs": [s.as_dict() for s in self.inputs],
                "outputs": [s.as_dict() for s in self.outputs]}

    @classmethod
    def from_json(cls, d: Any, where: str = "INFO") -> "DeviceInfo":
        try:
            if d.get("protocol") != PROTOCOL:
                raise UserError(f"device protocol {d.get('protocol')!r}, this cosim speaks "
                                f"{PROTOCOL}", where)
            sigs = {k: [Signal(str(s["name"]), str(s.get("unit") or ""),
                               _opt(s.get("min")), _opt(s.get("max")),
                               str(s.get("description") or ""))
                        for s in d[k]] for k in ("inputs", "outputs")}
            return cls(str(d["device"]), sigs["inputs"], sigs["outputs"], float(d["rate"]),
                       float(d["watchdog"]),
                       {str(k): float(v) for k, v in (d.get("safe") or {}).items()})
        except UserError:
            raise
        except (AttributeError, KeyError, TypeError, ValueError) as e:
            raise UserError(f"malformed device INFO: {type(e).__name__}: {e}", where) from None


def _opt(x) -> float | None:
    return None if x is None else float(x)


def encode_info(info: DeviceInfo) -> bytes:
    return codec.encode(INFO, 0, body=info.as_json())


def decode_info(data: bytes, where: str = "INFO") -> DeviceInfo:
    try:
        msg = codec.decode(data)
        if msg.kind != INFO:
            raise CodecError(f"expected INFO, got {codec.KIND_NAMES[msg.kind]}")
        body = msg.json()
    except CodecError as e:
        raise UserError(f"bad device INFO: {e}", where) from None
    return DeviceInfo.from_json(body, where)


def encode_command(seq: int, values, t_ns: int, dt_ns: int, schema: int, flags: int = 0) -> bytes:
    return codec.encode(COMMAND, seq, values, t_ns, dt_ns, schema, flags=flags)


def encode_sample(seq: int, values, t_ns: int, ack: int, schema: int, flags: int = 0) -> bytes:
    return codec.encode(SAMPLE, seq, values, t_ns, ack, schema, flags=flags)


def check_message(data: bytes, kind: int, count: int, schema: int) -> codec.Message:
    """Decode a COMMAND/SAMPLE with ``count`` values and ``schema`` (or 0); CodecError if not."""
    msg = codec.decode(data)
    if msg.kind != kind:
        raise CodecError(f"expected {codec.KIND_NAMES[kind]}, got {codec.KIND_NAMES[msg.kind]}")
    if len(msg.values) != count:
        raise CodecError(f"{codec.KIND_NAMES[kind]} has {len(msg.values)} values, "
                         f"expected {count}")
    if msg.schema not in (0, schema):
        raise CodecError(f"{codec.KIND_NAMES[kind]} schema {msg.schema:#x} is not the "
                         f"declared variables' {schema:#x}")
    return msg
