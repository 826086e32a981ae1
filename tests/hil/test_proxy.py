"""HardwareProxy with a fake clock and an in-memory link: staleness, counters, faults,
safe state."""

import json
import math

import pytest

from cosim.component import NativeComponent, Real
from cosim.device.clock import FakeClock
from cosim.device.link import MemoryLink
from cosim.device.protocol import ESTOP, SAFE, WATCHDOG, Signal
from cosim.device.proxy import HardwareProxy
from cosim.errors import UserError
from cosim.master import Execution, System
from cosim.observers import Recorder, read_recording
from cosim.safety import SafetyStop, Supervisor

from hil_helpers import commands, sample, winch_info


def make(stale_after=0.05, **kw):
    clock = FakeClock(10**12)
    info = winch_info()
    link = MemoryLink(info, clock)
    link.deliver(sample(info, 1, (4.0, 0.0)))
    proxy = HardwareProxy("rig", link, stale_after=stale_after, clock=clock, **kw)
    sup = Supervisor()
    proxy.attach_supervisor(sup, "rig")
    proxy.enter_initialization_mode()
    proxy.exit_initialization_mode()
    return proxy, link, clock, info, sup


def outputs(proxy):
    return dict(zip(["f", "speed", "sample_age", "sample_gaps", "sample_duplicates",
                     "late_commands", "device_flags", "command_gap"],
                    proxy.get_real(range(1, 9))))


def test_variables_are_the_devices_plus_diagnostics():
    proxy, *_ = make()
    md = proxy.description
    assert [v.name for v in md.inputs] == ["u"]
    assert [(v.name, v.unit) for v in md.outputs][:2] == [("f", "N"), ("speed", "rpm")]
    assert [v.name for v in md.outputs][2:] == ["sample_age", "sample_gaps",
                                                 "sample_duplicates", "late_commands",
                                                 "device_flags", "command_gap",
                                                 "loop_delay"]
    assert md.variable("f").max == 50.0


def test_stale_exactly_after_stale_after():
    proxy, link, clock, info, sup = make(stale_after=0.05)
    clock.advance(0.050)                      # age 50 ms: not yet stale (age > stale_after)
    proxy.do_step(0.0, 0.002)
    assert outputs(proxy)["sample_age"] == pytest.approx(0.050)
    assert sup.faults == []
    clock.advance(0.000001)
    with pytest.raises(SafetyStop) as e:
        proxy.do_step(0.002, 0.002)
    assert (e.value.fault.kind, e.value.status, e.value.exit_code) == ("stale", "lost", 4)
    assert "50.0 ms old" in e.value.fault.message


def test_command_every_step_carries_inputs_time_and_seq():
    proxy, link, clock, info, sup = make()
    proxy.set_real([0], [2.5])
    proxy.do_step(0.0, 0.002)
    assert outputs(proxy)["command_gap"] == 0.0
    proxy.set_real([0], [3.5])
    clock.advance(0.0025)
    link.deliver(sample(info, 2, (4.0, 0.0), ack=1))
    proxy.do_step(0.002, 0.002)
    assert outputs(proxy)["command_gap"] == pytest.approx(0.0025)
    c = commands(link.sent)
    assert [(m.seq, m.t_ns, m.dt_ns, m.values, m.flags) for m in c] == [
        (1, 0, 2_000_000, (2.5,), 0), (2, 2_000_000, 2_000_000, (3.5,), 0)]
    assert c[0].schema == info.input_schema


