"""The emulated and udp drivers, and the bridge file's located errors."""

import socket
import statistics
import threading

import pytest

from cosim.bus import codec
from cosim.device.bridge import make_bridge
from cosim.device.protocol import COMMAND, SAFE, encode_command, encode_sample, values_schema
from cosim.errors import UserError

from hil_helpers import ROOT, wait_for

GAIN = """\
device: g
rate: 1000
watchdog: 0.05
safe: {{u: 0.0}}
driver: emulated
options:
  step: 0.001
  components:
    g: {{type: gain, parameters: {{k: 2.0}}}}
  inputs: {{u: g.u}}
  outputs: {{y: g.y}}
{extra}
"""


def bridge(tmp_path, text):
    p = tmp_path / "dev.yaml"
    p.write_text(text)
    return make_bridge(p, log=lambda text: None)


def test_emulated_applies_commands_after_their_latency(tmp_path):
    d = bridge(tmp_path, GAIN.format(extra="  latency: 0.010")).driver
    d.safe([0.0], 0)
    d.write([1.0], 1_000_000)
    assert d.read(5_000_000) == [0.0]
    assert d.read(10_000_000) == [0.0]              # due at 11 ms
    assert d.read(12_000_000) == [2.0]
    d.write([3.0], 12_000_000)
    d.safe([0.0], 13_000_000)                       # safe is at once and drops the queue
    assert d.read(30_000_000) == [0.0]


def test_emulated_noise_and_drop_are_what_was_asked(tmp_path):
    d = bridge(tmp_path, GAIN.format(extra="  noise: {y: 0.5}\n  drop: 0.2\n  seed: 3")).driver
    d.safe([1.0], 0)
    got = [d.read(i * 1_000_000) for i in range(1, 4001)]
    kept = [x[0] for x in got if x is not None]
    assert abs(len(kept) / 4000 - 0.8) < 0.03
    assert statistics.fmean(kept) == pytest.approx(2.0, abs=0.05)
    assert statistics.stdev(kept) == pytest.approx(0.5, rel=0.06)


def test_emulated_runs_an_internal_system_on_the_clock(tmp_path):
    text = GAIN.format(extra="").replace(
        "    g: {type: gain, parameters: {k: 2.0}}",
        "    g: {type: gain, parameters: {k: 2.0}}\n"
        "    r: {type: step, parameters: {step_time: 0.5}}"
    ).replace("  outputs: {y: g.y}", "  outputs: {y: g.y, r: r.y}")
    d = bridge(tmp_path, text).driver
    d.safe([0.0], 5_000_000_000)                    # the device's time starts here
    assert d.read(5_499_000_000)[1] == 0.0
    assert d.read(5_501_000_000)[1] == 1.0


@pytest.mark.parametrize("old,new,where,text", [
    ("  inputs: {u: g.u}", "  inputs: {u: g.y}", "options.inputs.u", "expected an input"),
    ("  outputs: {y: g.y}", "  outputs: {y: g.nope}", "options.outputs.y", "no variable 'nope'"),
    ("  outputs: {y: g.y}", "  outputs: {y: g.y}\n  noise: {z: 1.0}", "options.noise.z",
     "not an output"),
    ("  outputs: {y: g.y}", "  outputs: {y: g.y}\n  latency: -1", "options.latency",
     "greater than or equal to 0"),
    ("  outputs: {y: g.y}", "  outputs: {y: g.y}\n  colour: red", "options.colour",
     "unknown key"),
    ("rate: 1000", "rate: -5", "rate", "greater than 0"),
    ("rate: 1000", "rate: .nan", "rate", "finite"),
    ("safe: {u: 0.0}", "safe: {v: 0.0}", "safe.v", "not an input"),
    ("driver: emulated", "driver: emulatd", "driver", "did you mean emulated"),
    ("watchdog: 0.05", "watchdog: 0.001", "watchdog", "two periods"),
])
def test_bridge_file_errors_are_located(tmp_path, old, new, where, text):
    with pytest.raises(UserError) as e:
        bridge(tmp_path, GAIN.format(extra="").replace(old, new))
    assert "dev.yaml:" in e.value.where and e.value.where.endswith(where), e.value
    assert text in e.value.message, e.value


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Peer(threading.Thread):
    """A UDP device written here: answers each COMMAND with a SAMPLE y = 3 u, and sends
    garbage in between."""

    def __init__(self, port, bridge_port):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.05)
        self.to = ("127.0.0.1", bridge_port)
        self.stop = threading.Event()
        self.commands = []
        self.seq = 0
        self.replied = 0

    def run(self):
        schema = values_schema(["y"])
        while not self.stop.is_set():
            try:
                data, _ = self.sock.recvfrom(1000)
            except socket.timeout:
                continue
            m = codec.decode(data)
            assert m.kind == COMMAND
            self.commands.append((m.seq, m.values, m.flags))
            for junk in (b"\xff" * 7, b"CSIM" + b"\x01" * 50,
                         encode_sample(99, (1.0, 2.0), 0, 0, schema),       # two values
                         encode_sample(99, (1.0,), 0, 0, 42)):               # wrong schema
                self.sock.sendto(junk, self.to)
            self.seq += 1
            self.sock.sendto(encode_sample(self.seq, (3 * m.values[0],), 0, m.seq,
                                           0 if self.seq % 2 else schema), self.to)
            self.replied += 1          # after sendto: on loopback it is queued at the bridge


