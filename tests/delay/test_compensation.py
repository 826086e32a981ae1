"""Delay compensation: polynomial extrapolation against its analytic error, and in a loop."""

import math

import numpy as np
import pytest

from cosim import registry
from cosim.delay.predictor import lagrange_weights
from cosim.master import System
from cosim.signals import Source

from loops import hybrid_order, hybrid_system, run


def sine_prediction_error(order, tau, h=1e-3, f=1.0, stop=3.0):
    s = System()
    s.add("src", registry.create("sine", "src", {"period": 1.0 / f, "amplitude": 1.0}))
    s.add("pred", registry.create("poly_predictor", "pred", {"order": order, "delay": tau}))
    s.connect("src.y", "pred.x")
    df = run(s, ["pred.x_pred"], h=h, stop=stop)
    df = df[df.time > 0.5]
    exact = np.sin(2 * math.pi * f * (df.time + tau))
    return float(np.abs(df["pred.x_pred"] - exact).max())


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("tau", [0.010, 0.020, 0.040])
def test_sine_extrapolation_error_is_the_lagrange_remainder(order, tau):
    """max |x_pred - x(t + tau)| = w^(p+1) prod_j (tau + j h) / (p+1)! to first order."""
    h, w = 1e-3, 2 * math.pi
    bound = w ** (order + 1) * math.prod(tau + j * h for j in range(order + 1)) \
        / math.factorial(order + 1)
    err = sine_prediction_error(order, tau, h)
    # the remainder's derivative varies over the span (w (tau + p h) <= 0.27 rad here)
    assert 0.8 * bound <= err <= bound * (1 + 1e-6), (err, bound)


def test_higher_order_is_better_while_w_tau_is_small_and_zero_delay_is_identity():
    errs = [sine_prediction_error(p, 0.02) for p in (1, 2, 3)]
    assert errs[0] > 10 * errs[1] > 100 * errs[2]
    assert sine_prediction_error(2, 0.0) < 1e-12


def test_lagrange_weights_reproduce_polynomials_exactly():
    h, tau = 0.01, 0.037
    for order in (1, 2, 3):
        w = lagrange_weights(order, tau, h)
        for deg in range(order + 1):
            samples = [(-j * h) ** deg for j in range(order + 1)]
            assert sum(a * b for a, b in zip(w, samples)) == pytest.approx(tau ** deg, abs=1e-14)


def rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


def hybrid_errors(delay, predictor=None, estimator=None, stop=40.0):
    """RMS (force, heave) error against the undelayed loop, after 10 s of settling."""
    names = ["moor.F", "body.x"]
    s0 = hybrid_system(0.0)
    ref = run(s0, names, stop=stop, order=hybrid_order(s0))
    s = hybrid_system(delay, predictor, estimator)
    df = run(s, names + (["est.delay"] if estimator else []), stop=stop, order=hybrid_order(s))
    m = df.time > 10.0
    out = {"force": rms(df["moor.F"][m] - ref["moor.F"][m]),
           "heave": rms(df["body.x"][m] - ref["body.x"][m])}
    if estimator:
        out["delay"] = float(df["est.delay"].iloc[-1])
    return out


def test_compensation_reduces_force_and_heave_error_of_a_20ms_delay():
    """Fixed seed (wave phases 7). Measured: uncompensated force 0.26 N / heave 1.4 mm
    rms error; order 1: 0.020 N / 0.096 mm; order 2: 0.0012 N / 0.005 mm."""
    none = hybrid_errors(0.02)
    p1 = hybrid_errors(0.02, {"order": 1, "delay": 0.02})
    p2 = hybrid_errors(0.02, {"order": 2, "delay": 0.02})
    assert none["force"] > 0.1 and none["heave"] > 5e-4       # the delay does matter
    for key in ("force", "heave"):
        assert p1[key] < none[key] / 5
        assert p2[key] < p1[key] / 5


def test_adaptive_compensation_follows_the_estimated_delay():
    """The predictor takes tau from a delay_estimator (x_pred sent vs x delivered)."""
    none = hybrid_errors(0.02)
    ad = hybrid_errors(0.02, {"order": 2, "adaptive": 1}, {"window": 4.0, "max_delay": 0.1})
    assert abs(ad["delay"] - 0.02) < 1e-4
    assert ad["force"] < none["force"] / 20 and ad["heave"] < none["heave"] / 20


class Ramp(Source):
    """y = t."""
    type_name = "test_ramp"

    def signal(self, t):
        return t


