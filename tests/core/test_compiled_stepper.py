"""The compiled (generated straight-line) steppers against the generic loops.

Oracle: the generic Jacobi / Gauss-Seidel stepper (``Execution.compiled = False``)
on the same system; recordings must be bit-identical, failures attributed alike.
"""

import numpy as np
import pytest

import oscillators as osc
from cosim.component import Boolean, Integer, NativeComponent, Real
from cosim.master import Execution, System
from cosim.models.rig import rig_system
from cosim.observers import MemoryRecorder

ALGS = ["jacobi", "gauss-seidel"]


def record(build, algorithm, compiled, stop=0.5):
    system = build()
    ex = Execution(system, algorithm, base_step=0.001, stop=stop)
    ex.compiled = compiled
    rec = MemoryRecorder()
    ex.add_observer(rec)
    result = ex.run()
    return result, rec.frame(), ex


def assert_same(build, algorithm, stop=0.5):
    r0, f0, _ = record(build, algorithm, False, stop)
    r1, f1, ex = record(build, algorithm, True, stop)
    assert (r0.status, r0.steps, r0.error) == (r1.status, r1.steps, r1.error)
    assert list(f0.columns) == list(f1.columns)
    assert list(f0.dtypes) == list(f1.dtypes)
    assert [list(map(type, f0[c])) for c in f0] == [list(map(type, f1[c])) for c in f1]
    a, b = f0.to_numpy(dtype=np.float64), f1.to_numpy(dtype=np.float64)
    assert a.shape == b.shape and a.shape[0] > 1
    # bit-identical, NaN where NaN, sign of zero included
    assert a.tobytes() == b.tobytes()
    return ex._step.source


@pytest.mark.parametrize("algorithm", ALGS)
def test_rig_bit_identical(algorithm):
    source = assert_same(rig_system, algorithm)
    assert "D" in source and "W" not in source   # all native: dict-to-dict copies only


@pytest.mark.parametrize("algorithm", ALGS)
def test_oscillators_bit_identical(algorithm):
    def build():
        ex, _ = osc.build(algorithm, 0.001, stop=1.0)
        return ex.system
    assert_same(build, algorithm)


class Source(NativeComponent):
    type_name = "test_cs_source"
    variables = [Real("y", "output", 0.0), Integer("count", "output", 0),
                 Boolean("odd", "output", False), Real("neg", "output", -0.0)]

    def step(self, t, dt):
        self.y = np.sin(7.0 * t) + 0.25
        self.count += 1
        self.odd = bool(self.count % 2)
        self.neg = -0.0 if self.count % 3 else -1.5


class Sink(NativeComponent):
    type_name = "test_cs_sink"
    variables = [Real("a", "input", 0.0), Real("b", "input", 0.0), Integer("n", "input", 0),
                 Boolean("flag", "input", False), Real("z", "input", 0.0), Real("c", "input", 0.0),
                 Real("acc", "output", 0.0), Real("echo", "output", 0.0)]

    def step(self, t, dt):
        self.acc += self.a * dt - self.b + self.n * (2.0 if self.flag else 1.0)
        self.echo = self.z + self.c


class PropertyOut(NativeComponent):
    """An output behind a property: the compiled plan must go through the reader."""
    type_name = "test_cs_property"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0)]

    @property
    def y(self):
        return 2.0 * self._half

    @y.setter
    def y(self, value):
        self._half = value / 2.0

    def step(self, t, dt):
        self._half += self.u * dt


class Opaque(NativeComponent):
    """Own reader/writer (e.g. a wrapped library): no value store."""
    type_name = "test_cs_opaque"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0)]
    calls = 0

    def reader(self, vtype, vrs):
        inner = super().reader(vtype, vrs)

        def read():
            Opaque.calls += 1
            return inner()
        return read

    def writer(self, vtype, vrs):
        return super().writer(vtype, vrs)

    def step(self, t, dt):
        self.y = 0.5 * self.y + self.u


def system_of(classes: dict, connections: list) -> System:
    """Components {name: class} and connections (src, dst[, gain[, offset]])."""
    s = System()
    for name, cls in classes.items():
        s.add(name, cls(name))
    for c in connections:
        s.connect(*c)
    return s


def mixed():
    return system_of({"src": Source, "op": Opaque, "snk": Sink, "prop": PropertyOut}, [
        ("src.y", "snk.a", 3.0, -0.5),
        ("op.y", "snk.b"),                    # group with a gain: v * 1 + 0 as generic
        ("src.count", "snk.n"), ("src.odd", "snk.flag"),
        ("src.neg", "snk.z"),                 # -0.0 * 1 + 0 = +0.0 in both paths
        ("snk.acc", "op.u"),                  # feedback, through a writer
        ("src.y", "prop.u"),
        ("prop.y", "snk.c"),                  # read through the property
    ])


