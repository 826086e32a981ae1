"""Compiled steps (cstep.h, kernels.CStep): the C function a component hands out steps it
exactly as its own ``do_step``, through load/store, and survives get_state/set_state.

Each case drives two identical instances with the same input sequence: one through its
Python ``do_step`` (the master's path), one as a C executor would - ``load(n)`` once,
then per step the inputs written into the block at ``index`` and ``fn(ctx, block, t, dt)``
called through cffi by address, then ``store()``.  Bits must agree at every step.
"""

import copy
import math
import struct

import numpy as np
import pytest

from cosim.models import kernels
from models_helpers import started

DT = 1e-3


def bits(x):
    return struct.pack("<d", float(x))


def rig_inputs(k):
    """A deterministic input pattern around case 1's operating point (step k)."""
    t = k * DT
    return {"u": 0.02 * math.sin(7.0 * t) + 1e-3 * math.sin(1300.0 * t),
            "T": 4.0 + 0.5 * math.sin(3.0 * t),
            "z_osc": 0.5 + 0.057 * math.sin(4.05 * t), "z_meas": 0.5 + 0.057 * math.sin(4.05 * t),
            "l_w": 0.0815 + 1e-3 * math.sin(2.0 * t), "v_w": 2e-3 * math.cos(2.0 * t),
            "f_meas": 4.0 + 0.5 * math.sin(3.0 * t) + 0.01 * math.sin(900.0 * t),
            "heave": 0.06 * math.sin(4.05 * t), "heave_rate": 0.24 * math.cos(4.05 * t),
            "f": 4.0 + 0.5 * math.sin(3.0 * t),
            "f_ref": 4.0 + 0.5 * math.sin(3.0 * t), "f_fb": 4.0 + 0.45 * math.sin(3.1 * t),
            "enable": 0.0 if 0.1 <= t < 0.15 else 1.0, "u_manual": 0.3,
            "u_ff": 0.2 * math.cos(5.0 * t)}


CASES = [
    ("motor_winch", {"parameter_set": "datasheet", "l_start": 0.0815}, ("u", "T")),
    ("motor_winch", {"parameter_set": "identified", "integrator": "rk4"}, ("u", "T")),
    ("heave_vessel", {"m": 0.0, "k1": 50.0, "x0": 0.8, "y0": 0.3}, ("z_osc", "l_w", "v_w")),
    ("heave_vessel", {"m": 2.0}, ("z_osc", "l_w", "v_w")),
    ("force_observer", {"parameter_set": "datasheet", "m": 0.0, "omega_o": 60.0},
     ("u", "f_meas", "z_meas")),
    ("wave_sine", {"amplitude": 0.057, "period": 1.55, "bias": 0.5, "phase": 0.3}, ()),
    ("lookup_mooring", {"scale": 1.5, "offset": 0.25}, ("heave", "heave_rate")),
    ("force_ring", {"noise_std": 0.02, "quantization": 0.001, "seed": 1, "delay_steps": 5},
     ("f",)),
    ("force_ring", {"noise_std": 0.05, "bias": 0.1, "delay": 0.0034}, ("f",)),
    ("force_controller", {"kp": 7.0, "ki": 0.0, "kd": 0.0}, ("f_ref", "f_fb")),
    ("force_controller", {"kp": 8.0, "ki": 60.0, "kd": 0.02, "tu_filter": 0.004, "u_max": 2.0,
                          "u_start": 0.5}, ("f_ref", "f_fb", "enable", "u_manual", "u_ff")),
]


def outputs_of(comp):
    from cosim.component import Causality
    return [v.name for v in comp.description.variables
            if v.causality in (Causality.OUTPUT, Causality.LOCAL) and isinstance(
                getattr(comp, v.name), float)]


def start(type_name, params, inputs):
    comp = started(type_name, inputs={n: rig_inputs(0)[n] for n in inputs}, **params)
    comp.prepare_step(DT)
    return comp


def step_python(comp, inputs, k0, n):
    rows = []
    for k in range(k0, k0 + n):
        comp.__dict__.update({name: rig_inputs(k + 1)[name] for name in inputs})
        comp.do_step(k * DT, DT)
        rows.append([bits(getattr(comp, o)) for o in outputs_of(comp)])
    return rows


