"""Safety limits checked by the master after every macro step, against analytic crossings."""

import json
import math
import textwrap

import pytest

from cosim.cli import main
from cosim.component import NativeComponent, Real
from cosim.master import Execution, System
from cosim.observers import read_recording
from cosim.safety import Limit, Supervisor


class Ramp(NativeComponent):
    """y = slope * t (slope2 from t_change on, continuous), output at the end of the step."""
    type_name = "test_ramp"
    variables = [Real("y", "output", 0.0, "N"), Real("safe", "output", 0.0)]

    def __init__(self, name, slope=1.0, slope2=None, t_change=math.inf):
        super().__init__(name)
        self.slope, self.slope2, self.t_change = slope, slope2, t_change

    def step(self, t, dt):
        t1 = t + dt
        if t1 <= self.t_change + 1e-12:
            self.y = self.slope * t1
        else:
            self.y = self.slope * self.t_change + self.slope2 * (t1 - self.t_change)

    def enter_safe_state(self):
        self.safe = 1.0


class Other(NativeComponent):
    type_name = "test_other"
    variables = [Real("steps", "output", 0.0), Real("safe", "output", 0.0)]

    def step(self, t, dt):
        self.steps += 1

    def enter_safe_state(self):
        self.safe = 1.0


def system(**ramp):
    s = System()
    s.add("ramp", Ramp("ramp", **ramp))
    s.add("other", Other("other"))
    return s


def test_max_crossed_stops_at_the_first_step_after_the_crossing(tmp_path):
    from cosim.observers import Recorder
    s = system(slope=1.0)
    ex = Execution(s, base_step=0.01, stop=1.0, limits=[Limit("ramp.y", max=0.255)])
    ex.add_observer(Recorder(tmp_path))
    r = ex.run()
    # y = t crosses 0.255 at t = 0.255 s: the step ending at 0.26 s sees it
    assert (r.status, r.exit_code) == ("safe_stop", 5)
    assert r.steps == 26 and r.t_end == pytest.approx(0.26)
    assert s.component("ramp").safe == 1.0 and s.component("other").safe == 1.0
    assert s.component("other").steps == 26
    (f,) = r.faults
    assert (f["source"], f["kind"], f["action"]) == ("ramp", "limit", "stop")
    assert f["t"] == pytest.approx(0.26) and "above its maximum 0.255" in f["message"]
    assert json.loads((tmp_path / "faults.jsonl").read_text())["kind"] == "limit"
    df = read_recording(tmp_path)
    assert df["time"].iloc[-1] == pytest.approx(0.26)        # the offending sample is kept
    assert df["ramp.y"].iloc[-1] == pytest.approx(0.26)


def test_min_crossed_going_down():
    s = system(slope=-2.0)
    r = Execution(s, base_step=0.01, stop=1.0, limits=[Limit("ramp.y", min=-0.5)]).run()
    assert r.status == "safe_stop" and r.t_end == pytest.approx(0.26)   # -0.5 at 0.25 s
    assert "below its minimum" in r.faults[0]["message"]


def test_rate_limit_over_the_components_own_step():
    # the ramp steps every 0.05 s: 10/s then 30/s from 0.5 s; a limit of 20/s must
    # see 10/s (0.5 per 0.05 s), not 50/s (0.5 per base step), and trip at 0.55 s
    s = System()
    s.add("ramp", Ramp("ramp", slope=10.0, slope2=30.0, t_change=0.5), step=0.05)
    s.add("other", Other("other"))
    r = Execution(s, base_step=0.01, stop=1.0,
                  limits=[Limit("ramp.y", max_rate=20.0)]).run()
    assert r.status == "safe_stop" and r.t_end == pytest.approx(0.55)
    assert "changes at 30/s" in r.faults[0]["message"]


def test_degraded_records_once_and_goes_on():
    s = system(slope=1.0)
    r = Execution(s, base_step=0.01, stop=0.5, supervisor=Supervisor("degraded"),
                  limits=[Limit("ramp.y", max=0.255, name="max_line_tension")]).run()
    assert r.status == "completed" and r.steps == 50
    assert len(r.faults) == 1 and r.faults[0]["action"] == "degraded"
    assert r.faults[0]["message"].startswith("max_line_tension: ramp.y = 0.26")
    assert s.component("ramp").safe == 1.0 and s.component("other").safe == 0.0


