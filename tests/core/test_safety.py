"""The supervisor: faults recorded, policy applied within the step, exit codes, trips from threads."""

import json
import threading

import pytest

from cosim.component import NativeComponent, Real
from cosim.master import Execution, System
from cosim.observers import Recorder, read_recording
from cosim.safety import Supervisor


class Device(NativeComponent):
    """Counts steps; reports a fault of ``kind`` when its count reaches ``at``; logs calls."""
    type_name = "test_device"
    variables = [Real("n", "output", 0.0), Real("safe", "output", 0.0)]

    def __init__(self, name, log, kind="range", at=None):
        super().__init__(name)
        self.log, self.kind, self.at = log, kind, at

    def attach_supervisor(self, supervisor, name):
        self.supervisor = supervisor

    def step(self, t, dt):
        self.n += 1.0
        self.log.append((self.name, "step", round(t, 9)))
        if self.at is not None and self.n == self.at:
            self.supervisor.report(self.name, self.kind, f"sample out of range at n={self.n:g}")

    def enter_safe_state(self):
        self.safe = 1.0
        self.log.append((self.name, "safe"))


def build(tmp_path, kind="range", policy="abort"):
    log = []
    s = System()
    s.add("a", Device("a", log, kind=kind, at=5))
    s.add("b", Device("b", log))
    ex = Execution(s, base_step=0.01, stop=0.2, supervisor=Supervisor(policy))
    rec = Recorder(tmp_path, decimation=1)
    ex.add_observer(rec)
    return ex, log


def test_abort_stops_within_the_step_and_records(tmp_path):
    ex, log = build(tmp_path)
    r = ex.run()
    assert (r.status, r.exit_code) == ("safe_stop", 5)
    # a faulted in its 5th step (t = 0.04); b did not step after it; then both safe
    steps = [e for e in log if e[1] == "step"]
    assert steps[-1] == ("a", "step", 0.04)
    assert log[-2:] == [("a", "safe"), ("b", "safe")]
    assert r.faults == [{"t": 0.04, "source": "a", "kind": "range",
                         "message": "sample out of range at n=5", "action": "stop"}]
    lines = (tmp_path / "faults.jsonl").read_text().splitlines()
    assert [json.loads(x)["kind"] for x in lines] == ["range"]
    meta = json.loads((tmp_path / "metadata.json").read_text())
    assert meta["status"] == "safe_stop" and meta["faults"][0]["source"] == "a"
    df = read_recording(tmp_path)
    assert df["time"].iloc[-1] == pytest.approx(0.04)    # 4 whole steps recorded


def test_stale_device_is_lost_exit_4(tmp_path):
    ex, _ = build(tmp_path, kind="stale")
    r = ex.run()
    assert (r.status, r.exit_code) == ("lost", 4)


def test_degraded_makes_only_the_source_safe_and_continues(tmp_path):
    ex, log = build(tmp_path, policy="degraded")
    r = ex.run()
    assert r.status == "completed" and r.steps == 20
    assert [e for e in log if e[1] == "safe"] == [("a", "safe")]
    assert r.faults[0]["action"] == "degraded"


def test_trip_from_another_thread_acts_at_the_next_step(tmp_path):
    log = []
    s = System()
    s.add("a", Device("a", log))
    sup = Supervisor()
    ex = Execution(s, base_step=0.01, stop=1.0, supervisor=sup)

    class TripAt:  # observer: trips from a thread after the 10th step, waits for it
        def start(self, ex): pass
        def stop(self, r): pass
        def observe(self, t_ns):
            if t_ns == 100_000_000:
                th = threading.Thread(target=sup.trip, args=("estop", "estop", "operator"))
                th.start(); th.join()

    ex.add_observer(TripAt())
    r = ex.run()
    assert (r.status, r.exit_code) == ("safe_stop", 5)
    assert r.steps == 10                      # not one step more
    assert r.faults[0]["source"] == "estop" and r.faults[0]["t"] == pytest.approx(0.1)
    assert log[-1] == ("a", "safe")


def test_unknown_policy_refused():
    with pytest.raises(ValueError, match="unknown fault policy"):
        Supervisor("ignore")


@pytest.mark.parametrize("value,prev,expect", [
    (5.0, None, None), (12.5, None, "above its maximum 12"), (0.1, None, "below its minimum 0.5"),
    (float("nan"), None, "not finite"), (6.0, 5.0, "rate limit"), (5.05, 5.0, None)])
def test_limit_violation(value, prev, expect):
    from cosim.safety import Limit
    lim = Limit("vessel.T", min=0.5, max=12.0, max_rate=100.0)
    got = lim.violation(value, prev, 0.001)
    assert (got is None) if expect is None else (expect in got)