def test_gaps_duplicates_and_late_commands_are_counted():
    proxy, link, clock, info, sup = make()
    proxy.do_step(0.0, 0.002)                              # command 1
    link.deliver(sample(info, 2, (4.1, 0.0), ack=1))
    link.deliver(sample(info, 5, (4.2, 0.0), ack=1))       # 3, 4 lost
    link.deliver(sample(info, 5, (9.9, 0.0), ack=1))       # duplicate
    link.deliver(sample(info, 4, (9.9, 0.0), ack=1))       # out of order
    proxy.do_step(0.002, 0.002)                            # command 2; 1 acknowledged
    o = outputs(proxy)
    assert (o["f"], o["sample_gaps"], o["sample_duplicates"], o["late_commands"]) == (4.2, 2, 2, 0)
    proxy.do_step(0.004, 0.002)                            # command 3; 2 not acknowledged
    proxy.do_step(0.006, 0.002)                            # command 4; 3 not acknowledged
    assert outputs(proxy)["late_commands"] == 2
    link.deliver(sample(info, 6, (4.3, 0.0), ack=4))
    proxy.do_step(0.008, 0.002)
    assert outputs(proxy)["late_commands"] == 2
    link.deliver(b"garbage")
    assert link.samples.snapshot().garbage == 1


def test_linear_extrapolates_from_the_last_two_samples():
    proxy, link, clock, info, sup = make(sample="linear")
    link.deliver(sample(info, 2, (5.0, 10.0), t_ns=2_000_000 + 10_000_000))  # +1 N / 10 ms
    clock.advance(0.004)
    proxy.do_step(0.0, 0.002)
    o = outputs(proxy)
    assert o["f"] == pytest.approx(5.4) and o["speed"] == pytest.approx(14.0)


def test_hold_keeps_the_latest_sample():
    proxy, link, clock, info, sup = make()
    link.deliver(sample(info, 2, (5.0, 10.0)))
    clock.advance(0.004)
    proxy.do_step(0.0, 0.002)
    assert outputs(proxy)["f"] == 5.0


@pytest.mark.parametrize("values,kind,text", [
    ((math.nan, 0.0), "nan", "non-finite f"),
    ((51.0, 0.0), "range", "f = 51 outside [0.0, 50.0]"),
])
def test_nan_and_out_of_range_samples_stop_the_run(values, kind, text):
    proxy, link, clock, info, sup = make()
    link.deliver(sample(info, 2, values))
    with pytest.raises(SafetyStop) as e:
        proxy.do_step(0.0, 0.002)
    assert (e.value.fault.kind, e.value.exit_code) == (kind, 5)
    assert text in e.value.fault.message


def test_device_watchdog_and_estop_flags_are_faults():
    proxy, link, clock, info, sup = make()
    link.deliver(sample(info, 2, (4.0, 0.0), flags=SAFE | WATCHDOG))
    with pytest.raises(SafetyStop) as e:
        proxy.do_step(0.0, 0.002)
    assert e.value.fault.kind == "device" and "watchdog" in e.value.fault.message
    proxy2, link2, *_ = make()
    link2.deliver(sample(link2.info, 2, (4.0, 0.0), flags=SAFE | ESTOP))
    with pytest.raises(SafetyStop) as e:
        proxy2.do_step(0.0, 0.002)
    assert e.value.fault.kind == "estop"


def test_estop_listener_trips_the_supervisor():
    proxy, link, clock, info, sup = make()
    link.on_estop("e-stop on cosim/v1/r/estop from op@host")     # a Zenoh thread in real life
    assert sup.pending
    with pytest.raises(SafetyStop) as e:
        sup.check()
    assert (e.value.fault.source, e.value.fault.kind, e.value.exit_code) == ("rig", "estop", 5)


def test_degraded_goes_safe_once_and_keeps_commanding_safe_values():
    proxy, link, clock, info, sup = make(on_fault="degraded", safe={"u": -1.0})
    assert sup.policy_for("rig") == "degraded"
    proxy.set_real([0], [7.0])
    clock.advance(0.1)
    proxy.do_step(0.0, 0.002)                 # stale: degraded -> enter_safe_state
    proxy.do_step(0.002, 0.002)               # still stale: not reported again
    assert [f.kind for f in sup.faults] == ["stale"]
    c = commands(link.sent)
    assert (c[0].values, c[0].flags) == ((7.0,), 0)
    assert all((m.values, m.flags) == ((-1.0,), SAFE) for m in c[1:])
    assert len(c) == 3                        # step 1, the safe state's own, step 2


