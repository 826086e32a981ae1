"""The fused plan (cosim.master.fused): chunks of macro steps of compiled components in
one C call give exactly what the Python steppers give.

Test-only compiled components (fused_kernels.c, built through the kernels' builder):
a sine source, a gain and an explicit-Euler integrator, each logging (id, t, input)
at every step, so the order and the inputs are compared, not only the outputs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cosim.component import NativeComponent, Real
from cosim.events import Event
from cosim.master import Execution, System
from cosim.master import fused as fused_mod
from cosim.models import kernels
from cosim.models.kernels import CStep
from cosim.observers import MemoryRecorder, Recorder, read_recording
from cosim.safety import Limit, Supervisor

HERE = Path(__file__).resolve().parent
_lib = None


def lib():
    global _lib
    if _lib is None:
        import cffi
        path = kernels.shared_library("cosim_fused_test", HERE, ("fused_kernels.c",),
                                      includes=(kernels.HERE,), what="the test kernels")
        ffi = cffi.FFI()
        ffi.cdef("""typedef struct { double *log; int *n, cap, id; double k, amp, w; } fz_ctx;
                    void fz_sine(void *, double *, double, double);
                    void fz_gain(void *, double *, double, double);
                    void fz_integrator(void *, double *, double, double);""")
        _lib = ffi, ffi.dlopen(str(path))
    return _lib


class Log:
    """The steps' shared log: (component id, t, first input) per step."""

    def __init__(self, cap: int = 100_000):
        ffi, _ = lib()
        self.buf = ffi.new("double[]", 3 * cap)
        self.n = ffi.new("int *")
        self.cap = cap

    def entries(self) -> list[tuple]:
        n = min(self.n[0], self.cap)
        return [tuple(self.buf[3 * j + m] for m in range(3)) for j in range(n)]


class _CComp(NativeComponent):
    """A component whose Python step calls the same C step the fused plan calls."""

    kernel = ""
    slots: tuple = ()       # block order
    inputs: tuple = ()
    params: tuple = ()      # ctx fields copied from the attributes of the same name
    fail_load_at = None     # test hook: load() raises from this chunk start (s) on

    def __init__(self, name, log: Log, ident: int, parameters=None):
        super().__init__(name, parameters)
        ffi, L = lib()
        self._ctx = ffi.new("fz_ctx *", {"log": log.buf, "n": log.n, "cap": log.cap,
                                         "id": ident})
        self._block = ffi.new("double[]", len(self.slots))
        self._fn = getattr(L, self.kernel)
        self.loads: list[int] = []

    def _load(self, n_steps: int = 1) -> None:
        for m, name in enumerate(self.slots):
            self._block[m] = getattr(self, name)
        for p in self.params:
            setattr(self._ctx, p, getattr(self, p))

    def _store(self) -> None:
        for m, name in enumerate(self.slots):
            setattr(self, name, self._block[m])

    def step(self, t, dt):
        self._load()
        self._fn(self._ctx, self._block, t, dt)
        self._store()

    def compiled_step(self):
        def load(n_steps):
            if self.fail_load_at is not None and self.time >= self.fail_load_at:
                raise RuntimeError("load failed")
            self.loads.append(n_steps)
            self._load(n_steps)
        return CStep(self._fn, self._ctx, self._block,
                     {n: m for m, n in enumerate(self.slots)}, load, self._store)


class Sine(_CComp):
    type_name = "test_c_sine"
    variables = [Real("y", "output", 0.0), Real("amp", "parameter", 1.0),
                 Real("w", "parameter", 2 * math.pi)]
    kernel, slots, params = "fz_sine", ("y",), ("amp", "w")


class Gain(_CComp):
    type_name = "test_c_gain"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0, depends_on=["u"]),
                 Real("k", "parameter", 1.0, variability="tunable")]
    kernel, slots, params = "fz_gain", ("u", "y"), ("k",)

    def initialize(self):
        self.y = self.k * self.u


class Integrator(_CComp):
    type_name = "test_c_integrator"
    variables = [Real("u", "input", 0.0), Real("x", "output", 0.0),
                 Real("x0", "parameter", 0.0)]
    kernel, slots = "fz_integrator", ("u", "x")

    def initialize(self):
        self.x = self.x0


H = 1e-3


