"""Tiny loops for the delay tests: a run helper and a two-part hybrid loop.

The hybrid loop: a numerical heave body (mass m, hydrostatic spring k, damper c, wave
force from a multisine) is coupled to a "physical" mooring (spring k_m, damper c_m)
through an actuator that delivers the body's motion ``delay`` late.  The force the
mooring returns, F = -(k_m x_a + c_m v_a), uses the delivered motion (x_a, v_a).
"""

from pathlib import Path

import numpy as np
from scipy.linalg import expm

from cosim import registry
from cosim.component import NativeComponent, Real
from cosim.master import Execution, System
from cosim.observers import MemoryRecorder

ROOT = Path(__file__).resolve().parents[2]


def run(system, variables, h=1e-3, stop=10.0, order=None):
    ex = Execution(system, "gauss-seidel", base_step=h, stop=stop, order=order)
    rec = MemoryRecorder(variables)
    ex.add_observer(rec)
    ex.run()
    return rec.frame()


def delayed_signal_system(delay, h_ref=("multisine", {"period": 20.0, "f_min": 0.1,
                                                      "f_max": 5.0, "count": 12, "seed": 3}),
                          estimator=None):
    """ref -> pure_delay -> estimator.meas, ref -> estimator.ref."""
    s = System()
    s.add("ref", registry.create(h_ref[0], "ref", h_ref[1]))
    s.add("line", registry.create("pure_delay", "line", {"delay": delay}))
    s.add("est", registry.create("delay_estimator", "est", estimator or {}))
    s.connect("ref.y", "line.u")
    s.connect("ref.y", "est.ref")
    s.connect("line.y", "est.meas")
    return s


class HeaveBody(NativeComponent):
    """m x'' + c x' + k x = f_wave + f_moor, stepped exactly for inputs held over the step
    (matrix exponential of the linear system)."""
    type_name = "test_heave_body"
    variables = [Real("m", "parameter", 10.0, "kg"), Real("k", "parameter", 400.0, "N/m"),
                 Real("c", "parameter", 4.0, "N.s/m"),
                 Real("f_wave", "input", 0.0, "N"), Real("f_moor", "input", 0.0, "N"),
                 Real("x", "output", 0.0, "m"), Real("v", "output", 0.0, "m/s")]

    def step(self, t, dt):
        if getattr(self, "_dt", None) != dt:
            a = np.array([[0.0, 1.0], [-self.k / self.m, -self.c / self.m]])
            self._phi = expm(a * dt)
            self._gam = np.linalg.solve(a, self._phi - np.eye(2)) @ np.array([0.0, 1.0 / self.m])
            self._dt = dt
        s = self._phi @ np.array([self.x, self.v]) + self._gam * (self.f_wave + self.f_moor)
        self.x, self.v = float(s[0]), float(s[1])


class SpringDamper(NativeComponent):
    """F = -(k x + c v) [N] (direct feed-through)."""
    type_name = "test_spring_damper"
    variables = [Real("k", "parameter", 100.0, "N/m"), Real("c", "parameter", 20.0, "N.s/m"),
                 Real("x", "input", 0.0, "m"), Real("v", "input", 0.0, "m/s"),
                 Real("F", "output", 0.0, "N", depends_on=("x", "v"))]

    def initialize(self):
        self.F = -(self.k * self.x + self.c * self.v)

    def step(self, t, dt):
        self.initialize()


def hybrid_system(delay=0.0, predictor=None, adaptive_estimator=None, seed=7, moor=None,
                  monitor=None, model=None):
    """The hybrid loop; ``predictor``: poly_predictor parameters (None: no compensation);
    ``model``: model_predictor parameters instead (the body's m, c, k by default; its
    force input is wave.y + moor.F, the total force on the body);
    ``adaptive_estimator``: delay_estimator parameters (motion sent vs delivered),
    feeding the predictor's tau if there is one;
    ``moor``: SpringDamper parameters; ``monitor``: energy_monitor parameters (it
    compares moor.F with ``ref_moor``, the same mooring on the undelayed motion)."""
    s = System()
    s.add("wave", registry.create("multisine", "wave", {
        "period": 40.0, "f_min": 0.3, "f_max": 1.5, "count": 8, "amplitude": 2.0, "seed": seed}))
    s.add("body", HeaveBody("body"))
    s.add("moor", SpringDamper("moor", moor))
    s.connect("wave.y", "body.f_wave")
    s.connect("moor.F", "body.f_moor")
    x, v = "body.x", "body.v"
    if predictor is not None:
        s.add("pred", registry.create("poly_predictor", "pred", predictor))
    elif model is not None:
        body = s.entries["body"].component
        s.add("pred", registry.create("model_predictor", "pred",
                                      {"m": body.m, "c": body.c, "k": body.k, **model}))
        s.add("fsum", registry.create("sum", "fsum", {}))
        s.connect("wave.y", "fsum.u1")
        s.connect("moor.F", "fsum.u2")
        s.connect("fsum.y", "pred.f")
    if "pred" in s.entries:
        s.connect(x, "pred.x")
        s.connect(v, "pred.v")
        x, v = "pred.x_pred", "pred.v_pred"
    s.add("act_x", registry.create("pure_delay", "act_x", {"delay": delay}))
    s.add("act_v", registry.create("pure_delay", "act_v", {"delay": delay}))
    s.connect(x, "act_x.u")
    s.connect(v, "act_v.u")
    s.connect("act_x.y", "moor.x")
    s.connect("act_v.y", "moor.v")
    if adaptive_estimator is not None:
        s.add("est", registry.create("delay_estimator", "est", adaptive_estimator))
        s.connect(x, "est.ref")
        s.connect("act_x.y", "est.meas")
        if "pred" in s.entries:
            s.connect("est.delay", "pred.tau")
    if monitor is not None:
        s.add("ref_moor", SpringDamper("ref_moor", moor))
        s.add("mon", registry.create("energy_monitor", "mon", monitor))
        s.connect("body.x", "ref_moor.x")
        s.connect("body.v", "ref_moor.v")
        s.connect("moor.F", "mon.f_meas")
        s.connect("ref_moor.F", "mon.f_ref")
        s.connect("body.v", "mon.v")
    return s


HYBRID_ORDER = ["wave", "body", "fsum", "pred", "act_x", "act_v", "moor", "est", "ref_moor", "mon"]


def hybrid_order(system):
    return [n for n in HYBRID_ORDER if n in system.entries]