def test_nan_breaks_any_limit():
    s = system(slope=float("nan"))
    r = Execution(s, base_step=0.01, stop=1.0, limits=[Limit("ramp.y", max=1e9)]).run()
    assert r.status == "safe_stop" and r.steps == 1 and "not finite" in r.error


@pytest.mark.parametrize("slope", [math.inf, -math.inf])
def test_infinity_breaks_a_one_sided_limit(slope):
    """An infinite value inside the open side of a min-only (max-only) limit still
    breaks it: not finite."""
    s = system(slope=slope)
    bound = {"min": -1e9} if slope > 0 else {"max": 1e9}
    r = Execution(s, base_step=0.01, stop=1.0, limits=[Limit("ramp.y", **bound)]).run()
    assert r.status == "safe_stop" and r.steps == 1 and "not finite" in r.error


def test_no_limits_no_monitor():
    ex = Execution(system(), base_step=0.01, stop=0.1)
    assert ex.monitor is None and ex.run().status == "completed"


SCENARIO = """\
stop: 1.0
base_step: 0.01
components:
  wave: {type: sine, parameters: {amplitude: 2.0, period: 1.0}}
  g: {type: gain, parameters: {k: 1.0}}
connections: [wave.y -> g.u]
record: {variables: [g.y]}
safety:
  policy: abort
  limits:
    - {signal: wave.y, max: 1.0}
"""


def write(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(textwrap.dedent(text))
    return str(p)


def test_scenario_limit_on_a_sine(tmp_path, capsys):
    # 2 sin(2 pi t) = 1 at t = 1/12 s = 0.0833 s: the step ending at 0.09 s sees 1.07
    code = main(["run", write(tmp_path, SCENARIO), "-o", str(tmp_path / "o"), "--json"])
    assert code == 5
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["status"] == "safe_stop" and s["t_end"] == pytest.approx(0.09)
    assert s["faults"][0]["source"] == "wave" and s["faults"][0]["kind"] == "limit"
    df = read_recording(tmp_path / "o")
    assert "wave.y" in df and df["wave.y"].iloc[-1] == pytest.approx(2 * math.sin(0.18 * math.pi))


@pytest.mark.parametrize("limit,where,msg", [
    ("{signal: wave.nope, max: 1.0}", "safety.limits[0].signal", "nope"),
    ("{signal: wave.y}", "safety.limits[0]", "give a bound"),
    ("{signal: wave.y, min: 2.0, max: 1.0}", "safety.limits[0]", "must be below max"),
    ("{signal: wave.y, max_rate: -1.0}", "safety.limits[0].max_rate", "greater than 0"),
    ("{signal: wave.y, max: .inf}", "safety.limits[0].max", "finite"),
    ("{signal: wave.y, max: 1.0, max_line_tension: 3.0}", "safety.limits[0]", "not several"),
])
def test_bad_limits_are_located(tmp_path, capsys, limit, where, msg):
    text = SCENARIO.replace("{signal: wave.y, max: 1.0}", limit)
    assert main(["validate", write(tmp_path, text)]) == 2
    err = capsys.readouterr().err
    assert where in err and msg in err


def test_named_limit_checks_the_unit(tmp_path, capsys):
    text = """\
    stop: 1.0
    base_step: 0.01
    components:
      winch: {type: motor_winch}
    safety:
      limits:
        - {signal: winch.i, max_line_tension: 100.0}
    """
    assert main(["validate", write(tmp_path, text)]) == 2
    err = capsys.readouterr().err
    assert "safety.limits[0].signal" in err and "needs a signal in N" in err
    ok = text.replace("winch.i, max_line_tension", "winch.i, max_motor_current")
    assert main(["validate", write(tmp_path, ok)]) == 0


@pytest.mark.parametrize("extra,expect", [
    ("  policies: {nobody: degraded}\n", "safety.policies.nobody"),
    ("real_time: true\nrealtime: {overrun: skip}\n", "not both"),
    ("realtime: {priority: 0}\n", "realtime.priority"),
    ("realtime: {overrun: later}\n", "realtime.overrun"),
    ("realtime: {cpus: []}\n", "realtime.cpus"),
])
def test_bad_policy_and_realtime_blocks_are_located(tmp_path, capsys, extra, expect):
    assert main(["validate", write(tmp_path, SCENARIO + extra)]) == 2
    assert expect in capsys.readouterr().err