def test_bad_declarations_are_user_errors():
    clock = FakeClock()
    info = winch_info(outputs=[Signal("sample_age", "s")])
    with pytest.raises(UserError, match="reserved by the proxy: sample_age"):
        HardwareProxy("rig", MemoryLink(info, clock), clock=clock)
    with pytest.raises(UserError, match="safe: v not an input"):
        HardwareProxy("rig", MemoryLink(winch_info(), clock), safe={"v": 0}, clock=clock)
    with pytest.raises(UserError, match="sample"):
        HardwareProxy("rig", MemoryLink(winch_info(), clock), sample="cubic", clock=clock)


class Source(NativeComponent):
    type_name = "test_volts"
    variables = [Real("y", "output", 1.5, "V")]

    def step(self, t, dt):
        pass


class Device:
    """Plays the device in an execution: a sample per macro step until ``silent_after`` s."""

    def __init__(self, link, clock, silent_after):
        self.link, self.clock, self.silent_after, self.seq = link, clock, silent_after, 1

    def start(self, ex):
        pass

    def observe(self, t_ns):
        self.clock.advance(0.002)
        if t_ns / 1e9 < self.silent_after:
            self.seq += 1
            self.link.deliver(sample(self.link.info, self.seq, (4.0, 0.0), ack=self.seq - 1))

    def stop(self, result):
        pass


def silent_run(tmp_path, stop, **proxy_options):
    """A 1.5 V source -> the proxy (stale_after 10 ms) of a device that goes silent
    after 0.1 s; 2 ms steps, recorded in ``tmp_path``. Returns (RunResult, link)."""
    clock = FakeClock()
    info = winch_info()
    link = MemoryLink(info, clock)
    link.deliver(sample(info, 1, (4.0, 0.0)))
    s = System()
    s.add("src", Source("src"))
    s.add("rig", HardwareProxy("rig", link, stale_after=0.01, clock=clock, **proxy_options))
    s.connect("src.y", "rig.u")
    ex = Execution(s, base_step=0.002, stop=stop)
    ex.add_observer(Device(link, clock, silent_after=0.1))
    ex.add_observer(Recorder(tmp_path))
    return ex.run(), link


def test_silent_device_stops_the_run_lost_within_stale_after_plus_one_step(tmp_path):
    r, link = silent_run(tmp_path, stop=1.0)
    assert (r.status, r.exit_code) == ("lost", 4)
    # the device clock runs 2 ms ahead of t (the observer advances it after each
    # step); the last sample arrives at clock 0.100 s; the step at t = 0.108 (clock
    # 0.110) sees it 10 ms old, not stale; the one at t = 0.110 (clock 0.112) sees
    # 12 ms > 10 ms: stale, stopped in that step = stale_after + one step after the
    # last sample
    assert r.faults[0]["kind"] == "stale" and r.faults[0]["t"] == pytest.approx(0.110)
    df = read_recording(tmp_path)
    assert df["time"].iloc[-1] == pytest.approx(0.110)
    assert df["rig.sample_age"].iloc[-1] == pytest.approx(0.010)
    c = commands(link.sent)
    assert c[-1].flags == SAFE and c[-1].values == (0.0,)       # the safe state went out
    assert all(m.values == (1.5,) for m in c[:-1])
    assert json.loads((tmp_path / "faults.jsonl").read_text())["kind"] == "stale"


def test_degraded_device_goes_safe_and_the_run_completes(tmp_path):
    r, link = silent_run(tmp_path, stop=0.2, on_fault="degraded")
    assert (r.status, r.exit_code) == ("completed", 0)
    assert [(f["kind"], f["action"], f["t"]) for f in r.faults] == [("stale", "degraded",
                                                                     pytest.approx(0.110))]
    c = commands(link.sent)
    n_ok = sum(1 for m in c if m.flags == 0)
    assert n_ok == 56 and all(m.values == (1.5,) for m in c[:n_ok])   # t = 0 .. 0.110
    assert all(m.flags == SAFE and m.values == (0.0,) for m in c[n_ok:])
    df = read_recording(tmp_path)
    assert df["time"].iloc[-1] == pytest.approx(0.2)
