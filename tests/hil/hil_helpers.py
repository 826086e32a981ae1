"""Helpers of the hardware-in-the-loop tests (a uniquely named module)."""

import sys
from pathlib import Path

from cosim.bus import codec
from cosim.device.protocol import COMMAND, DeviceInfo, Signal, encode_sample

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "bus"))
from bus_helpers import wait_for  # noqa: E402,F401


def winch_info(**kw) -> DeviceInfo:
    """A device with one command u (V, +-10) and outputs f (N, 0..50) and speed (rpm)."""
    args = dict(name="rig", inputs=[Signal("u", "V", -10.0, 10.0)],
                outputs=[Signal("f", "N", 0.0, 50.0), Signal("speed", "rpm")],
                rate=500.0, watchdog=0.05, safe={"u": 0.0})
    args.update(kw)
    return DeviceInfo(**args)


def sample(info, seq, values, t_ns=None, ack=0, flags=0) -> bytes:
    return encode_sample(seq, values, seq * 2_000_000 if t_ns is None else t_ns, ack,
                         info.output_schema, flags)


def commands(data_list):
    """The COMMAND messages among ``data_list`` (decoded)."""
    out = [codec.decode(d) for d in data_list]
    assert all(m.kind == COMMAND for m in out)
    return out
