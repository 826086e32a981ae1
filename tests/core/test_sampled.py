"""Sampled-data components (sample-and-hold, computation delay) against the z domain.

Oracle: a first-order plant x' = -a x + b u (stepped exactly for a held u) under a
discrete proportional controller u[n] = kp (r - x[n - d]) at sample time T has the
closed-form response of its z-domain closed loop (Phi = exp(-a T),
Gamma = (1 - Phi) b / a):
  d = 0: x[n] = x_inf + (x0 - x_inf) lam^n,          lam = Phi - Gamma kp
  d = 1: x[n] = x_inf + A z1^n + B z2^n,  z1, z2 the roots of z^2 - Phi z + Gamma kp,
         x[0] = x0, x[1] = Phi x0 + Gamma u_start (u before the first sample)
and between samples x(nT + s) = exp(-a s) x[n] + (1 - exp(-a s)) b / a u_held.
"""

import numpy as np
import pytest

from cosim.component import NativeComponent, Real
from cosim.errors import UserError
from cosim.master import Execution, System
from cosim.observers import MemoryRecorder

A, B, KP, R, X0 = 5.0, 2.0, 20.0, 1.0, 0.2
H, K = 0.001, 10
T = K * H


class Plant(NativeComponent):
    type_name = "test_sd_plant"
    variables = [Real("u", "input", 0.0), Real("x", "output", X0)]

    def step(self, t, dt):
        e = np.exp(-A * dt)
        self.x = e * self.x + (1.0 - e) * B / A * self.u


class PCtrl(NativeComponent):
    """u = kp (r - y), computed in its step (feed-through: u depends on y)."""
    type_name = "test_sd_pctrl"
    variables = [Real("y", "input", 0.0), Real("u", "output", 0.0, depends_on=("y",)),
                 Real("steps", "output", 0.0)]

    def step(self, t, dt):
        self.u = KP * (R - self.y)
        self.steps += 1


class PCtrlAtInputs(PCtrl):
    """The same controller the FMI way: u follows y as soon as y is set."""
    type_name = "test_sd_pctrl_fmi"
    feedthrough_at_inputs = True

    def writer(self, vtype, vrs):
        set_y = super().writer(vtype, vrs)

        def write(values):
            set_y(values)
            self.u = KP * (R - self.y)
        return write

    def step(self, t, dt):
        self.steps += 1


def run(algorithm="gauss-seidel", order=("plant", "ctrl"), sampled=True, delay=0.0,
        compiled=True, ctrl=PCtrl, k=K, stop=0.4, extrapolation="none",
        ports=("y", "u"), feed=(1.0, 0.0)):
    """The loop; ``ctrl(name)`` makes the controller, ``ports`` its input and output,
    ``feed`` the gain and offset of the connection into it."""
    s = System()
    s.add("plant", Plant("plant"))
    s.add("ctrl", ctrl("ctrl"), step=k * H, sampled=sampled, computation_delay=delay)
    s.connect("plant.x", f"ctrl.{ports[0]}", *feed)
    s.connect(f"ctrl.{ports[1]}", "plant.u")
    ex = Execution(s, algorithm, base_step=H, stop=stop, order=list(order),
                   extrapolation=extrapolation)
    ex.compiled = compiled
    rec = MemoryRecorder(["plant.x"])
    ex.add_observer(rec)
    assert ex.run().status == "completed"
    f = rec.frame()
    return f["time"].to_numpy(), f["plant.x"].to_numpy()


