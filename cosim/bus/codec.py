"""Binary wire format of the cosim bus (never pickle).

One message is a fixed 44-byte little-endian header, ``count`` float64 values
and an optional UTF-8 JSON body::

    offset size  field
    0      4     magic b"CSIM"
    4      1     version (1)
    5      1     kind (STEP, OUTPUTS, CTL, REPLY, ERROR, TELEMETRY;
                 device protocol: SAMPLE, COMMAND, INFO)
    6      2     flags, by kind: OUTPUTS: END (the component ended the simulation, at
                 t_ns); device protocol: state bits, docs/device_protocol.md; else 0
    8      4     count: number of float64 values
    12     8     seq: sequence number (uint64)
    20     8     t_ns: simulation time, integer ns (int64)
    28     8     dt_ns: step size, integer ns (int64)
    36     8     schema: hash of the variable names the values belong to;
                 on ctl/state (CTL, REPLY, ERROR) the id of the master instead
    44     8*n   values, float64 little-endian
    44+8n  rest  JSON body (CTL/REPLY/ERROR only), may be empty

A STEP carries ``t``, ``dt`` (seconds, as float64, so the server calls
``do_step`` with the master's exact floats) followed by the inputs; OUTPUTS and
TELEMETRY carry the outputs. Integers and booleans travel as float64 (exact up
to 2**53). :func:`decode` raises :class:`CodecError` on anything malformed.
"""

from __future__ import annotations

import hashlib
import json
import struct
from typing import Any, Iterable, NamedTuple, Sequence

MAGIC = b"CSIM"
VERSION = 1

STEP, OUTPUTS, CTL, REPLY, ERROR, TELEMETRY = 1, 2, 3, 4, 5, 6
END = 1   # flag of OUTPUTS: the served component asked to end the run (t_ns: its end time)
SAMPLE, COMMAND, INFO = 7, 8, 9          # the device protocol (cosim.device)
KIND_NAMES = {STEP: "STEP", OUTPUTS: "OUTPUTS", CTL: "CTL", REPLY: "REPLY",
              ERROR: "ERROR", TELEMETRY: "TELEMETRY", SAMPLE: "SAMPLE", COMMAND: "COMMAND",
              INFO: "INFO"}

# put session-locally on a channel to end a wait blocked in Zenoh (loss, timeout, stop);
# not a valid message, so a remote peer could never be mistaken for it
WAKE = b"cosim-local-wake"

_HEADER = struct.Struct("<4sBBHIQqqQ")
HEADER_SIZE = _HEADER.size  # 44
_structs: dict[int, struct.Struct] = {}


class CodecError(ValueError):
    """Bytes that are not a valid cosim bus message."""


class Message(NamedTuple):
    kind: int
    seq: int
    t_ns: int
    dt_ns: int
    schema: int
    values: tuple
    body: bytes
    flags: int = 0

    def json(self) -> Any:
        """The JSON body, decoded (None if empty)."""
        if not self.body:
            return None
        try:
            return json.loads(self.body)
        except (UnicodeDecodeError, ValueError) as e:
            raise CodecError(f"{KIND_NAMES[self.kind]} message seq {self.seq}: "
                             f"body is not valid JSON ({e})") from None


def message_struct(n: int) -> struct.Struct:
    """The Struct of a message with ``n`` values and no body (the hot path's packer).

    Its fields: magic, version, kind, flags, count, seq, t_ns, dt_ns, schema, *values.
    """
    s = _structs.get(n)
    if s is None:
        s = _structs[n] = struct.Struct(f"<4sBBHIQqqQ{n}d")
    return s


def schema_hash(names: Iterable[str]) -> int:
    """64-bit hash of an ordered list of variable names."""
    h = hashlib.blake2b("\n".join(names).encode(), digest_size=8)
    return int.from_bytes(h.digest(), "little")


def encode(kind: int, seq: int, values: Sequence[float] = (), t_ns: int = 0,
           dt_ns: int = 0, schema: int = 0, body: Any = None, flags: int = 0) -> bytes:
    """One message; ``body`` (CTL/REPLY/ERROR/INFO) is JSON-encoded."""
    if kind not in KIND_NAMES:
        raise CodecError(f"unknown message kind {kind}")
    data = message_struct(len(values)).pack(MAGIC, VERSION, kind, flags, len(values), seq,
                                      t_ns, dt_ns, schema, *values)
    if body is not None:
        data += json.dumps(body, separators=(",", ":"), allow_nan=True).encode()
    return data


def decode(data: bytes) -> Message:
    """Parse one message; CodecError names what is wrong."""
    n = len(data)
    if n < HEADER_SIZE:
        raise CodecError(f"message too short: {n} bytes, header is {HEADER_SIZE}")
    magic, version, kind, flags, count, seq, t_ns, dt_ns, schema = _HEADER.unpack_from(data)
    if magic != MAGIC:
        raise CodecError(f"bad magic {magic!r}, expected {MAGIC!r} (not a cosim message)")
    if version != VERSION:
        raise CodecError(f"wire format version {version}, this cosim speaks {VERSION}")
    if kind not in KIND_NAMES:
        raise CodecError(f"unknown message kind {kind}")
    end = HEADER_SIZE + 8 * count
    if n < end:
        raise CodecError(f"{KIND_NAMES[kind]} message truncated: header says {count} "
                         f"values ({end} bytes), got {n} bytes")
    values = struct.unpack_from(f"<{count}d", data, HEADER_SIZE) if count else ()
    return Message(kind, seq, t_ns, dt_ns, schema, values, bytes(data[end:]), flags)