def test_udp_driver_against_a_peer_with_garbage(tmp_path):
    dev_port, bridge_port = free_udp_port(), free_udp_port()
    text = f"""\
device: plc
rate: 500
watchdog: 0.1
safe: {{u: 0.0}}
driver: udp
options:
  listen: 127.0.0.1:{bridge_port}
  peer: 127.0.0.1:{dev_port}
  inputs: [{{name: u, unit: V, min: -10, max: 10}}]
  outputs: [{{name: y, unit: N}}]
"""
    peer = Peer(dev_port, bridge_port)
    peer.start()
    b = bridge(tmp_path, text)
    samples = []
    b.publish = samples.append
    try:
        b.open()                                          # the safe command goes out
        for k in range(1, 21):
            assert wait_for(lambda: peer.replied >= k)   # to the previous command
            b.on_command(encode_command(k, (0.1 * k,), k * 2_000_000, 2_000_000,
                                        b.info.input_schema))
            b.tick()                     # reads the previous reply, sends command k
        assert wait_for(lambda: peer.replied >= 21)
        b.tick()
    finally:
        b.close()                        # the safe command goes out, then the socket closes
        wait_for(lambda: len(peer.commands) >= 22, timeout=2.0)
        peer.stop.set()
        peer.join(2)
    ys = [codec.decode(s).values[0] for s in samples]
    assert ys[-1] == pytest.approx(3 * 2.0)               # y = 3 u of the last command
    st = b.driver.stats()
    assert st["udp_received"] == 21          # replies to the opening safe command and 20 more
    assert st["udp_garbage"] == 4 * 21       # every junk datagram counted, none used
    assert peer.commands[0][2] == SAFE and peer.commands[-1][2] == SAFE
    assert [c[1][0] for c in peer.commands[1:-1]] == pytest.approx([0.1 * k for k in range(1, 21)])


def test_emulated_rig_from_fmus_matches_the_native_one(tmp_path):
    """The case 1 rig with the winch and vessel as C FMUs against the native models,
    driven by the same commands on the same (fake) times."""
    from cosim.fmi.build import build_all
    build_all(regenerate=False)
    native = (ROOT / "devices" / "case1_rig.yaml").read_text()
    fmus = ROOT / "fmus" / "build"
    text = native.replace("type: motor_winch", f"fmu: {fmus / 'motor_winch.fmu'}").replace(
        "type: heave_vessel", f"fmu: {fmus / 'heave_vessel.fmu'}")
    assert text.count(".fmu") == 2
    (tmp_path / "native").mkdir()
    (tmp_path / "fmu").mkdir()
    a, b = bridge(tmp_path / "native", native).driver, bridge(tmp_path / "fmu", text).driver
    out = []
    for d in (a, b):
        d.safe([0.0, 0.5], 0)
        rows = []
        for k in range(1, 301):                              # 0.3 s at 1 kHz, u steps to 2 V
            d.write([2.0 if k > 50 else 0.0, 0.5 + 0.01 * (k > 150)], k * 1_000_000)
            rows.append(d.read(k * 1_000_000))
        out.append(rows)
    f_native, f_fmu = ([r[1] for r in rows] for rows in out)   # T, the true tension
    assert max(f_native) > 4.5                                # the winch pulled
    assert max(abs(x - y) for x, y in zip(f_native, f_fmu)) < 1e-3 * max(f_native)