def chain(algorithm="gauss-seidel", fused=True, stop=0.1, k=2.0, feedback=False,
          limits=None, supervisor=None, events=(), order=None):
    """sine -> gain -> integrator (feedback: integrator -> gain -> integrator, x' = k x)."""
    log = Log()
    s = System()
    if not feedback:
        s.add("src", Sine("src", log, 1, {"amp": 0.5, "w": 3.0}))
    s.add("gain", Gain("gain", log, 2, {"k": k}))
    s.add("integ", Integrator("integ", log, 3, {"x0": 1.0}))
    if feedback:
        s.connect("integ.x", "gain.u")
    else:
        s.connect("src.y", "gain.u", gain=1.5, offset=0.25)
    s.connect("gain.y", "integ.u")
    ex = Execution(s, algorithm, base_step=H, stop=stop, limits=limits,
                   supervisor=supervisor, fused=fused, order=order)
    for ev in events:
        ex.add_event(ev)
    rec = MemoryRecorder()
    ex.add_observer(rec)
    return ex, rec, log


def same_bits(a, b) -> bool:
    """Two recordings hold the same columns and the same bits in every value."""
    return (list(a.columns) == list(b.columns) and a.shape == b.shape
            and (a.to_numpy(np.float64).view(np.uint64)
                 == b.to_numpy(np.float64).view(np.uint64)).all())


def run_both(**kw):
    out = []
    for fused in (True, False):
        ex, rec, log = chain(fused=fused, **kw)
        res = ex.run()
        out.append((ex, res, rec.frame(), log.entries()))
    (exf, rf, ff, lf), (exu, ru, fu, lu) = out
    assert exf._fused, exf.fused_reason
    assert not exu._fused
    return out


@pytest.fixture
def small_chunks(monkeypatch):
    monkeypatch.setattr(fused_mod, "CHUNK", 16)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_fused_equals_python_steppers_bit_for_bit_and_in_order(algorithm, small_chunks):
    (exf, rf, ff, lf), (exu, ru, fu, lu) = run_both(algorithm=algorithm)
    assert rf.status == ru.status == "completed" and rf.steps == ru.steps == 100
    assert lf == lu and len(lf) == 300                      # same order, times, inputs
    assert same_bits(ff, fu)                                    # every value, bit for bit
    assert [c.time for c in exf.plan.comps] == [c.time for c in exu.plan.comps]
    # order within a step: src, gain, integ; the log's times are the master's floats
    assert [e[0] for e in lf[:6]] == [1, 2, 3, 1, 2, 3]
    assert [e[1] for e in lf[::3]] == [(n * 1_000_000) / 1e9 for n in range(100)]
    # 100 steps in chunks of 16: load(16) six times, then load(4)
    assert exf.system.component("gain").loads == [16] * 6 + [4]


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_fused_chain_against_the_analytic_sums(algorithm, small_chunks):
    (exf, rf, ff, lf), _ = run_both(algorithm=algorithm)
    n = np.arange(100)
    y = 0.5 * np.sin(3.0 * (n * H + H))                     # sine at the end of step n
    if algorithm == "gauss-seidel":    # each sees its source's new value
        u_gain = 1.5 * y + 0.25
    else:                              # each sees the values at the step's start
        y0 = np.concatenate(([0.5 * np.sin(0.0)], y[:-1]))
        u_gain = 1.5 * y0 + 0.25
    g = 2.0 * u_gain
    if algorithm == "jacobi":
        g = np.concatenate(([2.0 * 0.25], g[:-1]))   # initial gain.y = k * (1.5 * 0 + .25)
    x = 1.0 + np.cumsum(g * H)
    np.testing.assert_allclose(ff["integ.x"].to_numpy()[1:], x, rtol=0, atol=1e-14)
    np.testing.assert_allclose([e[2] for e in lf if e[0] == 2], u_gain, rtol=0, atol=1e-15)


def test_feedback_loop_is_explicit_euler(small_chunks):
    # order gain, integ: gain reads x_n, the integrator its new output: x_{n+1} = x_n (1 + k h)
    (exf, rf, ff, lf), (_, _, fu, lu) = run_both(feedback=True, k=-3.0, order=["gain", "integ"])
    assert same_bits(ff, fu) and lf == lu
    np.testing.assert_allclose(ff["integ.x"], (1 - 3.0 * H) ** np.arange(101), rtol=1e-12)


def test_events_at_mid_chunk_times_act_at_the_same_step(small_chunks):
    events = lambda: [Event("gain.k", "set", 5.0, at=0.0375),        # not on a step: 38 ms
                      Event("src.amp", "ramp", 2.0, at=0.05, duration=0.0102),
                      Event("gain.k", "add", -1.0, when="integ.x > 1.02")]
    out = []
    for fused in (True, False):
        ex, rec, log = chain(fused=fused, events=events())
        assert ex.run().status == "completed"
        out.append((ex, rec.frame(), log.entries()))
    (exf, ff, lf), (_, fu, lu) = out
    assert exf._fused and same_bits(ff, fu) and lf == lu
    assert [ev.fired_at for ev in exf.events] == [ev.fired_at for ev in out[1][0].events]
    assert [ev.fired_at for ev in exf.events] == [0.038, 0.05, 0.035]
    # k = 5 from the gain's step at t = 38 ms on (its input logged there)
    u_gain = [e[2] for e in lf if e[0] == 2]
    assert ff["gain.y"][39] == 5.0 * u_gain[38] and ff["gain.y"][38] == 1.0 * u_gain[37]
    # Python steps where an event may act: while the condition is false (to 35 ms), at
    # 38 ms, while the ramp is under way (50 to 61 ms); chunks in between, then 16s
    assert exf.system.component("gain").loads == [2, 11, 16, 16, 6]


