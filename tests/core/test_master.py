"""Master algorithms against a monolithic ODE solve, exact time, execution order."""

import numpy as np
import pytest

import oscillators as osc
from cosim.component import NativeComponent, Real
from cosim.errors import UserError
from cosim.master import Execution, System


def coupling_error(algorithm, h, **kw):
    ex, rec = osc.build(algorithm, h, **kw)
    result = ex.run()
    assert result.status == "completed"
    df = rec.frame()
    ref = osc.monolithic(df["time"].to_numpy())
    return np.abs(df[["a.x", "b.x"]].to_numpy() - ref).max()


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_first_order_convergence(algorithm):
    errors = [coupling_error(algorithm, h) for h in (0.02, 0.01, 0.005)]
    ratios = [errors[i] / errors[i + 1] for i in range(2)]
    # first order: halving the step halves the error
    assert all(1.8 < r < 2.2 for r in ratios), (errors, ratios)
    assert errors[-1] < 3e-3


def test_gauss_seidel_beats_jacobi():
    for h in (0.02, 0.01):
        assert coupling_error("gauss-seidel", h) < 0.5 * coupling_error("jacobi", h)


def test_multirate_converges_and_extrapolation_helps():
    fine = coupling_error("gauss-seidel", 0.005)
    held = coupling_error("gauss-seidel", 0.005, steps=(0.005, 0.02))
    lin = coupling_error("gauss-seidel", 0.005, steps=(0.005, 0.02), extrapolation="linear")
    assert held < 0.02
    assert fine < held          # the slow component costs accuracy ...
    assert lin < 0.6 * held     # ... which linear extrapolation partly wins back
    coarse = coupling_error("jacobi", 0.002, steps=(0.002, 0.01))
    coarser = coupling_error("jacobi", 0.002, steps=(0.002, 0.02))
    assert coarse < coarser


class Counter(NativeComponent):
    type_name = "test_counter"
    variables = [Real("n", "output", 0.0)]

    def step(self, t, dt):
        self.n += 1.0


def test_exact_integer_time_after_ten_million_steps():
    s = System()
    s.add("c", Counter("c"))
    ex = Execution(s, base_step=0.001, stop=10_000.0)
    result = ex.run()
    assert result.steps == 10_000_000
    assert ex.time_ns == 10_000 * 10**9          # exactly, no drift
    assert result.t_end == 10_000.0
    assert s.component("c").n == 1e7


class Logged(NativeComponent):
    """Appends (name, t, input) to a shared log at every step."""
    type_name = "test_logged"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0)]
    log: list = []

    def step(self, t, dt):
        Logged.log.append((self.name, round(t, 9), self.u))
        self.y = t + dt


def _chain(algorithm, order=None, steps=(None, None, None)):
    Logged.log = []
    s = System()
    for name, st in zip("abc", steps):
        s.add(name, Logged(name), step=st)
    s.connect("a.y", "b.u")
    s.connect("b.y", "c.u")
    ex = Execution(s, algorithm, base_step=0.1, stop=0.3, order=order)
    ex.run()
    return Logged.log


def test_gauss_seidel_order_and_values():
    log = _chain("gauss-seidel", order=None)
    # c is declared last but order comes from the graph: a, b, c; each sees the t+h value
    assert log[:3] == [("a", 0.0, 0.0), ("b", 0.0, 0.1), ("c", 0.0, 0.1)]
    assert log[3:6] == [("a", 0.1, 0.0), ("b", 0.1, 0.2), ("c", 0.1, 0.2)]


def test_order_override():
    log = _chain("gauss-seidel", order=["c", "b"])
    assert [e[0] for e in log[:3]] == ["c", "b", "a"]


def test_jacobi_sees_old_values():
    log = _chain("jacobi")
    assert log[3:6] == [("a", 0.1, 0.0), ("b", 0.1, 0.1), ("c", 0.1, 0.1)]


def test_multirate_schedule_and_hold():
    log = _chain("gauss-seidel", steps=(None, 0.2, None))
    names = [(e[0], e[1]) for e in log]
    assert ("b", 0.1) not in names and ("b", 0.0) in names and ("b", 0.2) in names
    # c sees b's held output (b published its t=0.2 value only when the master reached 0.2)
    c_inputs = [e[2] for e in log if e[0] == "c"]
    assert c_inputs == [0.0, 0.0, 0.2]


def test_algebraic_loop_is_named():
    from cosim.blocks import Gain
    s = System()
    s.add("g1", Gain("g1"))
    s.add("g2", Gain("g2"))
    s.connect("g1.y", "g2.u")
    s.connect("g2.y", "g1.u")
    with pytest.raises(UserError, match=r"algebraic loop.*g1\.y.*g2\.u"):
        Execution(s, stop=1.0)


def test_algebraic_loop_fixed_point_init():
    """y1 = 0.5 u1 + 1, u2 = y1, y2 = 0.5 u2 -> u1: fixed point y1 = 4/3."""
    from cosim.blocks import Gain
    s = System()
    s.add("g1", Gain("g1", {"k": 0.5, "offset": 1.0}))
    s.add("g2", Gain("g2", {"k": 0.5}))
    s.connect("g1.y", "g2.u")
    s.connect("g2.y", "g1.u")
    ex = Execution(s, stop=0.01, base_step=0.01, init_iterations=100)
    ex.initialize()
    assert s.component("g1").get(["y"])[0] == pytest.approx(4 / 3, abs=1e-9)