@pytest.mark.parametrize("algorithm", ALGS)
def test_mixed_types_gains_and_fallbacks_bit_identical(algorithm):
    Opaque.calls = 0
    source = assert_same(mixed, algorithm)
    assert Opaque.calls > 0                  # the opaque source is read through its reader
    assert "R" in source and "D" in source
    assert "['c'] = C[" in source            # prop.y, behind a property, from the cache
    _, frame, ex = record(mixed, algorithm, True)
    assert frame["prop.y"].abs().max() > 0 and frame["snk.echo"].abs().max() > 0


@pytest.mark.parametrize("algorithm", ALGS)
def test_rig_with_an_fmu_bit_identical(algorithm, tmp_path_factory):
    build = pytest.importorskip("cosim.fmi.build")
    from cosim.fmi import FmuComponent
    path = build.build_fmu(build.FMU_SRC / "heave_vessel", tmp_path_factory.mktemp("fmu"))

    def system():
        s = rig_system()
        fmu = FmuComponent(str(path), "vessel", {})
        s.entries["vessel"].component = fmu
        fmu.name = "vessel"
        return s
    source = assert_same(system, algorithm, stop=0.2)
    assert "R" in source and "W" in source   # the FMU goes through its reader and writer


class Fails(NativeComponent):
    type_name = "test_cs_fails"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0)]

    def step(self, t, dt):
        if t >= 0.0045:
            raise ValueError("boom")
        self.y = self.u + 1.0


class BadWriter(Opaque):
    type_name = "test_cs_badwriter"

    def writer(self, vtype, vrs):
        inner = super().writer(vtype, vrs)

        def write(values):
            if values[0] > 3.5:
                raise OverflowError("writer refused")
            inner(values)
        return write


@pytest.mark.parametrize("algorithm", ALGS)
def test_failures_attributed_like_the_generic_path(algorithm):
    def build():
        return system_of({"a": Fails, "b": Fails}, [("a.y", "b.u"), ("b.y", "a.u")])
    r0, f0, _ = record(build, algorithm, False)
    r1, f1, _ = record(build, algorithm, True)
    assert r1.status == "failed" and r1.exit_code == 3
    assert "component 'a'" in r1.error and "boom" in r1.error and "t = 0.005 s" in r1.error
    assert (r0.error, r0.steps) == (r1.error, r1.steps)
    assert f0.to_numpy(dtype=np.float64).tobytes() == f1.to_numpy(dtype=np.float64).tobytes()


@pytest.mark.parametrize("algorithm", ALGS)
def test_a_failing_writer_propagates_unchanged(algorithm):
    def build():
        return system_of({"src": Source, "w": BadWriter}, [("src.y", "w.u", 20.0)])
    for compiled in (False, True):    # not a component failure: a bug, raised as is
        with pytest.raises(OverflowError, match="writer refused"):
            record(build, algorithm, compiled)


@pytest.mark.parametrize("algorithm", ALGS)
@pytest.mark.parametrize("extrapolation", ["none", "linear"])
@pytest.mark.parametrize("steps", [(None, None), (0.002, 0.006), (0.004, 0.001)])
def test_multirate_and_extrapolation_bit_identical(algorithm, extrapolation, steps):
    frames, sources = [], []
    for compiled in (False, True):
        ex, rec = osc.build(algorithm, 0.001, stop=0.3, steps=steps,
                            extrapolation=extrapolation)
        ex.compiled = compiled
        assert ex.run().status == "completed"
        frames.append(rec.frame().to_numpy())
        sources.append(getattr(ex._step, "source", None))
    assert frames[0].shape == frames[1].shape and frames[0].shape[0] == 301
    assert frames[0].tobytes() == frames[1].tobytes()
    assert sources[0] is None and "O0.do_step(t, DT0)" in sources[1]
    if steps[1] == 0.006:
        assert "if not n % K1:" in sources[1]