def step_c(comp, cs, inputs, k0, n):
    """Step through the CStep as an executor would: by address, in a second cffi FFI."""
    import cffi
    ffi = cffi.FFI()
    ffi.cdef("typedef void (*cosim_cstep_fn)(void *ctx, double *v, double t, double dt);")
    fn = ffi.cast("cosim_cstep_fn", cs.fn_address)
    ctx = ffi.cast("void *", cs.ctx_address)
    v = ffi.cast("double *", cs.block_address)
    outs = outputs_of(comp)
    rows = []
    cs.load(n)
    for k in range(k0, k0 + n):
        for name in inputs:
            v[cs.index[name]] = rig_inputs(k + 1)[name]
        fn(ctx, v, k * DT, DT)
        rows.append([bits(v[cs.index[o]]) for o in outs])
    cs.store()
    return rows


@pytest.mark.parametrize("type_name, params, inputs", CASES)
def test_cstep_equals_do_step_bit_for_bit(type_name, params, inputs):
    a, b = start(type_name, params, inputs), start(type_name, params, inputs)
    cs = b.compiled_step()
    assert cs is not None and isinstance(cs, kernels.CStep)
    assert set(inputs) <= set(cs.index) and set(outputs_of(b)) <= set(cs.index)
    for k0, n in ((0, 1), (1, 250), (251, 7), (258, 5000)):   # chunks of several sizes
        ra, rb = step_python(a, inputs, k0, n), step_c(b, cs, inputs, k0, n)
        assert ra == rb, f"{type_name}: steps {k0}..{k0 + n} differ"
        assert [bits(getattr(a, o)) for o in outputs_of(a)] == \
            [bits(getattr(b, o)) for o in outputs_of(b)]      # store() left the attributes
    # the Python path continues from what the C steps left, and vice versa
    assert step_python(a, inputs, 5258, 20) == step_python(b, inputs, 5258, 20)


@pytest.mark.parametrize("type_name, params, inputs", CASES)
def test_set_state_restores_exactly_and_keeps_the_cstep(type_name, params, inputs):
    a = start(type_name, params, inputs)
    cs = a.compiled_step()
    addresses = (cs.fn_address, cs.ctx_address, cs.block_address)
    step_python(a, inputs, 0, 50)
    snap = a.get_state()
    first = step_python(a, inputs, 50, 100)
    a.set_state(snap)
    assert step_python(a, inputs, 50, 100) == first           # Python path after rollback
    a.set_state(snap)
    cs2 = a.compiled_step()
    assert (cs2.fn_address, cs2.ctx_address, cs2.block_address) == addresses
    assert step_c(a, cs, inputs, 50, 100) == first            # the old CStep still valid
    b = copy.deepcopy(a)                                      # a deep copy is independent
    assert step_python(a, inputs, 150, 10) == step_python(b, inputs, 150, 10)


def test_wave_sine_is_the_libm_sine_to_the_bit():
    """Oracle: the formula of the model evaluated in Python with math.sin/cos (libm)."""
    amp, period, bias, phase = 0.057, 1.55, 0.5, 0.3
    w = started("wave_sine", amplitude=amp, period=period, bias=bias, phase=phase)
    for k in range(3000):
        w.do_step(k * DT, DT)
        t = k * DT + DT
        om = 2.0 * math.pi / period
        z = bias + amp * math.sin(om * t + phase)
        dz = amp * om * math.cos(om * t + phase)
        assert [bits(v) for v in (w.z, w.dz, w.heave, w.heave_rate)] == \
            [bits(v) for v in (z, dz, bias - z, -dz)]
    w.amplitude = 0.01                        # a tunable set between steps (an event)
    w.do_step(3.0, DT)
    assert w.z == bias + 0.01 * math.sin(2.0 * math.pi / period * (3.0 + DT) + phase)


def test_wave_sine_from_a_file_has_no_compiled_step(tmp_path):
    f = tmp_path / "z.csv"
    f.write_text("time,z\n0,0.5\n1,0.6\n")
    w = started("wave_sine", file=str(f))
    assert w.compiled_step() is None
    w.do_step(0.0, 0.5)
    slope = (0.6 - 0.5) / 1.0
    assert (w.z, w.dz, w.heave) == (0.5 + slope * 0.5, slope, 0.5 - (0.5 + slope * 0.5))