def test_connection_checks():
    from cosim.blocks import Gain
    from cosim.signals import Constant
    s = System()
    s.add("c", Constant("c"))
    s.add("g", Gain("g"))
    with pytest.raises(UserError, match="must start at an output"):
        s.connect("g.u", "g.u")
    with pytest.raises(UserError, match="must end at an input"):
        s.connect("c.y", "g.y")
    with pytest.raises(UserError, match="no variable 'yy'"):
        s.connect("c.yy", "g.u")
    s.connect("c.y", "g.u")
    with pytest.raises(UserError, match="already connected"):
        s.connect("c.y", "g.u")


class Meter(NativeComponent):
    type_name = "test_meter"
    variables = [Real("x", "output", 1.5, "m")]

    def step(self, t, dt):
        pass


class Millimeter(NativeComponent):
    type_name = "test_mm"
    variables = [Real("x", "input", 0.0, "mm"), Real("f", "input", 0.0, "N")]

    def step(self, t, dt):
        pass


def test_units_converted_or_refused():
    s = System()
    s.add("m", Meter("m"))
    s.add("mm", Millimeter("mm"))
    conn = s.connect("m.x", "mm.x", gain=2.0)
    assert conn.gain == pytest.approx(2000.0)
    with pytest.raises(UserError, match="incompatible|cannot convert"):
        s.connect("m.x", "mm.f")
    ex = Execution(s, base_step=0.1, stop=0.1)
    ex.run()
    assert s.component("mm").x == pytest.approx(3000.0)


def test_bad_times():
    s = System()
    s.add("c", Counter("c"))
    with pytest.raises(UserError, match="must be > 0"):
        Execution(s, base_step=-0.1)
    with pytest.raises(UserError, match="must be after start"):
        Execution(s, start=1.0, stop=0.5)
    with pytest.raises(UserError, match="multiple of base_step"):
        Execution(s, base_step=0.3, stop=1.0)
    s2 = System()
    s2.add("c", Counter("c"), step=0.0015)
    with pytest.raises(UserError, match="positive multiple"):
        Execution(s2, base_step=0.001, stop=1.0)


class Exploder(NativeComponent):
    type_name = "test_exploder"
    variables = [Real("y", "output", 0.0)]

    def step(self, t, dt):
        if t >= 0.5:
            raise FloatingPointError("diverged")
        self.y = t


def test_failing_component_stops_cleanly():
    from cosim.observers import MemoryRecorder
    s = System()
    s.add("boom", Exploder("boom"))
    ex = Execution(s, base_step=0.1, stop=2.0)
    rec = MemoryRecorder()
    ex.add_observer(rec)
    result = ex.run()
    assert result.status == "failed" and result.exit_code == 3
    assert "boom" in result.error and "t = 0.5" in result.error and "diverged" in result.error
    assert result.steps == 5 and len(rec.frame()) == 6


def test_events_set_add_ramp_and_condition():
    from cosim.observers import MemoryRecorder
    from cosim.events import Event
    from cosim.signals import Constant
    from cosim.blocks import Gain
    s = System()
    s.add("c", Constant("c", {"value": 1.0}))
    s.add("g", Gain("g"))
    s.connect("c.y", "g.u")
    ex = Execution(s, base_step=0.1, stop=3.0)
    ex.add_event(Event("c.value", "set", 2.0, at=1.0))
    ex.add_event(Event("g.k", "ramp", 3.0, at=2.0, duration=0.5))
    cond = Event("g.offset", "add", 10.0, when="g.y > 5.5")
    ex.add_event(cond)
    rec = MemoryRecorder(["c.y", "g.y"])
    ex.add_observer(rec)
    ex.run()
    df = rec.frame().set_index("time")
    y = df["g.y"]
    assert y.loc[0.9] == pytest.approx(1.0) and y.loc[1.1] == pytest.approx(2.0)
    assert y.loc[2.2] == pytest.approx(2.0 * (1 + 2 * 0.1 / 0.5))   # mid-ramp, k set at 2.1
    assert cond.fired_at == pytest.approx(2.6)   # g.y = 6 first seen at 2.6
    assert y.loc[3.0] == pytest.approx(16.0)
    with pytest.raises(UserError, match="connected from c.y"):
        ex.add_event(Event("g.u", "set", 1.0, at=0.5))


def test_wall_clock_paces_real_time():
    from cosim.master import WallClock
    s = System()
    s.add("c", Counter("c"))
    ex = Execution(s, base_step=0.01, stop=0.3, clock=WallClock())
    result = ex.run()
    assert 0.29 <= result.wall_time < 1.0
    assert result.real_time_factor == pytest.approx(1.0, rel=0.2)


