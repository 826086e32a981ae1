"""The page's data without a browser: rows merged from telemetry messages, the run state,
and a run on the bus that publishes its faults and end and obeys its e-stop."""

import math
import threading

import pytest

from cosim.bus.estop import EstopListener, send_estop
from cosim.bus.session import loopback_endpoint, open_session
from cosim.bus.telemetry import TelemetryPublisher
from cosim.master.clock import WallClock
from cosim.master.execution import Execution
from cosim.master.system import System
from cosim.registry import create
from cosim.ui.feed import TelemetryFeed
from cosim.ui.layout import Panel, add_errors, panels_from, status_html
from ui_helpers import wait_for


class FakeWall:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def test_rows_merge_per_observation_and_each_reader_has_its_cursor():
    wall = FakeWall()
    feed = TelemetryFeed(None, "r", wall=wall)
    feed.add("a", 1, 0, ["x"], [1.0])
    assert feed.since(0, [])[0] == 0                  # the first row waits for a newer one
    feed.add("b", 1, 0, ["y"], [10.0])
    feed.add("a", 2, 10_000_000, ["x"], [2.0])        # row 1 complete: a and b known
    assert feed.since(0, [])[0] == 1                  # row 2 waits for "b"
    feed.add("b", 2, 10_000_000, ["y"], [20.0])       # complete at once
    assert feed.since(0, [])[0] == 2
    feed.add("a", 3, 20_000_000, ["x"], [3.0])
    feed.add("a", 4, 30_000_000, ["x"], [4.0])        # row 3 never got "b": NaN
    feed.add("b", 3, 20_000_000, ["y"], [30.0])       # too late for row 3: dropped
    n, data = feed.since(0, ["a.x", "b.y"])
    assert n == 3
    assert data["time"] == [0.0, 0.01, 0.02]
    assert data["a.x"] == [1.0, 2.0, 3.0]
    assert data["b.y"][:2] == [10.0, 20.0] and math.isnan(data["b.y"][2])
    n2, more = feed.since(n, ["a.x"])
    assert (n2, more["a.x"]) == (3, [])
    assert feed.columns == ["a.x", "b.y"]


def test_capacity_keeps_the_newest_rows():
    feed = TelemetryFeed(None, "r", capacity=3, wall=FakeWall())
    for s in range(1, 8):
        feed.add("a", s, s * 1_000_000, ["x"], [float(s)])
    n, data = feed.since(0, ["a.x"])
    assert n == 7 and data["a.x"] == [5.0, 6.0, 7.0]
    assert feed.since(5, ["a.x"])[1]["a.x"] == [6.0, 7.0]


def test_state_rtf_lateness_p99_missed_and_devices():
    wall = FakeWall()
    feed = TelemetryFeed(None, "r", wall=wall)
    names = ["lateness", "overruns"]
    for s in range(1, 101):                          # 100 rows, 0.1 s sim per 0.2 s wall
        wall.t += 0.2 if s > 1 else 0.0
        feed.add("master", s, s * 100_000_000, names, [s * 1e-4, float(s // 10)])
        feed.add("rig", s, s * 100_000_000, ["sample_age", "device_flags"], [0.002, 0.0])
    st = feed.state(window_s=5.0)                    # the last 26 rows (wall within 5 s)
    assert st["rtf"] == pytest.approx(0.5)
    late = sorted(s * 1e-4 for s in range(75, 101))
    assert st["lateness_p99"] == pytest.approx(late[math.ceil(0.99 * len(late)) - 1])
    assert st["missed"] == 10.0 and st["time"] == pytest.approx(10.0)
    assert st["devices"]["rig"]["sample_age"] == 0.002 and st["silent"] == 0.0
    wall.t += 3.0
    assert "NO TELEMETRY FOR 3.0 s" in status_html(feed.state())


def test_status_text_follows_faults_and_end():
    assert "WAITING" in status_html({"silent": None})
    assert "RUNNING" in status_html({"silent": 0.1})
    f = {"event": "fault", "t": 1.0, "source": "estop", "kind": "estop", "message": "m",
         "action": "stop"}
    assert "STOPPING" in status_html({"silent": 0.1, "faults": [f]})
    end = {"status": "safe_stop", "exit_code": 5}
    assert "SAFE STOP, exit 5" in status_html({"faults": [f], "end": end})
    assert "COMPLETED, exit 0" in status_html({"end": {"status": "completed", "exit_code": 0}})


def test_panels_and_error_columns():
    class P:
        def __init__(self, **kw):
            self.__dict__.update({"title": "", "ylabel": "", "signals": [], "error": None,
                                  "labels": {}, **kw})

    class Plot:
        panels = [P(title="F", signals=["a.x"]), P(title="E", error=("a.x", "b.y"))]
    pans = panels_from(Plot())
    assert [p.columns for p in pans] == [["a.x"], ["a.x - b.y"]]
    assert add_errors({"a.x": [3.0], "b.y": [1.0]}, pans)["a.x - b.y"] == [2.0]
    assert panels_from(Plot(), ["c.z"]) == [Panel(title="signals", signals=["c.z"])]
    assert [p.title for p in panels_from(columns=["time", "a.x", "a.v", "b.y"])] == ["a", "b"]


def test_a_run_on_the_bus_publishes_faults_and_end_and_obeys_its_estop():
    """A real-time run without devices: the e-stop (the function ``cosim estop`` and the page
    use) stops it in its safe state, exit 5; a viewer's feed sees the rows, the fault, the end."""
    endpoint = loopback_endpoint()
    master = open_session(listen=[endpoint])
    viewer = open_session(mode="client", listen=[], connect=[endpoint], connect_timeout=10.0)
    try:
        system = System()
        system.add("ref", create("wave_sine", "ref", {"amplitude": 1.0, "period": 1.0}))
        ex = Execution(system, base_step=0.01, stop=60.0, clock=WallClock())
        ex.run_id = "uitest"
        ex.add_observer(TelemetryPublisher(decimation=2, session=master))
        ex.add_observer(EstopListener(master))
        feed = TelemetryFeed(viewer, "uitest").start()
        out = {}
        worker = threading.Thread(target=lambda: out.update(result=ex.run()))
        worker.start()
        assert wait_for(lambda: feed.since(0, [])[0] >= 5, timeout=30)
        send_estop(viewer, "uitest", "test")
        worker.join(60)
        result = out["result"]
        assert (result.status, result.exit_code) == ("safe_stop", 5)
        assert result.t_end < 50.0
        assert [(f["source"], f["kind"]) for f in result.faults] == [("estop", "estop")]
        assert "from " in result.faults[0]["message"] and "test" in result.faults[0]["message"]
        assert wait_for(lambda: feed.end is not None, timeout=10)
        assert feed.end["status"] == "safe_stop" and feed.end["exit_code"] == 5
        assert [f["kind"] for f in feed.faults] == ["estop"]
        n, data = feed.since(0, ["ref.z"])
        z = [0.5 + math.sin(2 * math.pi * t) for t in data["time"]]
        assert max(abs(a - b) for a, b in zip(data["ref.z"], z)) < 1e-12
        feed.stop()
    finally:
        viewer.close()
        master.close()
