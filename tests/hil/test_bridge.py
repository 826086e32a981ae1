"""DeviceBridge with a fake clock: watchdog, limits, e-stop, garbage, the SAFE command."""

import pytest

from cosim.bus import codec
from cosim.device.bridge import DeviceBridge
from cosim.device.clock import FakeClock
from cosim.device.protocol import ESTOP, LIMIT, SAFE, WATCHDOG, encode_command
from cosim.safety import Limit

from hil_helpers import winch_info


class Recorded:
    """A driver that records what it is told; its sample is the last value applied."""

    def __init__(self):
        self.calls, self.u = [], None

    def read(self, now):
        return (self.u if self.u is not None else -1.0, 0.0)

    def write(self, values, now):
        self.calls.append(("write", values[0], now))
        self.u = values[0]

    def safe(self, values, now):
        self.calls.append(("safe", values[0], now))
        self.u = values[0]

    def close(self):
        self.calls.append(("close",))

    def stats(self):
        return {}


def make(**limits):
    clock = FakeClock(0)
    info = winch_info(watchdog=0.05, rate=500.0, safe={"u": 0.5})
    samples = []
    b = DeviceBridge(info, Recorded(), samples.append, clock,
                     {k: Limit(k, **v) for k, v in limits.items()}, log=lambda text: None)
    b.open()
    return b, clock, samples, info


def cmd(info, seq, u, t_ns=None, flags=0):
    return encode_command(seq, (u,), seq * 2_000_000 if t_ns is None else t_ns, 2_000_000,
                          info.input_schema, flags)


def last(samples):
    m = codec.decode(samples[-1])
    return m.values[0], m.dt_ns, m.flags        # value, ack, flags


def test_safe_until_the_first_command_then_applied_and_acknowledged():
    b, clock, samples, info = make()
    b.tick(0)
    assert last(samples) == (0.5, 0, SAFE)
    b.on_command(cmd(info, 1, 2.0))
    b.on_command(cmd(info, 2, 3.0))          # supersedes 1 before the tick
    b.tick(2_000_000)
    assert last(samples) == (3.0, 2, 0)
    assert b.counts["superseded"] == 1 and b.driver.calls[-1] == ("write", 3.0, 2_000_000)


def test_watchdog_applies_the_safe_command_after_its_time_and_commands_resume():
    b, clock, samples, info = make()
    b.on_command(cmd(info, 1, 2.0))
    b.tick(0)
    b.tick(50_000_000)                       # 50 ms without a command: not yet (> watchdog)
    assert last(samples) == (2.0, 1, 0)
    b.tick(52_000_000)
    assert last(samples) == (0.5, 1, SAFE | WATCHDOG)
    assert b.driver.calls[-1] == ("safe", 0.5, 52_000_000)
    assert b.counts["watchdog_trips"] == 1
    b.tick(54_000_000)                       # stays safe, trips once
    assert b.counts["watchdog_trips"] == 1
    b.on_command(cmd(info, 2, 1.0))
    b.tick(56_000_000)
    assert last(samples) == (1.0, 2, 0)


def test_a_command_breaking_a_limit_is_refused_and_latches_safe():
    b, clock, samples, info = make(u={"max_rate": 100.0})
    b.on_command(cmd(info, 1, 11.0))           # the device's own range is +-10 V
    b.tick(0)
    assert last(samples) == (0.5, 0, SAFE | LIMIT)
    b.on_command(cmd(info, 2, 1.0))            # latched: refused too
    b.tick(2_000_000)
    assert last(samples) == (0.5, 0, SAFE | LIMIT) and b.counts["refused"] == 2


def test_rate_limit_between_commands():
    b, clock, samples, info = make(u={"max_rate": 100.0})   # V/s
    b.on_command(cmd(info, 1, 1.0))
    b.tick(0)
    b.on_command(cmd(info, 2, 1.1))            # 0.1 V in 2 ms = 50 V/s: fine
    b.tick(2_000_000)
    assert last(samples) == (1.1, 2, 0)
    b.on_command(cmd(info, 3, 1.5))            # 0.4 V in 2 ms = 200 V/s
    b.tick(4_000_000)
    assert last(samples)[2] == SAFE | LIMIT
    assert "rate limit" in b.events[-1][1]


def test_estop_latches_safe_and_refuses_commands():
    b, clock, samples, info = make()
    b.on_command(cmd(info, 1, 2.0))
    b.tick(0)
    b.on_estop("e-stop on cosim/v1/r/estop")
    b.on_command(cmd(info, 2, 3.0))
    b.tick(2_000_000)
    assert last(samples) == (0.5, 1, SAFE | ESTOP)
    b.on_command(cmd(info, 3, 3.0))
    b.tick(4_000_000)
    assert last(samples)[2] & ESTOP and b.counts["refused"] == 2


def test_safe_flagged_command_applies_the_safe_command():
    b, clock, samples, info = make()
    b.on_command(cmd(info, 1, 2.0))
    b.tick(0)
    b.on_command(cmd(info, 2, 9.0, flags=SAFE))
    b.tick(2_000_000)
    assert last(samples) == (0.5, 2, SAFE)


@pytest.mark.parametrize("data", [
    b"", b"CSIM", b"\x00" * 60,
    encode_command(1, (1.0, 2.0), 0, 0, 0),                      # two values, one input
    encode_command(1, (1.0,), 0, 0, 12345),                      # wrong schema
    codec.encode(codec.SAMPLE, 1, (1.0,)),                       # a sample, not a command
])
def test_garbage_commands_are_counted_and_refused(data):
    b, clock, samples, info = make()
    b.on_command(data)
    b.tick(0)
    assert b.counts["garbage"] == 1 and b.counts["commands"] == 0
    assert last(samples) == (0.5, 0, SAFE)


def test_run_loop_ticks_at_its_rate_on_its_clock():
    import threading
    b, clock, samples, info = make()
    b.run(threading.Event(), duration=0.1)
    assert len(samples) == 50
    assert codec.decode(samples[-1]).t_ns == 100_000_000
