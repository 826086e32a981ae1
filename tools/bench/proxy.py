"""Proxy round trip next to raw Zenoh ping-pong, measured side by side in one run.

    python tools/bench/proxy.py                  # 5 s of each, interleaved
    python tools/bench/proxy.py --seconds 20 --json-out bench_proxy.json

*Proxy round trip*: ``HardwareProxy.do_step`` sends a COMMAND, a device bridge in
another process applies it (an echo driver, ticked as the command arrives so the
bridge's own period is not counted) and its SAMPLE acknowledging that command
arrives back here. *Raw*: a pong process echoes a payload of the same size from
its Zenoh callback. Both wait on a Python event set from a Zenoh callback, both
over a loopback TCP client session, and are measured in alternating blocks so
machine load hits both alike. ``measure(seconds)`` returns the dict that
``main`` prints (``tools/bench/realtime.py`` includes it).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)

RUN = "bench"


def _echo_device(endpoint: str) -> None:
    """The device process: a bridge whose driver echoes u to y, ticked on every command."""
    from cosim.bus.session import open_session
    from cosim.device.bridge import BridgePort, DeviceBridge
    from cosim.device.protocol import DeviceInfo, Signal

    class Echo:
        u = 0.0

        def read(self, now):
            return (self.u,)

        def write(self, values, now):
            self.u = values[0]

        safe = write

        def close(self):
            pass

    info = DeviceInfo("echo", [Signal("u", "V")], [Signal("y", "V")], 1000.0, 10.0)
    session = open_session(listen=[endpoint])
    port = BridgePort(session, RUN, info)
    bridge = DeviceBridge(info, Echo(), port.publish, log=lambda text: None)
    bridge.open()
    lock = threading.Lock()
    stop = threading.Event()

    def until_commanded():             # a sample now and then until commands come
        while not stop.wait(0.05) and bridge.counts["commands"] == 0:
            with lock:
                bridge.tick()
    threading.Thread(target=until_commanded, daemon=True).start()

    def on_command(data):
        with lock:
            bridge.on_command(data)
            bridge.tick()
    from cosim.bus import keys
    session.declare_subscriber(keys.device_key(RUN, "echo", "command"),
                               lambda s: on_command(s.payload.to_bytes()))
    print("ready", flush=True)
    sys.stdin.read()
    stop.set()
    port.close()
    session.close()


def _spawn(args: list[str]) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         text=True)
    if p.stdout.readline().strip() != "ready":
        raise RuntimeError(f"{args} did not start")
    return p


def _timed(once, n: int, out: list) -> int:
    """``n`` round trips of ``once() -> bool`` into ``out`` (ns); returns how many failed
    (no answer within 2 s: a message lost or a stall), which are not in ``out``."""
    clock, lost = time.perf_counter_ns, 0
    for _ in range(n):
        t0 = clock()
        if once():
            out.append(clock() - t0)
        else:
            lost += 1
    return lost


def measure(seconds: float = 5.0, blocks: int = 10) -> dict:
    """Median/p99 (us) of the proxy round trip and of raw ping-pong, ~``seconds`` each."""
    import zenoh
    from bus import _stats
    from cosim.bus.session import loopback_endpoint, open_session
    from cosim.device.link import ZenohLink
    from cosim.device.proxy import HardwareProxy
    from cosim.safety import Supervisor

    ep_dev, ep_pong = loopback_endpoint(), loopback_endpoint()
    dev = _spawn([__file__, "--device", ep_dev])
    pong = _spawn([os.path.join(HERE, "bus.py"), "--pong", ep_pong])
    sessions = []
    try:
        s_dev = open_session(mode="client", connect=[ep_dev], listen=[], connect_timeout=10)
        s_pong = open_session(mode="client", connect=[ep_pong], listen=[], connect_timeout=10)
        sessions += [s_dev, s_pong]
        link = ZenohLink(s_dev, RUN, "echo", connect_timeout=10)
        proxy = HardwareProxy("echo", link, stale_after=10.0)
        proxy.attach_supervisor(Supervisor(), "echo")
        acked = threading.Event()
        want = [0]

        def on_sample(sample):             # on the link's own subscriber thread
            if sample.ack >= want[0]:
                acked.set()
        link.samples.notify = on_sample
        proxy.enter_initialization_mode()
        proxy.exit_initialization_mode()
        step = [0]

        def proxy_once():
            acked.clear()
            want[0] = proxy._seq + 1
            proxy.set_real([0], [float(step[0])])
            proxy.do_step(step[0] * 1e-3, 1e-3)
            step[0] += 1
            return acked.wait(2.0)

        got = threading.Event()
        s_pong.declare_subscriber("bench/pong", lambda s: got.set())
        pub = s_pong.declare_publisher("bench/ping", express=True,
                                       congestion_control=zenoh.CongestionControl.BLOCK)
        payload = bytes(44 + 8)                      # one COMMAND with one value

        def raw_once():
            got.clear()
            pub.put(payload)
            return got.wait(2.0)

        time.sleep(0.3)
        for once in (proxy_once, raw_once):          # warm up
            _timed(once, 300, [])
        t0 = time.perf_counter()
        n = 200
        _timed(proxy_once, n, [])
        per = (time.perf_counter() - t0) / n
        per_block = max(50, int(seconds / blocks / per))
        rt, raw, lost = [], [], [0, 0]
        for _ in range(blocks):
            lost[0] += _timed(proxy_once, per_block, rt)
            lost[1] += _timed(raw_once, per_block, raw)
        proxy.terminate()
        proxy.free()
    finally:
        for s in sessions:
            s.close()
        for p in (dev, pong):
            p.stdin.close()
            p.wait(10)
    a, b = _stats(rt), _stats(raw)
    a["lost"], b["lost"] = lost
    return {"proxy_round_trip": a, "raw_zenoh_ping_pong": b,
            "proxy_over_raw_median": round(a["median_us"] / b["median_us"], 2),
            "proxy_over_raw_p99": round(a["p99_us"] / b["p99_us"], 2),
            "payload_bytes": len(payload), "load_avg_1min": round(os.getloadavg()[0], 2),
            "cpus": sorted(os.sched_getaffinity(0))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="of each measurement (default 5)")
    ap.add_argument("--json-out", help="also write the JSON here")
    ap.add_argument("--device", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.device:
        _echo_device(a.device)
        return 0
    from bus import emit
    emit(measure(a.seconds), a.json_out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