def closed_form(times, delay_samples, u_start=0.0):
    phi = np.exp(-A * T)
    gam = (1.0 - phi) * B / A
    x_inf = gam * KP * R / (1.0 - phi + gam * KP)
    n = np.arange(int(round(times[-1] / T)) + 2)
    if delay_samples == 0:
        xs = x_inf + (X0 - x_inf) * (phi - gam * KP) ** n
        us = KP * (R - xs)
    else:
        z1, z2 = np.roots([1.0, -phi, gam * KP]).astype(complex)
        e0, e1 = X0 - x_inf, phi * X0 + gam * u_start - x_inf
        b = (e1 - z1 * e0) / (z2 - z1)
        xs = (x_inf + (e0 - b) * z1 ** n + b * z2 ** n).real
        us = np.concatenate([[u_start], KP * (R - xs[:-1])])
    idx = np.round(times / H).astype(int)
    ns, js = idx // K, idx % K
    e = np.exp(-A * js * H)
    return e * xs[ns] + (1.0 - e) * B / A * us[ns]


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("order", [("plant", "ctrl"), ("ctrl", "plant")])
@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_zero_delay_reproduces_the_z_domain_response(algorithm, order, compiled):
    t, x = run(algorithm, order, delay=0.0, compiled=compiled)
    assert len(t) == 401
    np.testing.assert_allclose(x, closed_form(t, 0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("order", [("plant", "ctrl"), ("ctrl", "plant")])
@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_one_sample_delay_reproduces_the_delayed_z_domain_response(algorithm, order, compiled):
    t, x = run(algorithm, order, delay="sample", compiled=compiled)
    np.testing.assert_allclose(x, closed_form(t, 1), rtol=0, atol=1e-12)
    t2, x2 = run(algorithm, order, delay=T, compiled=compiled)     # the same, as a time
    assert x2.tobytes() == x.tobytes()


@pytest.mark.parametrize("ctrl", [PCtrl, PCtrlAtInputs])
def test_a_wrongly_present_delay_differs(ctrl):
    t, x = run(delay="sample", ctrl=ctrl)
    assert np.max(np.abs(x - closed_form(t, 0))) > 0.05
    t, x = run(delay=0.0, ctrl=ctrl)
    assert np.max(np.abs(x - closed_form(t, 1))) > 0.05
    np.testing.assert_allclose(x, closed_form(t, 0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_feedthrough_at_inputs_is_read_before_the_step(algorithm):
    # an FMI-like controller (output follows its input when set) gives the same loop
    for delay, d in ((0.0, 0), ("sample", 1)):
        for compiled in (True, False):
            t, x = run(algorithm, delay=delay, ctrl=PCtrlAtInputs, compiled=compiled)
            np.testing.assert_allclose(x, closed_form(t, d), rtol=0, atol=1e-12)


def test_an_exported_fmu_controller_is_read_after_its_step(tmp_path):
    # cosim's exported FMUs (pythonfmu) compute outputs in doStep only: read after it
    export = pytest.importorskip("cosim.fmi.export")
    from cosim.fmi import FmuComponent
    path = export.export_fmu("gain", tmp_path / "gain.fmu")
    made = []

    def ctrl(name):   # u = KP (R - x): the gain block behind a connection -x + R
        made.append(FmuComponent(path, name, {"k": KP}))
        return made[-1]
    for delay, d in ((0.0, 0), ("sample", 1)):
        t, x = run(delay=delay, ctrl=ctrl, ports=("u", "y"), feed=(-1.0, R), stop=0.2)
        # its output follows its input at initialization: u before the first sample
        np.testing.assert_allclose(x, closed_form(t, d, KP * (R - X0)), rtol=0, atol=1e-12)
    assert made and not any(c.feedthrough_at_inputs for c in made)


def test_the_causal_default_is_one_sample_of_delay():
    # today's multi-rate publish (not sampled), controller first in the order
    for algorithm in ("jacobi", "gauss-seidel"):
        t, x = run(algorithm, ("ctrl", "plant"), sampled=False)
        np.testing.assert_allclose(x, closed_form(t, 1), rtol=0, atol=1e-12)


def test_fixed_delay_matches_the_modified_z_transform():
    # delay D = m h, 0 < m < K: u[n] applies from nT + D; at the samples
    # x[n+1] = Phi x[n] + Ga u[n-1] + Gb u[n] (modified z-transform), u[-1] = 0
    m = 3
    t, x = run(delay=m * H)
    d = T - m * H
    ga = np.exp(-A * d) * (1 - np.exp(-A * m * H)) * B / A
    gb = (1 - np.exp(-A * d)) * B / A
    xs, u_prev = [X0], 0.0
    for _ in range(int(round(0.4 / T))):
        u = KP * (R - xs[-1])
        xs.append(np.exp(-A * T) * xs[-1] + ga * u_prev + gb * u)
        u_prev = u
    at_samples = x[::K]
    np.testing.assert_allclose(at_samples, xs, rtol=0, atol=1e-12)
    assert np.max(np.abs(x - closed_form(t, 0))) > 0.01     # not the zero-delay loop
    for compiled in (False,):
        assert run(delay=m * H, compiled=compiled)[1].tobytes() == x.tobytes()


def test_linear_extrapolation_does_not_touch_sampled_outputs():
    t, x = run(extrapolation="linear")
    np.testing.assert_allclose(x, closed_form(t, 0), rtol=0, atol=1e-12)


def test_sample_and_hold_error_converges_at_first_order():
    # against the single-rate 1 kHz loop (itself a hold of h), the error of a T = k h
    # sample-and-hold controller is first order in the hold's excess T - h
    _, ref = run(k=1, stop=0.36)
    errs = []
    ks = (2, 3, 5, 9)
    for k in ks:
        _, x = run(k=k, stop=0.36)
        errs.append(np.max(np.abs(x - ref)))
    order = np.polyfit(np.log([(k - 1) * H for k in ks]), np.log(errs), 1)[0]
    assert 0.9 < order < 1.15, (errs, order)
    assert all(e1 < e2 for e1, e2 in zip(errs, errs[1:]))


@pytest.mark.parametrize("kwargs, text", [
    ({"computation_delay": 0.0015}, "multiple of base_step"),
    ({"computation_delay": 0.02}, "at most its step"),
])
def test_bad_delay_is_a_located_error(kwargs, text):
    s = System()
    s.add("plant", Plant("plant"))
    s.add("ctrl", PCtrl("ctrl"), step=T, sampled=True, **kwargs)
    with pytest.raises(UserError, match=text):
        Execution(s, base_step=H, stop=0.1)


@pytest.mark.parametrize("kwargs", [{"computation_delay": -0.001, "sampled": True},
                                    {"computation_delay": float("nan"), "sampled": True},
                                    {"computation_delay": "one", "sampled": True},
                                    {"computation_delay": 0.001}])
def test_bad_delay_rejected_when_added(kwargs):
    with pytest.raises(UserError, match="ctrl"):
        System().add("ctrl", PCtrl("ctrl"), step=T, **kwargs)


def copy_drift(order, step):
    """Max |(l_hat - l_hat0) - (l_w - l_w0)| (m) and the stroke of l_w over 2 s of the rig
    with the observer's injection off (K = 0: a pure model copy of the winch driven by u),
    observer and controller sampled at ``step``."""
    from cosim.models.rig import ORDER, rig_system
    s = rig_system({"observer": {"K1": 0.0, "K2": 0.0, "K3": 0.0, "K4": 0.0},
                    "ring": {"noise_std": 0.0}, "wave": {"amplitude": 0.0}},
                   ref=("sine", {"bias": 5.0, "amplitude": 1.0, "period": 2.0}))
    for name in ("observer", "ctrl"):
        e = s.entries[name]
        e.step, e.sampled = step, True
    names = [n for n in ORDER if n not in order] + list(order)
    ex = Execution(s, base_step=H, stop=2.0, order=names)
    rec = MemoryRecorder(["winch.l_w", "observer.l_hat"])
    ex.add_observer(rec)
    assert ex.run().status == "completed"
    f = rec.frame()
    # the copy's outputs, computed in its step from t to t + step, are its state at
    # t + step (a prediction, shown from t): compare them at the sample instants
    k = int(round(step / H))
    l_w, l_hat = f["winch.l_w"].to_numpy()[::k], f["observer.l_hat"].to_numpy()[::k]
    return np.max(np.abs((l_hat - l_hat[0]) - (l_w - l_w[0]))), np.ptp(l_w)


def test_force_observer_model_copy_at_10_ms_follows_the_winch():
    # the copy integrates the drive kernel over its own 10 ms step with the command the
    # winch holds over the same 10 ms: it follows the 1 kHz winch as it does at 1 kHz
    # (tests/models/test_models_observer.py: < 2e-5 m)
    drift, stroke = copy_drift(("ctrl", "observer"), 0.01)
    assert stroke > 0.05 and drift < 2e-5
    drift_1k, _ = copy_drift(("ctrl", "observer"), H)
    assert drift_1k < 2e-5
    # observer before the controller: the copy runs one command behind the winch
    behind, _ = copy_drift(("observer", "ctrl"), 0.01)
    assert behind > 20 * drift


def test_force_observer_one_10_ms_step_is_ten_1_ms_steps():
    # injection off, inputs held over each 10 ms: the drive kernel integrates exactly
    from cosim import registry

    def observer():
        o = registry.create("force_observer", "o", {"K1": 0.0, "K2": 0.0, "K3": 0.0, "K4": 0.0})
        o.setup_experiment(0.0)
        o.enter_initialization_mode()
        o.set({"f_meas": 5.0, "z_meas": 0.5, "u": 0.0})
        o.exit_initialization_mode()
        return o
    a, b = observer(), observer()
    for n, u in enumerate([0.5, 2.0, -3.0, 8.0, -8.0, 1.0] * 5):   # up to +-8 V
        a.set({"u": u})
        b.set({"u": u})
        a.do_step(n * T, T)
        for j in range(K):
            b.do_step(n * T + j * H, H)
    for name in ("l_hat", "w_hat", "i_hat", "f_hat"):
        assert abs(getattr(a, name) - getattr(b, name)) < 1e-9 * max(1.0, abs(getattr(b, name)))
    assert abs(b.l_hat) > 0.05 and abs(b.i_hat) > 2.0