@pytest.mark.parametrize("algorithm", ALGS)
@pytest.mark.parametrize("delays", [(0.0, 0.0), ("sample", 0.003), (0.004, "sample")])
def test_sampled_rig_bit_identical(algorithm, delays):
    # observer and controller sampled at 10 / 5 ms (computation delays as given), the
    # ring a slower causal component, the wave at the base rate; held and linear inputs
    def build():
        s = rig_system()
        for (name, step), delay in zip((("observer", 0.01), ("ctrl", 0.005)), delays):
            e = s.entries[name]
            e.step, e.sampled, e.computation_delay = step, True, delay
        s.entries["ring"].step = 0.003
        return s
    for extrapolation in ("none", "linear"):
        frames, sources = both_steppers(build, algorithm, extrapolation)
        assert frames[0].shape == frames[1].shape and frames[0].shape[0] == 301
        assert frames[0].tobytes() == frames[1].tobytes()
        assert ("PEND[" in sources[1]) == (delays != (0.0, 0.0))


def both_steppers(build, algorithm, extrapolation):
    """Recordings (float arrays) and stepper sources of 0.3 s, generic then compiled."""
    frames, sources = [], []
    for compiled in (False, True):
        ex = Execution(build(), algorithm, base_step=0.001, stop=0.3,
                       extrapolation=extrapolation)
        ex.compiled = compiled
        rec = MemoryRecorder()
        ex.add_observer(rec)
        assert ex.run().status == "completed"
        frames.append(rec.frame().to_numpy(dtype=np.float64))
        sources.append(getattr(ex._step, "source", None))
    return frames, sources


@pytest.mark.parametrize("algorithm", ALGS)
def test_multirate_rig_with_extrapolation_bit_identical(algorithm):
    def build():
        s = rig_system()
        for name, step in (("ctrl", 0.002), ("ring", 0.003), ("wave", 0.005)):
            s.entries[name].step = step
        return s
    for extrapolation in ("none", "linear"):
        frames, _ = both_steppers(build, algorithm, extrapolation)
        assert frames[0].tobytes() == frames[1].tobytes(), extrapolation


@pytest.mark.parametrize("name,until", [("case1_steps", 8.05), ("case2_mass", 1.0),
                                        ("case1_100hz", 8.05), ("case2_100hz", 1.0)])
def test_scenarios_record_bit_identical(name, until, tmp_path, monkeypatch):
    """Whole scenarios through both steppers (noise, lookup tables, an event at 8 s)."""
    from pathlib import Path
    from cosim.scenario import run_scenario
    path = Path(__file__).resolve().parents[2] / "scenarios" / f"{name}.yaml"
    frames = []
    for compiled in (False, True):
        monkeypatch.setattr(Execution, "compiled", compiled)
        mem = MemoryRecorder()
        s = run_scenario(path, tmp_path / str(compiled), until=until, plot=False,
                         observers=(mem,))
        assert s["status"] == "completed", s["error"]
        frames.append(mem.frame())
    a, b = frames
    assert list(a.columns) == list(b.columns) and len(a) == len(b) > 1000
    assert a.to_numpy().tobytes() == b.to_numpy().tobytes()


class Overlapped(NativeComponent):
    """Steps in two halves like a remote component; logs the calls of every instance."""
    type_name = "test_cs_overlapped"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0)]
    log: list = []

    def do_step_begin(self, t, dt):
        Overlapped.log.append(("begin", self.name))
        self._pending = (t, dt)

    def do_step_end(self):
        Overlapped.log.append(("end", self.name))
        t, dt = self._pending
        if t >= 0.0025 and self.name == "r2":
            raise RuntimeError("lost")
        self.do_step(t, dt)

    def step(self, t, dt):
        self.y = 0.5 * self.u + t


class Logged(Fails):
    type_name = "test_cs_logged"

    def step(self, t, dt):
        Overlapped.log.append(("step", self.name))
        self.y = self.u - 1.0


def test_jacobi_puts_every_concurrent_step_in_flight_first():
    def build():
        return system_of({"a": Logged, "r1": Overlapped, "b": Logged, "r2": Overlapped},
                         [("a.y", "r1.u"), ("r1.y", "b.u"), ("b.y", "r2.u"), ("r2.y", "a.u")])
    logs, frames = [], []
    for compiled in (False, True):
        Overlapped.log = []
        r, f, _ = record(build, "jacobi", compiled, stop=0.01)
        assert r.status == "failed" and "component 'r2'" in r.error and "lost" in r.error
        logs.append(Overlapped.log[:6])
        frames.append(f.to_numpy())
    assert logs[0] == [("step", "a"), ("begin", "r1"), ("step", "b"), ("begin", "r2"),
                       ("end", "r1"), ("end", "r2")]          # generic: component order
    assert logs[1] == [("begin", "r1"), ("begin", "r2"), ("step", "a"), ("step", "b"),
                       ("end", "r1"), ("end", "r2")]
    assert frames[0].tobytes() == frames[1].tobytes() and len(frames[0]) == 4  # t = 0..3 ms
