"""Online delay estimation: a known delay injected, the estimate within 1 ms of it."""

import math

import numpy as np
import pytest
import yaml

from cosim import registry
from cosim.delay.estimator import xcorr_delay
from cosim.device.bridge import make_bridge
from cosim.master import System
from cosim.observers import read_recording
from cosim.scenario import run_scenario

from loops import ROOT, delayed_signal_system, hybrid_order, hybrid_system, run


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


def device_file(path, latency, components=None, inputs=None, outputs=None):
    """An emulated device at 1 kHz, by default a unit gain u -> y behind ``latency``."""
    spec = {"device": "g", "rate": 1000, "watchdog": 0.05, "safe": {"u": 0.0},
            "driver": "emulated",
            "options": {"step": 0.001, "latency": latency,
                        "components": components or {"g": {"type": "gain",
                                                           "parameters": {"k": 1.0}}},
                        "inputs": inputs or {"u": "g.u"}, "outputs": outputs or {"y": "g.y"}}}
    path.write_text(yaml.safe_dump(spec))
    return path


def drive_device(path, signal, n, h=0.001, estimator=None):
    """Fake clock at 1/h: at tick k write signal(k h), read the device (as the bridge
    does: command first, then sample); feed both to a delay_estimator if given.
    Returns (ref, meas) arrays of the n ticks."""
    d = make_bridge(path, log=lambda text: None).driver
    d.open()
    d.safe([0.0], 0)
    ref, meas = np.empty(n), np.empty(n)
    try:
        for k in range(1, n + 1):
            now = k * round(h * 1e9)
            ref[k - 1] = signal(k * h)
            d.write([ref[k - 1]], now)
            (meas[k - 1],) = d.read(now)
            if estimator is not None:
                estimator.set({"ref": ref[k - 1], "meas": meas[k - 1]})
                estimator.do_step((k - 1) * h, h)
    finally:
        d.close()
    return ref, meas


def started(*components):
    for c in components:
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.exit_initialization_mode()
    return components


MULTISINE = {"period": 20.0, "f_min": 0.1, "f_max": 5.0, "count": 12, "seed": 3}


@pytest.mark.parametrize("latency", [0.010, 0.020, 0.040])
def test_estimate_of_the_emulated_device_latency(tmp_path, latency):
    """A unit gain behind the emulated device's latency: the online estimate is the
    configured latency (whole steps: found exactly; the goal is 1 ms)."""
    ref, est = started(registry.create("multisine", "ref", MULTISINE),
                       registry.create("delay_estimator", "est",
                                       {"window": 2.0, "max_delay": 0.1}))
    drive_device(device_file(tmp_path / "dev.yaml", latency), ref.signal, 3000, estimator=est)
    assert abs(est.get("delay") - latency) < 1e-5, est.get("delay")
    assert est.get("rho") > 0.999


@pytest.mark.parametrize("latency", [0.0, 0.020])
def test_emulated_device_is_the_same_system_in_process_behind_a_pure_delay(tmp_path, latency):
    """Oracle: ref -> pure_delay(latency) -> first_order_lag run by the master
    (Gauss-Seidel) gives, sample for sample, what the emulated lag device returns."""
    lag = {"lag": {"type": "first_order_lag", "parameters": {"T": 0.05}}}
    ref = registry.create("multisine", "ref", MULTISINE)
    started(ref)
    _, meas = drive_device(device_file(tmp_path / "dev.yaml", latency, lag, {"u": "lag.u"},
                                       {"y": "lag.y"}), ref.signal, 2000)
    s = System()
    s.add("ref", registry.create("multisine", "ref", MULTISINE))
    s.add("line", registry.create("pure_delay", "line", {"delay": latency}))
    s.add("lag", registry.create("first_order_lag", "lag", {"T": 0.05}))
    s.connect("ref.y", "line.u")
    s.connect("line.y", "lag.u")
    df = run(s, ["lag.y"], stop=2.0)
    inproc = df["lag.y"].to_numpy()[1:]            # at t = k h, k = 1..2000
    settled = slice(1500, None)   # the start differs (0 until the first command), decays e^-t/T
    assert np.max(np.abs(meas[settled] - inproc[settled])) < 1e-10
    # one internal step off would be visible: the signal moves ~1e-2 per step
    assert np.max(np.abs(meas[settled][1:] - inproc[settled][:-1])) > 1e-3


def test_an_off_grid_latency_takes_effect_at_the_next_step_boundary(tmp_path):
    d = make_bridge(device_file(tmp_path / "dev.yaml", 0.0104), log=lambda text: None).driver
    d.open()
    d.safe([0.0], 0)
    d.write([1.0], 1_000_000)                      # due at 11.4 ms
    assert d.read(11_000_000) == [0.0]
    assert d.read(11_900_000) == [0.0]             # the device's time is still 11 ms
    assert d.read(12_000_000) == [1.0]             # never before it is due
    d.close()