@pytest.mark.parametrize("policy", ["abort", "degraded"])
@pytest.mark.parametrize("limit", [Limit("integ.x", max=1.05, name="x_max"),
                                   Limit("gain.y", max_rate=2.0, name="y_rate")])
def test_a_limit_tripping_mid_chunk_is_judged_as_unfused(tmp_path, limit, policy,
                                                          small_chunks):
    out = []
    for fused in (True, False):
        ex, rec, log = chain(fused=fused, limits=[limit], supervisor=Supervisor(policy),
                             stop=0.2, k=20.0)
        r = Recorder(tmp_path / str(fused), chunk_rows=7)
        ex.add_observer(r)
        res = ex.run()
        out.append((ex, res, read_recording(tmp_path / str(fused)),
                    (tmp_path / str(fused) / "faults.jsonl").read_text()))
    (exf, rf, df, jf), (exu, ru, du, ju) = out
    assert exf._fused
    assert rf.status == ru.status == ("safe_stop" if policy == "abort" else "completed")
    assert rf.faults == ru.faults and len(rf.faults) == 1 and jf == ju
    assert 0 < rf.faults[0]["t"] < 0.2 and rf.faults[0]["t"] * 1e3 % 16 != 0  # mid-chunk
    assert rf.steps == ru.steps and same_bits(df, du)


def test_a_failing_load_fails_the_run_named_with_the_recording_up_to_then(tmp_path,
                                                                           small_chunks):
    ex, rec, log = chain()
    ex.system.component("integ").fail_load_at = 0.05
    r = Recorder(tmp_path, chunk_rows=1000)
    ex.add_observer(r)
    res = ex.run()
    assert ex._fused
    assert res.status == "failed" and res.exit_code == 3
    assert "integ" in res.error and "load failed" in res.error
    # chunks start at 0, 16, 32, 48, 64 ms; the one from 64 ms fails: 64 steps done
    assert res.steps == 64 and res.t_end == 0.064
    df = read_recording(tmp_path)
    assert len(df) == 65 and df["time"].iloc[-1] == 0.064


def test_an_observer_without_a_bulk_path_keeps_the_run_in_python():
    class Plain:
        def start(self, ex):
            pass

        def observe(self, t_ns):
            pass

        def stop(self, result):
            pass
    ex, rec, log = chain()
    ex.add_observer(Plain())
    assert ex.run().status == "completed"
    assert ex._fused is False and "Plain" in ex.fused_reason


def test_a_component_without_a_compiled_step_keeps_the_run_in_python():
    class Py(NativeComponent):
        type_name = "test_py_relay"
        variables = [Real("u", "input", 0.0), Real("y", "output", 0.0)]

        def step(self, t, dt):
            self.y = self.u
    ex, rec, log = chain()
    ex.system.add("py", Py("py"))
    ex2 = Execution(ex.system, stop=0.01)
    assert ex2.run().status == "completed"
    assert ex2._fused is False and "'py' has no compiled step" in ex2.fused_reason


