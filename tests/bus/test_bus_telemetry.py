"""Live telemetry: a run publishes decimated outputs, ``cosim monitor`` records them."""

import csv
import subprocess
import sys
import time

from cosim import registry
from cosim.bus import TelemetryPublisher
from cosim.bus.session import loopback_endpoint, open_session
from cosim.master import Execution, System
from cosim.observers import MemoryRecorder

from bus_helpers import ROOT


def _execution(stop=1.0):
    s = System()
    s.add("src", registry.create("sine", "src", {"amplitude": 2.0, "period": 0.5}))
    s.add("g", registry.create("gain", "g", {"k": 3.0}))
    s.connect("src.y", "g.u")
    return Execution(s, "gauss-seidel", base_step=0.001, stop=stop)


def test_monitor_records_what_the_run_publishes(tmp_path):
    ep = loopback_endpoint()
    session = open_session(listen=[ep])
    out = tmp_path / "live.csv"
    mon = subprocess.Popen([sys.executable, "-m", "cosim.cli", "monitor", "tele1", "--connect", ep,
                            "--csv", str(out), "--count", "42", "--timeout", "30", "-q"],
                           cwd=ROOT, stderr=subprocess.PIPE, text=True)
    try:
        assert "listening on cosim/v1/tele1/telemetry/*" in mon.stderr.readline()
        time.sleep(0.5)   # the monitor's subscription reaches this session
        ex = _execution()
        rec = MemoryRecorder(["g.y"])
        ex.add_observer(rec)
        ex.add_observer(TelemetryPublisher("tele1", ["src.y", "g.y"], decimation=50,
                                           session=session))
        other = _execution()   # a second run on the same bus, not monitored
        other.add_observer(TelemetryPublisher("tele2", decimation=1, session=session))
        assert other.run().status == "completed"
        assert ex.run().status == "completed"
        assert mon.wait(30) == 0   # 2 components x (1 s / 50 ms + the initial one)
    finally:
        if mon.poll() is None:
            mon.kill()
        session.close()
    rows = list(csv.DictReader(out.open()))
    assert {r["run"] for r in rows} == {"tele1"}
    assert {(r["component"], r["variable"]) for r in rows} == {("src", "y"), ("g", "y")}
    g = [(float(r["time"]), float(r["value"])) for r in rows if r["component"] == "g"]
    assert len(g) == 21
    df = rec.frame().set_index("time")
    for t, v in g:
        assert df.loc[t, "g.y"] == v
