"""Codec and key layout: exact round trips, clear errors on bad bytes, no pickle."""

import math
import struct

import pytest

from cosim.bus import codec, keys
from cosim.bus.protocol import description_from_json, description_to_json
from cosim.errors import UserError


def test_round_trip_is_bit_exact():
    values = [0.1, -0.0, 1e-308, 5e-324, math.inf, -math.inf, 2.0 ** 53, 1 / 3]
    data = codec.encode(codec.STEP, 7, values, t_ns=10**12, dt_ns=10**6,
                        schema=codec.schema_hash(["a", "b"]))
    m = codec.decode(data)
    assert (m.kind, m.seq, m.t_ns, m.dt_ns) == (codec.STEP, 7, 10**12, 10**6)
    assert [struct.pack("<d", x) for x in m.values] == [struct.pack("<d", x) for x in values]
    assert len(data) == codec.HEADER_SIZE + 8 * len(values)
    nan = codec.decode(codec.encode(codec.OUTPUTS, 1, [math.nan])).values[0]
    assert math.isnan(nan)


def test_body_and_header_layout():
    data = codec.encode(codec.CTL, 3, body={"op": "setup", "start": 0.0})
    assert data[:4] == b"CSIM" and data[4] == codec.VERSION and data[5] == codec.CTL
    assert codec.decode(data).json() == {"op": "setup", "start": 0.0}
    assert b"pickle" not in data and not data.startswith(b"\x80")


@pytest.mark.parametrize("data, match", [
    (b"", "too short"),
    (b"XXXX" + bytes(40), "bad magic"),
    (b"CSIM\x09\x01" + bytes(38), "version 9"),
    (b"CSIM\x01\x63" + bytes(38), "unknown message kind 99"),
])
def test_bad_bytes_raise_clear_errors(data, match):
    with pytest.raises(codec.CodecError, match=match):
        codec.decode(data)


def test_truncated_values_and_bad_json():
    data = codec.encode(codec.OUTPUTS, 1, [1.0, 2.0])
    with pytest.raises(codec.CodecError, match="truncated: header says 2 values"):
        codec.decode(data[:-3])
    bad = codec.decode(codec.encode(codec.REPLY, 1) + b"{not json")
    with pytest.raises(codec.CodecError, match="not valid JSON"):
        bad.json()


def test_schema_hash_depends_on_names_and_order():
    assert codec.schema_hash(["a", "b"]) != codec.schema_hash(["b", "a"])
    assert codec.schema_hash(["a", "b"]) == codec.schema_hash(["a", "b"])


def test_keys_are_versioned_and_namespaced_by_run():
    assert keys.component_key("run1", "vessel", "in") == "cosim/v1/run1/vessel/in"
    assert keys.telemetry_key("run1") == "cosim/v1/run1/telemetry/*"
    assert keys.parse_telemetry_key("cosim/v1/r/telemetry/c") == ("r", "c")
    for bad in ("a/b", "*", "x$y", ""):
        with pytest.raises(UserError, match="one Zenoh key chunk"):
            keys.component_key(bad, "c", "in")
    with pytest.raises(UserError, match="reserved"):
        keys.component_key("r", "telemetry", "in")


def test_model_description_json_round_trip():
    from cosim import registry
    md = registry.describe("sine")
    back = description_from_json(description_to_json(md))
    assert back.variables == md.variables
    assert (back.type_name, back.can_get_and_set_state) == (md.type_name, md.can_get_and_set_state)