def lookup_oracle(hs, up, down, h, rate, branch, scale, offset):
    """The table lookup of MODELS.md section 6, in Python (bisect_right, linear)."""
    import bisect
    branch = 1.0 if rate > 0.0 else -1.0 if rate < 0.0 else branch
    ys = up if branch > 0 else down
    if h <= hs[0]:
        f = ys[0]
    elif h >= hs[-1]:
        f = ys[-1]
    else:
        i = bisect.bisect_right(hs, h)
        f = ys[i - 1] + (ys[i] - ys[i - 1]) * (h - hs[i - 1]) / (hs[i] - hs[i - 1])
    return branch, scale * f + offset


def test_lookup_mooring_equals_the_python_table_lookup_to_the_bit():
    from cosim.models.mooring import DEFAULT_TABLE, read_table
    hs, up, down = read_table(DEFAULT_TABLE)
    c = started("lookup_mooring", scale=1.5, offset=0.25)
    rng = np.random.default_rng(3)
    grid = list(hs) + [hs[0] - 0.01, hs[-1] + 0.01, 0.0]
    heaves = grid + rng.uniform(hs[0] - 0.02, hs[-1] + 0.02, 2000).tolist()
    rates = rng.choice([-0.2, 0.0, 0.3], len(heaves)).tolist()
    branch = c.branch
    for k, (h, r) in enumerate(zip(heaves, rates)):
        c.heave, c.heave_rate = h, r
        c.do_step(k * DT, DT)
        branch, f = lookup_oracle(hs, up, down, h, r, branch, 1.5, 0.25)
        assert (bits(c.branch), bits(c.f_ref)) == (bits(branch), bits(f)), (h, r)
    c.offset = -1.0                            # tunable, set between steps
    c.do_step(1.0, DT)
    assert c.f_ref == lookup_oracle(hs, up, down, heaves[-1], rates[-1], branch, 1.5, -1.0)[1]


class RingOracle:
    """The force-ring chain of MODELS.md section 7 in Python: numpy noise drawn in blocks
    of 4096, Python's round (half to even, an int), a deque as the delay line."""

    def __init__(self, slope, intercept, noise_std, lsb, bias, seed, n_delay, f0):
        from collections import deque
        self.p = slope, intercept, noise_std, lsb, bias
        self.rng, self.noise = np.random.default_rng(seed), []
        self.buf = deque([self.voltage(f0 + bias)] * n_delay)

    def voltage(self, f):
        slope, intercept, _, lsb, _ = self.p
        u = (f - intercept) / slope
        return lsb * round(u / lsb) if lsb > 0.0 else u

    def step(self, f):
        slope, intercept, noise_std, _, bias = self.p
        f = f + bias
        if noise_std > 0.0:
            if not self.noise:
                self.noise = self.rng.standard_normal(4096).tolist()[::-1]
            f += noise_std * self.noise.pop()
        u = self.voltage(f)
        if self.buf:
            self.buf.append(u)
            u = self.buf.popleft()
        return u, slope * u + intercept


@pytest.mark.parametrize("params, n_delay", [
    ({"noise_std": 0.02, "quantization": 0.001, "seed": 7, "delay_steps": 3}, 3),
    ({"noise_std": 0.02, "quantization": 0.001, "seed": 7, "delay": 0.0034}, 3),
    ({"noise_std": 0.0, "quantization": 0.0}, 0),
])
def test_force_ring_equals_the_python_chain_to_the_bit(params, n_delay):
    r = started("force_ring", inputs={"f": 4.0}, **params)
    o = RingOracle(r.slope, r.intercept, r.noise_std, r.quantization, r.bias,
                   params.get("seed", 0), n_delay, 4.0)
    for k in range(9000):                      # past two noise blocks
        f = rig_inputs(k + 1)["f"]
        r.f = f
        r.do_step(k * DT, DT)
        assert (bits(r.u_meas), bits(r.f_meas)) == tuple(bits(x) for x in o.step(f)), k


def test_force_ring_adc_rounds_half_to_even_and_never_gives_minus_zero():
    r = started("force_ring", slope=1.0, intercept=0.0, quantization=1.0)
    for f, u in ((2.5, 2.0), (3.5, 4.0), (-2.5, -2.0), (-0.4, 0.0), (-0.5, 0.0), (0.49, 0.0)):
        r.f = f
        r.do_step(0.0, DT)
        assert bits(r.u_meas) == bits(u) == bits(1.0 * round(f)), f


