"""The proxy's command-to-sample loop delay (``loop_delay``) from the protocol's
sequence numbers and its own clock, against the emulated device's configured latency.

A bridge (emulated device, a unit gain) and a HardwareProxy share a fake clock and an
in-memory link: each tick the proxy steps (sends its command, reads the samples), then
the bridge ticks (takes the command, reads the device, publishes a sample) -- or the
other way round, which makes the device pick each command up one tick late.
"""

import pytest

from cosim.device.bridge import make_bridge
from cosim.device.clock import FakeClock
from cosim.device.link import MemoryLink
from cosim.device.proxy import HardwareProxy

from test_delay_estimation import device_file

H_NS = 1_000_000


def loop(tmp_path, latency, n=200, bridge_first=False, rate=1000):
    clock = FakeClock(10**12)
    bridge = make_bridge(device_file(tmp_path / "dev.yaml", latency), clock=clock,
                         log=lambda text: None)
    bridge.info.rate = rate
    link = MemoryLink(bridge.info, clock)
    bridge.publish = link.deliver
    bridge.open()
    bridge.tick()
    proxy = HardwareProxy("g", link, stale_after=1.0, clock=clock)
    proxy.enter_initialization_mode()
    proxy.exit_initialization_mode()
    vr = {v.name: v.vr for v in proxy.description.variables}
    out = []
    try:
        for k in range(n):
            if bridge_first:
                bridge.tick()
            proxy.set_real([vr["u"]], [float(k)])
            proxy.do_step(k * 1e-3, 1e-3)
            for data in link.sent:
                bridge.on_command(data)
            link.sent.clear()
            if not bridge_first:
                bridge.tick()
            out.append(proxy.get_real([vr["loop_delay"], vr["y"], vr["late_commands"]]))
            clock.advance(1e-3)
    finally:
        bridge.close()
    return out


@pytest.mark.parametrize("latency", [0.010, 0.020, 0.040])
def test_loop_delay_is_the_emulated_latency(tmp_path, latency):
    out = loop(tmp_path, latency)
    lags = round(latency * 1e3)
    steady = out[lags + 2:]
    assert [d for d, _, _ in steady] == pytest.approx([latency] * len(steady), abs=1e-12)
    # what it measures is what the loop sees: the value sent k steps ago comes back now
    # (the proxy reads the sample published at the end of the previous tick)
    assert all(y == k - lags - 1 for k, (_, y, _) in enumerate(out) if k > lags + 1)
    late = [n for _, _, n in out]
    assert late[-1] == late[lags + 2]               # a steady latency is not "late"


@pytest.mark.parametrize("latency", [0.0, 0.020])
def test_a_device_picking_commands_up_one_tick_late_adds_that_tick(tmp_path, latency):
    out = loop(tmp_path, latency, bridge_first=True)
    assert out[-1][0] == pytest.approx(latency + 1e-3, abs=1e-12)


def test_before_the_first_ack_the_loop_delay_is_zero(tmp_path):
    out = loop(tmp_path, 0.020, n=15)
    assert all(d == 0.0 for d, _, _ in out)


def test_live_loop_delay_over_zenoh_is_at_least_the_latency(tmp_path):
    """The same over the bus, in real time: cosim starts the bridge (a unit gain behind
    20 ms) and the proxy records loop_delay.  One host, one monotonic clock: a command
    cannot be acknowledged before its latency; above it come the bridge's pick-up
    (up to a 2 ms tick), transport and scheduling (generous bound: a shared machine)."""
    import yaml

    from cosim.observers import read_recording
    from cosim.scenario import run_scenario
    dev = device_file(tmp_path / "dev.yaml", 0.020)
    spec = yaml.safe_load(dev.read_text())
    spec.update(rate=500, watchdog=0.5)
    dev.write_text(yaml.safe_dump(spec))
    (tmp_path / "s.yaml").write_text(f"""\
stop: 2.0
base_step: 0.002
real_time: true
components:
  ref: {{type: sine, parameters: {{amplitude: 1.0, period: 0.5}}}}
  rig:
    proxy: {{device: g, bridge: {dev}, stale_after: 0.5, safe: {{u: 0.0}}}}
connections:
  - ref.y -> rig.u
record:
  variables: [ref.y, rig.y, rig.loop_delay, rig.late_commands]
""")
    s = run_scenario(tmp_path / "s.yaml", tmp_path / "out", plot=False)
    assert s["exit_code"] == 0, s.get("error")
    df = read_recording(tmp_path / "out")
    d = df["rig.loop_delay"][df.time > 0.5]
    assert d.min() >= 0.020
    assert d.median() < 0.020 + 0.015, d.describe()