def test_multi_rate_sampled_real_time_and_unrecordable_signals_keep_it_in_python():
    from cosim.master.clock import WallClock
    ex, rec, log = chain()
    ex.step_ns["integ"] = 2 * ex.base_ns
    assert ex.run().status == "completed" and not ex._fused
    assert "multi-rate" in ex.fused_reason
    ex, rec, log = chain()
    ex.observers[0] = MemoryRecorder(["gain.k"])      # a parameter, not a slot
    assert ex.run().status == "completed" and not ex._fused
    assert ex.fused_reason == "recorded signal gain.k is not a Real slot of its compiled step"
    ex, rec, log = chain(stop=0.005)
    ex.clock = WallClock(speed=100.0)
    assert ex.run().status == "completed" and not ex._fused
    assert "real-time" in ex.fused_reason


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_random_chains_fused_equal_python(data):
    """Random systems of sines, gains and integrators (random wiring, gains, order,
    algorithm, chunk size, stop and events): fused and Python agree bit for bit."""
    kinds = data.draw(st.lists(st.sampled_from([Sine, Gain, Integrator]), min_size=1,
                               max_size=6))
    wires = []   # (src index, dst index, gain, offset); gains feed only from earlier ones
    for d, kind in enumerate(kinds):
        if kind is Sine:
            continue
        srcs = [s for s in range(len(kinds)) if s != d and (kind is Integrator or s < d)]
        if srcs and data.draw(st.booleans()):
            g, o = data.draw(st.sampled_from([(1.0, 0.0), (0.5, 0.0), (1.0, -0.1),
                                              (-2.0, 0.3)]))
            wires.append((data.draw(st.sampled_from(srcs)), d, g, o))
    algorithm = data.draw(st.sampled_from(["gauss-seidel", "jacobi"]))
    chunk = data.draw(st.integers(1, 20))
    steps = data.draw(st.integers(1, 60))
    order = data.draw(st.permutations(range(len(kinds))))
    gains = [i for i, k in enumerate(kinds) if k is Gain]
    event = (data.draw(st.sampled_from(gains)), data.draw(st.integers(0, 70)),
             data.draw(st.sampled_from(["set", "add", "ramp"]))) if gains else None
    out = []
    for fused in (True, False):
        log = Log()
        s = System()
        names = [f"c{i}" for i in range(len(kinds))]
        for i, kind in enumerate(kinds):
            s.add(names[i], kind(names[i], log, i + 1, {"k": 1.0 + i} if kind is Gain else {}))
        for src, dst, g, o in wires:
            out_var = "x" if kinds[src] is Integrator else "y"
            s.connect(f"{names[src]}.{out_var}", f"{names[dst]}.u", gain=g, offset=o)
        ex = Execution(s, algorithm, base_step=H, stop=steps * H, fused=fused,
                       order=[names[i] for i in order])
        if event is not None:
            i, at_ms, action = event
            ex.add_event(Event(f"{names[i]}.k", action, 3.0, at=at_ms * 1e-3 + 1e-4,
                               duration=0.005))
        rec = MemoryRecorder()
        ex.add_observer(rec)
        fused_mod.CHUNK, old = chunk, fused_mod.CHUNK
        try:
            res = ex.run()
        finally:
            fused_mod.CHUNK = old
        assert res.status == "completed" and bool(ex._fused) == fused, ex.fused_reason
        out.append((rec.frame(), log.entries()))
    assert out[0][1] == out[1][1]
    assert same_bits(out[0][0], out[1][0])


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_recorders_keep_the_same_rows_and_parts_with_decimation(tmp_path, fmt, small_chunks):
    out = []
    for fused in (True, False):
        ex, rec, log = chain(fused=fused, stop=0.1)
        ex.observers[0] = mem = MemoryRecorder(["integ.x", "src.y"], decimation=3)
        disk = Recorder(tmp_path / str(fused), ["gain.y"], decimation=4, chunk_rows=5,
                        format=fmt)
        ex.add_event(Event("gain.k", "set", 3.0, at=0.0421))     # a Python step between
        ex.add_observer(disk)
        assert ex.run().status == "completed" and bool(ex._fused) == fused
        assert disk.parts == 6                       # 26 rows (0, 4, .., 100 ms) in fives
        out.append((mem.frame(), read_recording(tmp_path / str(fused))))
    assert same_bits(out[0][0], out[1][0]) and len(out[0][0]) == 34     # 0, 3, .., 99 ms
    assert same_bits(out[0][1], out[1][1]) and list(out[0][1]["time"][:3]) == [0, .004, .008]
    if fmt == "csv":
        assert ((tmp_path / "True" / "recording.csv").read_text()
                == (tmp_path / "False" / "recording.csv").read_text())


def test_progress_is_reported_between_chunks(monkeypatch, small_chunks):
    import cosim.master.execution as execution
    ticks = iter(range(10_000))                  # a wall clock one second per reading
    monkeypatch.setattr(execution.time, "perf_counter", lambda: float(next(ticks)))
    ex, rec, log = chain(stop=0.1)
    seen = []
    assert ex.run(progress=seen.append).status == "completed" and ex._fused
    assert seen == [n / 100 for n in (16, 32, 48, 64, 80, 96, 100)]


def test_a_run_resumed_after_until_and_a_trip_between_chunks(small_chunks):
    ex, rec, log = chain(stop=0.1)
    first = ex.run(until=0.05)
    assert first.status == "completed" and first.steps == 50 and ex._fused
    ex.supervisor.trip("estop", "estop", "button")        # as from another thread
    res = ex.run()
    assert res.status == "safe_stop" and res.exit_code == 5 and ex.steps == 50
    assert [f["kind"] for f in res.faults] == ["estop"] and res.faults[0]["t"] == 0.05
    ex2, rec2, log2 = chain(stop=0.05, fused=False)
    ex2.run()
    assert same_bits(rec.frame(), rec2.frame()) and log.entries() == log2.entries()