class PidOracle:
    """The force_controller's PID (controller.py's equations) in Python."""

    def __init__(self, kp, ki, kd, td, tu, u_max, u_start, f_ref, f_fb, enable, u_manual, u_ff):
        self.kp, self.ki, self.kd, self.td, self.tu, self.lim = kp, ki, kd, td, tu, u_max
        e = f_ref - f_fb
        self.y_prev, self.d = f_fb, 0.0
        self.i = (u_start - kp * e - u_ff) if ki != 0.0 else 0.0
        self.u = self.u_pid = self.clamp(u_start if enable >= 0.5 else u_manual)

    def clamp(self, u):
        lim = self.lim
        return lim if u > lim else -lim if u < -lim else u

    def step(self, f_ref, f_fb, enable, u_manual, u_ff, dt):
        e, tf = f_ref - f_fb, self.td
        self.d = (tf * self.d - self.kd * (f_fb - self.y_prev)) / (tf + dt)
        self.y_prev = f_fb
        if enable < 0.5:
            u = self.clamp(u_manual)
            self.i = u - self.kp * e - self.d - u_ff if self.ki != 0.0 else 0.0
        else:
            i_new = self.i + self.ki * e * dt
            u_raw = self.kp * e + i_new + self.d + u_ff
            u = self.clamp(u_raw)
            if u != u_raw and (u_raw - u) * e > 0.0:
                i_new = self.i
                u = self.clamp(self.kp * e + i_new + self.d + u_ff)
            self.i = i_new
        self.u_pid = u
        self.u = u if self.tu <= 0.0 else (self.tu * self.u + dt * u) / (self.tu + dt)
        return e


@pytest.mark.parametrize("params", [
    {"kp": 7.0, "ki": 0.0, "kd": 0.0},
    {"kp": 8.0, "ki": 60.0, "kd": 0.02, "tu_filter": 0.004, "u_max": 2.0, "u_start": 0.5},
    {"kp": 30.0, "ki": 400.0, "kd": 0.0, "u_max": 1.0},          # saturates: anti-windup
])
def test_force_controller_equals_the_python_pid_to_the_bit(params):
    names = ("f_ref", "f_fb", "enable", "u_manual", "u_ff")
    x0 = rig_inputs(0)
    c = started("force_controller", inputs={n: x0[n] for n in names}, **params)
    o = PidOracle(c.kp, c.ki, c.kd, c.td_filter, c.tu_filter, c.u_max, c.u_start,
                  *(x0[n] for n in names))
    assert (bits(c.u), bits(c.integral)) == (bits(o.u), bits(o.i))
    saturated = 0
    for k in range(3000):
        x = rig_inputs(k + 1)
        c.__dict__.update({n: x[n] for n in names})
        c.do_step(k * DT, DT)
        e = o.step(*(x[n] for n in names), DT)
        saturated += abs(o.u_pid) == c.u_max
        assert [bits(v) for v in (c.e, c.u, c.u_pid, c.integral, c.d_term)] == \
            [bits(v) for v in (e, o.u, o.u_pid, o.i, o.d)], k
    if params["kp"] == 30.0:
        assert saturated > 100
    c.enter_safe_state()                       # the safe state is seen by the next step
    o.u = o.u_pid = o.i = 0.0
    c.do_step(3.0, DT)
    o.step(*(x[n] for n in names), DT)        # the inputs are still the last step's
    assert [bits(v) for v in (c.u, c.u_pid, c.integral)] == \
        [bits(v) for v in (o.u, o.u_pid, o.i)]


# --- whole scenarios: the light kernels against their Python oracles -----------------
# Subclasses of the four light types whose step is the Python oracle above (the former
# pure-Python components' arithmetic); a scenario run with them must record the same
# bits as with the C kernels.

from cosim.models.controller import ForceController   # noqa: E402
from cosim.models.mooring import LookupMooring        # noqa: E402
from cosim.models.sensor import ForceRing             # noqa: E402
from cosim.models.wave import WaveSine                # noqa: E402
from cosim.registry import register                   # noqa: E402


class _Oracle:
    compiled_step = None
    _block = None

    def do_step(self, t, dt):
        self.oracle_step(t, dt)
        self.time = t + dt

    def set_state(self, state):
        self.__dict__.update(copy.deepcopy(state))