def test_tau_ramps_in_at_max_tau_rate():
    """On x = t an order-1 prediction is exact, so x_pred - x is the tau in use:
    min(rate * t, delay) from 0 (bumpless start); without a limit, delay at once."""
    s = System()
    s.add("src", Ramp("src"))
    s.add("pred", registry.create("poly_predictor", "pred",
                                  {"order": 1, "delay": 0.02, "max_tau_rate": 0.01}))
    s.add("fast", registry.create("poly_predictor", "fast", {"order": 1, "delay": 0.02}))
    s.connect("src.y", "pred.x")
    s.connect("src.y", "fast.x")
    df = run(s, ["src.y", "pred.x_pred", "fast.x_pred"], stop=3.0)
    late = df[df.time >= 0.01]
    tau = late["pred.x_pred"] - late["src.y"]
    assert np.allclose(tau, np.minimum(0.01 * late.time, 0.02), atol=1e-12)
    assert np.allclose(late["fast.x_pred"] - late["src.y"], 0.02, atol=1e-12)


def test_max_tau_rate_must_be_positive():
    with pytest.raises(ValueError, match="max_tau_rate"):
        registry.create("poly_predictor", "p", {"max_tau_rate": 0.0}).check_parameters()


def test_heave_propagator_against_an_ode_solver():
    """[x, v](tau) of m x'' + c x' + k x = f0 + f1 s from (x0, v0): scipy's solve_ivp."""
    from scipy.integrate import solve_ivp
    from cosim.delay.predictor import heave_propagator
    m, c, k, tau = 10.0, 4.0, 400.0, 0.037
    x0, v0, f0, f1 = 0.01, -0.2, 3.0, 40.0
    sol = solve_ivp(lambda s, y: [y[1], (f0 + f1 * s - c * y[1] - k * y[0]) / m],
                    (0.0, tau), [x0, v0], rtol=1e-12, atol=1e-14)
    got = heave_propagator(m, c, k, tau) @ np.array([x0, v0, f0, f1])
    assert got == pytest.approx(sol.y[:, -1], rel=1e-9, abs=1e-13)


def test_model_prediction_of_the_body_under_a_constant_force_is_exact():
    """The body (stepped exactly, inputs held) under a constant force: x_pred(t) is
    x(t + tau), to rounding."""
    from loops import HeaveBody
    s = System()
    s.add("f", registry.create("constant", "f", {"value": 5.0}))
    s.add("body", HeaveBody("body"))
    s.add("pred", registry.create("model_predictor", "pred",
                                  {"m": 10.0, "c": 4.0, "k": 400.0, "delay": 0.02}))
    s.connect("f.y", "body.f_wave")
    s.connect("f.y", "pred.f")
    s.connect("body.x", "pred.x")
    s.connect("body.v", "pred.v")
    df = run(s, ["body.x", "body.v", "pred.x_pred", "pred.v_pred"], stop=1.0)
    for a, b in (("body.x", "pred.x_pred"), ("body.v", "pred.v_pred")):
        ahead, pred = df[a].to_numpy()[21:], df[b].to_numpy()[1:-20]
        assert np.max(np.abs(pred - ahead)) < 1e-12 * max(1.0, np.max(np.abs(ahead)))
        assert np.max(np.abs(df[a].to_numpy()[1:-20] - ahead)) > 1e-3   # it does move


def hybrid_errors_model(delay, model):
    """As hybrid_errors, with a model_predictor (the body's m, c, k)."""
    names = ["moor.F", "body.x"]
    s0 = hybrid_system(0.0)
    ref = run(s0, names, stop=40.0, order=hybrid_order(s0))
    s = hybrid_system(delay, model=model)
    df = run(s, names, stop=40.0, order=hybrid_order(s))
    m = df.time > 10.0
    return {"force": rms(df["moor.F"][m] - ref["moor.F"][m]),
            "heave": rms(df["body.x"][m] - ref["body.x"][m])}


def test_model_predictor_against_the_polynomial_one_in_the_hybrid_loop():
    """Oracle: the undelayed loop (seed 7).  Measured RMS force / heave error at 20 ms:
    none 0.259 N / 1.37 mm, poly order 2 1.23e-3 N / 5.2 um, model (force held)
    8.1e-3 N / 27 um, model (force extrapolated) 6.3e-4 N / 2.0 um.  At 40 ms: poly
    order 1 0.077 N, poly order 2 and the force-extrapolating model diverge, the model
    with the force held 0.032 N / 0.11 mm."""
    p2 = hybrid_errors(0.02, {"order": 2, "delay": 0.02})
    held = hybrid_errors_model(0.02, {"delay": 0.02, "force_hold": 0})
    ramp = hybrid_errors_model(0.02, {"delay": 0.02, "force_hold": 1})
    none = hybrid_errors(0.02)
    for key in ("force", "heave"):
        assert held[key] < none[key] / 20
        assert ramp[key] < p2[key] / 1.5          # the model, force extrapolated, wins
    p1_40 = hybrid_errors(0.04, {"order": 1, "delay": 0.04})
    held_40 = hybrid_errors_model(0.04, {"delay": 0.04, "force_hold": 0})
    assert math.isfinite(held_40["force"])        # stable where poly order 2 diverges
    with np.errstate(all="ignore"):
        assert not hybrid_errors(0.04, {"order": 2, "delay": 0.04})["force"] < 1.0
    for key in ("force", "heave"):
        assert held_40[key] < p1_40[key] / 2