def disturbed_delay_system(delay, disturbance):
    """meas = ref delayed + the response (lag 50 ms, 3.5 N/m) to a 0.645 Hz heave of
    0.1 m: the case-1 rig's heave force (0.35 N) against sines of 0.1 N, one at 0.7 Hz."""
    s = System()
    s.add("ref", registry.create("multisine", "ref", {
        "period": 10.0, "f_min": 0.1, "f_max": 2.0, "count": 10, "amplitude": 0.1,
        "seed": 1}))
    s.add("wave", registry.create("wave_sine", "wave", {"amplitude": 0.1, "period": 1.55}))
    s.add("line", registry.create("pure_delay", "line", {"delay": delay}))
    s.add("lag", registry.create("first_order_lag", "lag", {"T": 0.05, "K": 3.5}))
    s.add("meas", registry.create("sum", "meas", {}))
    s.add("est", registry.create("delay_estimator", "est", {
        "window": 2.0, "max_delay": 0.1, "disturbance": disturbance}))
    for a, b in [("ref.y", "line.u"), ("wave.z", "lag.u"), ("line.y", "meas.u1"),
                 ("lag.y", "meas.u2"), ("ref.y", "est.ref"), ("meas.y", "est.meas"),
                 ("wave.z", "est.dist")]:
        s.connect(a, b)
    return s


@pytest.mark.parametrize("delay", [0.010, 0.020, 0.040])
def test_a_known_disturbance_projected_out_leaves_the_delay(delay):
    df = run(disturbed_delay_system(delay, 1), ["est.delay", "est.rho"], stop=12.0)
    late = df[df.time > 4.0]
    assert np.max(np.abs(late["est.delay"] - delay)) < 1e-4
    assert late["est.rho"].min() > 0.999         # what is left is the delayed reference


def test_without_projection_the_disturbance_makes_the_estimate_wander():
    """The cause of the bias under heave (the last session read 41.9 ms for 30.4 ms)."""
    df = run(disturbed_delay_system(0.020, 0), ["est.delay"], stop=12.0)
    late = df[df.time > 4.0]
    assert np.max(np.abs(late["est.delay"] - 0.020)) > 5e-3


def test_a_zero_constant_or_repeated_regressor_adds_nothing():
    rng = np.random.default_rng(1)
    x = np.convolve(rng.standard_normal(2200), np.ones(8) / 8, "same")
    ref, meas = x[60:2100], x[77:2077] + 3.0          # meas 23 samples behind, offset
    plain = xcorr_delay(ref, meas, 40)
    assert plain[0] == pytest.approx(23.0, abs=0.05)
    for reg in (np.zeros((2000, 2)), np.full((2000, 1), 7.0)):   # unconnected / constant
        assert xcorr_delay(ref, meas, 40, reg) == pytest.approx(plain, abs=1e-9)
    d = np.sin(np.arange(2000) * 0.01)
    once = xcorr_delay(ref, meas, 40, d[:, None])
    assert xcorr_delay(ref, meas, 40, np.column_stack([d, d])) == pytest.approx(once, abs=1e-9)


SCENARIOS = ROOT / "scenarios" / "actuator"


def rig_estimate(tmp_path, name, heave, injected=0.0):
    """Mean online estimate [s] over 4-32 s of the case-1 rig benchmark scenario, the
    heave one with ``heave`` (else the still rig), the force reference reaching the
    controller ``injected`` s late (a pure_delay on ref.y -> ctrl.f_ref)."""
    sc = yaml.safe_load((SCENARIOS / ("case1_rig_heave.yaml" if heave
                                      else "case1_rig.yaml")).read_text())
    if injected:
        sc["components"]["line"] = {"type": "pure_delay", "parameters": {"delay": injected}}
        sc["order"].insert(sc["order"].index("ref") + 1, "line")
        sc["connections"] = [c for c in sc["connections"] if c != "ref.y -> ctrl.f_ref"]
        sc["connections"] += ["ref.y -> line.u", "line.y -> ctrl.f_ref"]
    sc["expect"] = []
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(sc))
    summary = run_scenario(path, tmp_path / name, plot=False)
    assert summary["exit_code"] == 0
    df = read_recording(tmp_path / name)
    return float(df["est.delay"][df.time >= 4.0].mean())


def test_under_heave_the_rig_estimate_is_the_still_rigs_and_follows_an_injected_delay(
        tmp_path):
    still = rig_estimate(tmp_path, "still", False)
    heave = rig_estimate(tmp_path, "heave", True)
    heave_20 = rig_estimate(tmp_path, "heave_20", True, 0.020)
    assert 0.028 < still < 0.033                   # the rig's own lag, measured 30.4 ms
    assert abs(heave - still) < 1e-3
    assert abs(heave_20 - (still + 0.020)) < 1e-3
