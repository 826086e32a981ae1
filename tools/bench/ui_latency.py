"""Update latency of the live page: from a value published to it being drawn, in the browser.

A real-time run at ``--rate`` Hz (default 20) publishes ``--signals`` outputs (default 6)
of one component through :class:`cosim.bus.telemetry.TelemetryPublisher` (decimation 1)
on a loopback Zenoh session; one of them, ``src.stamp``, is the wall clock (s since
the epoch) when the step computed it. ``cosim ui RUN --connect EP --probe src.stamp``
(its own process, as an operator runs it) subscribes, and headless chromium opens
the page. The page's probe records, at the
animation frame after each new row reached the browser's data source, ``Date.now()``
minus that stamp (same machine clock): the latency in ms, for every row. Prints JSON: median, p90,
max, the number of rows measured, the rate, and the load average.

    python tools/bench/ui_latency.py [--seconds 20] [--rate 20] [--signals 6]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))

from cosim.component import NativeComponent, Real  # noqa: E402


def stamp_component(n_signals: int):
    """A component class with ``stamp`` (wall clock, s) and ``n_signals - 1`` sines."""
    names = [f"s{i}" for i in range(1, n_signals)]

    class WallStamp(NativeComponent):
        type_name = "wall_stamp"
        variables = [Real("stamp", "output", 0.0, "s", "wall clock when stepped")] + [
            Real(n, "output", 0.0, "1", "a sine") for n in names]

        def step(self, t, dt):
            for i, n in enumerate(names, 1):
                setattr(self, n, math.sin(2 * math.pi * (t + dt) / (1.0 + i)))
            self.stamp = time.time()
    return WallStamp


def measure(seconds: float = 20.0, rate: float = 20.0, n_signals: int = 6,
            browser=None) -> dict:
    """Run it; the latencies (ms) as measured in the browser, and their statistics.
    ``browser``: a playwright browser to use (default: one launched here)."""
    import subprocess

    from playwright.sync_api import sync_playwright

    from browser import doc_value, launch
    from cosim.bus.session import free_port, loopback_endpoint, open_session
    from cosim.bus.telemetry import TelemetryPublisher
    from cosim.master.clock import WallClock
    from cosim.master.execution import Execution
    from cosim.master.system import System

    endpoint = loopback_endpoint()
    run = f"uilat{os.getpid()}"
    session = open_session(listen=[endpoint])
    cls = stamp_component(n_signals)
    system = System()
    system.add("src", cls("src"))
    signals = [f"src.{v.name}" for v in cls.variables]
    port = free_port()
    cmd = [sys.executable, "-m", "cosim.cli", "ui", run, "--connect", endpoint,
           "--listen", f"127.0.0.1:{port}", "--probe", "src.stamp"]
    for s in signals:
        cmd += ["--signal", s]
    ui = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    result: dict = {}
    try:
        line = ""
        while "cosim ui: run" not in line:
            line = ui.stderr.readline()
            if not line:
                raise RuntimeError(f"cosim ui ended: {ui.wait()}")
        url = line.split(" on ", 1)[1].strip()
        with contextlib.ExitStack() as stack:
            b = browser or launch(stack.enter_context(sync_playwright()))
            if browser is None:
                stack.callback(b.close)
            tab = b.new_page()
            stack.callback(tab.close)
            tab.goto(url, timeout=60000)
            tab.wait_for_function("window.Bokeh !== undefined && Bokeh.documents.length"
                                  " > 0 && Bokeh.documents[0].get_model_by_name("
                                  "'telemetry') !== null", timeout=60000)
            ex = Execution(system, base_step=1.0 / rate, stop=seconds, clock=WallClock())
            ex.run_id = run
            ex.add_observer(TelemetryPublisher(run, decimation=1, session=session))
            worker = threading.Thread(target=ex.run)
            worker.start()
            worker.join(seconds + 60)
            time.sleep(1.0)
            lat = tab.evaluate("window.cosim_latency || []")
            result["rows_on_page"] = len(doc_value(tab, "telemetry", "data")["time"])
    finally:
        ui.terminate()
        ui.wait(20)
        session.close()
    lat = sorted(lat)
    q = (lambda f: lat[min(len(lat) - 1, int(f * len(lat)))] if lat else None)
    result.update({"rate_hz": rate, "signals": n_signals, "seconds": seconds,
                   "rows_measured": len(lat), "rows_published": int(round(seconds * rate)),
                   "median_ms": q(0.5), "p90_ms": q(0.9), "max_ms": lat[-1] if lat else None,
                   "latencies_ms": lat, "loadavg": os.getloadavg()})
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--rate", type=float, default=20.0)
    ap.add_argument("--signals", type=int, default=6)
    a = ap.parse_args()
    r = measure(a.seconds, a.rate, a.signals)
    r.pop("latencies_ms")
    print(json.dumps(r, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
