"""Online delay estimation: a known delay injected, the estimate within 1 ms of it."""

import math

import numpy as np
import pytest
import yaml

from cosim import registry
from cosim.delay.estimator import xcorr_delay
from cosim.device.bridge import make_bridge

from loops import delayed_signal_system, hybrid_order, hybrid_system, run


@pytest.mark.parametrize("delay", [0.010, 0.020, 0.040])
def test_estimate_of_a_pure_delay_in_a_simulated_loop(delay):
    df = run(delayed_signal_system(delay), ["est.delay", "est.rho"], stop=4.0)
    assert abs(df["est.delay"].iloc[-1] - delay) < 1e-3
    assert abs(df["est.delay"].iloc[-1] - delay) < 1e-5     # whole steps: found exactly
    assert df["est.rho"].iloc[-1] > 0.999


@pytest.mark.parametrize("delay", [0.010, 0.020, 0.040])
def test_estimate_inside_a_closed_hybrid_loop(delay):
    """The motion sent to the delayed actuator vs the motion it delivers, in the loop."""
    s = hybrid_system(delay, adaptive_estimator={"window": 4.0, "max_delay": 0.1})
    df = run(s, ["est.delay", "est.rho"], stop=12.0, order=hybrid_order(s))
    assert abs(df["est.delay"].iloc[-1] - delay) < 1e-4
    assert df["est.rho"].iloc[-1] > 0.99


def test_a_fractional_delay_is_refined_below_one_step():
    df = run(delayed_signal_system(0.0204), ["est.delay"], stop=4.0)
    assert abs(df["est.delay"].iloc[-1] - 0.0204) < 1e-4


def test_before_a_full_window_the_estimate_holds_its_start_value_then_follows():
    df = run(delayed_signal_system(0.02, estimator={"window": 1.0, "max_delay": 0.05,
                                                    "delay_start": -1.0}),
             ["est.delay", "est.rho"], stop=2.0)
    early = df[df.time < 1.04]
    assert (early["est.delay"] == -1.0).all() and (early["est.rho"] == 0.0).all()
    assert abs(df["est.delay"].iloc[-1] - 0.02) < 1e-5


def test_a_delay_beyond_max_delay_is_not_found():
    # honest limit: looking only up to 10 ms, a 40 ms delay is not reported as 40 ms
    df = run(delayed_signal_system(0.04, estimator={"max_delay": 0.01}), ["est.delay"],
             stop=3.0)
    assert df["est.delay"].iloc[-1] <= 0.0101


def test_xcorr_delay_against_an_independent_shift_with_noise():
    rng = np.random.default_rng(0)
    x = np.convolve(rng.standard_normal(3000), np.ones(8) / 8, "same")   # band-limited
    lag = 17
    meas = x[100 - lag:100 - lag + 2000] + 0.05 * rng.standard_normal(2000)
    ref = x[100 - 40:100 + 2000]
    k, rho = xcorr_delay(ref, meas, 40)
    assert abs(k - lag) < 0.1 and rho > 0.9


def device_file(path, latency):
    """An emulated device: a unit gain u -> y behind ``latency``."""
    spec = {"device": "g", "rate": 1000, "watchdog": 0.05, "safe": {"u": 0.0},
            "driver": "emulated",
            "options": {"step": 0.001, "latency": latency,
                        "components": {"g": {"type": "gain", "parameters": {"k": 1.0}}},
                        "inputs": {"u": "g.u"}, "outputs": {"y": "g.y"}}}
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.mark.parametrize("latency", [0.010, 0.020, 0.040])
def test_estimate_of_the_emulated_device_latency(tmp_path, latency):
    """Fake clock at 1 kHz: write the reference, read the device, feed the estimator.

    End to end the device adds its latency plus one internal step (1 ms): a command
    taking effect at t shows in the gain's output after the device's next step.
    """
    d = make_bridge(device_file(tmp_path / "dev.yaml", latency), log=lambda text: None).driver
    d.open()
    d.safe([0.0], 0)
    ref = registry.create("multisine", "ref", {"period": 20.0, "f_min": 0.1, "f_max": 5.0,
                                               "count": 12, "seed": 3})
    est = registry.create("delay_estimator", "est", {"window": 2.0, "max_delay": 0.1})
    for c in (ref, est):
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.exit_initialization_mode()
    h, n = 0.001, 3000
    try:
        for k in range(1, n + 1):
            now = k * 1_000_000
            r = ref.signal(k * h)
            d.write([r], now)
            (y,) = d.read(now)
            est.set({"ref": r, "meas": y})
            est.do_step((k - 1) * h, h)
    finally:
        d.close()
    assert abs(est.get("delay") - (latency + h)) < 1e-4, est.get("delay")
    assert abs(est.get("delay") - latency) <= 1e-3 + 1e-4