def test_state_rollback_reproduces_trajectory():
    ex, rec = osc.build("gauss-seidel", 0.01, stop=2.0)
    ex.run(until=1.0)
    a, b = ex.system.component("a"), ex.system.component("b")
    saved = a.get_state(), b.get_state()
    ex.run(until=1.5)
    x_first = a.x, b.x
    a.set_state(saved[0])
    b.set_state(saved[1])
    for n in range(50):            # redo 1.0 -> 1.5 by hand, Gauss-Seidel
        t = 1.0 + n * 0.01
        a.x_other = b.x
        a.do_step(t, 0.01)
        b.x_other = a.x
        b.do_step(t, 0.01)
    assert (a.x, b.x) == x_first


def test_failing_component_flushes_recording(tmp_path):
    from cosim.observers import Recorder, read_recording
    import json
    s = System()
    s.add("boom", Exploder("boom"))
    ex = Execution(s, base_step=0.1, stop=2.0)
    ex.add_observer(Recorder(tmp_path, chunk_rows=1000))
    result = ex.run()
    assert result.status == "failed"
    df = read_recording(tmp_path / "recording.parquet")
    assert list(df["boom.y"]) == pytest.approx([0.0, 0.0, 0.1, 0.2, 0.3, 0.4])
    meta = json.loads((tmp_path / "metadata.json").read_text())
    assert meta["status"] == "failed" and "diverged" in meta["error"]


class Motor(NativeComponent):
    """Stands for hardware: records whether it was sent to its safe state."""
    type_name = "test_motor"
    variables = [Real("u", "input", 0.0, "V"), Real("u_applied", "output", 0.0, "V")]

    def initialize(self):
        self.safe = False

    def step(self, t, dt):
        self.u_applied = self.u

    def enter_safe_state(self):
        self.safe = True
        self.u_applied = 0.0


def test_failure_sends_every_component_to_its_safe_state():
    s = System()
    s.add("boom", Exploder("boom"))
    s.add("motor", Motor("motor"))
    s.connect("boom.y", "motor.u")
    assert Execution(s, base_step=0.1, stop=2.0).run().status == "failed"
    assert s.component("motor").safe and s.component("motor").u_applied == 0.0
    ok = System()
    ok.add("motor", Motor("motor"))
    assert Execution(ok, base_step=0.1, stop=0.5).run().status == "completed"
    assert not ok.component("motor").safe


class Sluggish(NativeComponent):
    type_name = "test_sluggish"
    variables = [Real("y", "output", 0.0)]

    def step(self, t, dt):
        import time
        time.sleep(0.03 if t >= 0.1 else 0.0)


def test_real_time_watchdog_stops_the_run():
    from cosim.master import WallClock
    s = System()
    s.add("slow", Sluggish("slow"))
    s.add("motor", Motor("motor"))
    result = Execution(s, base_step=0.01, stop=2.0,
                       clock=WallClock(max_lateness_s=0.05)).run()
    assert (result.status, result.exit_code) == ("safe_stop", 5) and "watchdog" in result.error
    assert [f["kind"] for f in result.faults] == ["overrun"]
    assert result.t_end < 0.5
    assert s.component("motor").safe


def test_force_controller_commands_zero_volts_in_safe_state():
    from cosim.registry import create
    s = System()
    s.add("boom", Exploder("boom"))
    s.add("ctrl", create("force_controller", "ctrl", {"kp": 2.0, "ki": 0.0}))
    s.connect("boom.y", "ctrl.f_ref")
    result = Execution(s, base_step=0.1, stop=2.0).run()
    assert result.status == "failed"
    assert s.component("ctrl").u == 0.0


def test_unconnected_inputs_are_warned_about():
    s = System()
    s.add("m", Motor("m"))
    ex = Execution(s, base_step=0.1, stop=0.1)
    assert any("m.u" in w and "not connected" in w for w in ex.warnings)


class Freeable(Counter):
    type_name = "test_freeable"

    def free(self):
        self.freed = True


def test_late_bad_input_still_frees_components():
    from cosim.observers import MemoryRecorder
    s = System()
    s.add("c", Freeable("c"))
    ex = Execution(s, base_step=0.1, stop=1.0)
    ex.add_observer(MemoryRecorder(["c.nope"]))
    with pytest.raises(UserError, match="no variable 'nope'"):
        ex.run()
    assert s.component("c").freed


def test_observers_start_after_an_explicit_initialize():
    """initialize() called by the user, then run(): the observers still start and see
    the initial values and every step (they were never started: 'sample before bind')."""
    from cosim.observers import MemoryRecorder
    s = System()
    s.add("o", osc.Mass("o", {"x0": 1.0}))
    ex = Execution(s, "gauss-seidel", base_step=0.1, stop=0.3)
    rec = MemoryRecorder(["o.x"])
    ex.add_observer(rec)
    ex.initialize()
    res = ex.run()
    assert res.status == "completed"
    ref = MemoryRecorder(["o.x"])
    s2 = System()
    s2.add("o", osc.Mass("o", {"x0": 1.0}))
    ex2 = Execution(s2, "gauss-seidel", base_step=0.1, stop=0.3)
    ex2.add_observer(ref)
    ex2.run()
    assert rec.rows == ref.rows and len(rec.rows) == 4