@register
class OracleWave(_Oracle, WaveSine):
    type_name = "test_oracle_wave_sine"

    def initialize(self):
        self.oracle_step(self.time, 0.0)

    def oracle_step(self, t, dt):
        t = t + dt if dt else t
        w = 2.0 * math.pi / self.period
        arg = w * t + self.phase
        self.z, self.dz = self.bias + self.amplitude * math.sin(arg), \
            self.amplitude * w * math.cos(arg)
        self.heave, self.heave_rate = self.bias - self.z, -self.dz


@register
class OracleMooring(_Oracle, LookupMooring):
    type_name = "test_oracle_lookup_mooring"

    def initialize(self):
        self.branch = 1.0 if self.heave_rate >= 0.0 else -1.0
        self.oracle_step(0.0, 0.0)

    def oracle_step(self, t, dt):
        self.branch, self.f_ref = lookup_oracle(self._h, self._up, self._down, self.heave,
                                                self.heave_rate, self.branch, self.scale,
                                                self.offset)


@register
class OracleRing(_Oracle, ForceRing):
    type_name = "test_oracle_force_ring"

    def initialize(self):
        self.check_parameters()
        self._o = None
        self.u_meas = RingOracle(self.slope, self.intercept, 0.0, self.quantization, 0.0, 0,
                                 0, 0.0).voltage(self.f + self.bias)
        self.f_meas = self.slope * self.u_meas + self.intercept

    def prepare_step(self, dt):
        pass

    def oracle_step(self, t, dt):
        if self._o is None:
            n = self.delay_steps or int(round(self.delay / dt))
            self._o = RingOracle(self.slope, self.intercept, self.noise_std,
                                 self.quantization, 0.0, self.seed, n, 0.0)
            self._o.buf.clear()
            self._o.buf.extend([self.u_meas] * n)
        self._o.p = self._o.p[:4] + (self.bias,)         # bias is tunable
        self.u_meas, self.f_meas = self._o.step(self.f)


@register
class OracleController(_Oracle, ForceController):
    type_name = "test_oracle_force_controller"

    def initialize(self):
        self._o = PidOracle(self.kp, self.ki, self.kd, self.td_filter, self.tu_filter,
                            self.u_max, self.u_start, self.f_ref, self.f_fb, self.enable,
                            self.u_manual, self.u_ff)
        self._publish(self.f_ref - self.f_fb)

    def _publish(self, e):
        o = self._o
        self.e, self.u, self.u_pid, self.integral, self.d_term = e, o.u, o.u_pid, o.i, o.d

    def oracle_step(self, t, dt):
        o = self._o
        o.kp, o.ki, o.kd = self.kp, self.ki, self.kd                # tunable
        o.u, o.i = self.u, self.integral                            # safe state may set them
        self._publish(o.step(self.f_ref, self.f_fb, self.enable, self.u_manual, self.u_ff, dt))


ORACLES = {"wave_sine": "test_oracle_wave_sine", "lookup_mooring": "test_oracle_lookup_mooring",
           "force_ring": "test_oracle_force_ring",
           "force_controller": "test_oracle_force_controller"}


def record(path, seconds, oracle):
    from pathlib import Path
    from cosim.observers import MemoryRecorder
    from cosim.scenario.builder import build
    from cosim.scenario.loader import load
    sc, src = load(Path(__file__).resolve().parents[2] / "scenarios" / path)
    sc.stop = sc.start + seconds
    if oracle:
        for spec in sc.components.values():
            spec.type = ORACLES.get(spec.type, spec.type)
    ex = build(sc, src)
    kinds = {type(e.component).__name__ for e in ex.system.entries.values()}
    assert {"OracleWave", "OracleRing", "OracleController"} <= kinds if oracle else \
        not any(k.startswith("Oracle") for k in kinds)
    rec = MemoryRecorder(None)
    ex.add_observer(rec)
    assert ex.run().status == "completed"
    return rec.frame()


@pytest.mark.parametrize("path, seconds", [("case1_lookup.yaml", 6.0),
                                           ("case1_bias_step.yaml", 12.0),
                                           ("case2_mass.yaml", 3.0)])
def test_scenario_records_the_same_bits_as_with_the_python_oracles(path, seconds):
    a, b = record(path, seconds, False), record(path, seconds, True)
    assert list(a.columns) == list(b.columns) and len(a) == int(round(seconds / DT)) + 1
    differ = [c for c in a.columns if a[c].to_numpy().tobytes() != b[c].to_numpy().tobytes()]
    assert not differ
