"""Actuator benchmark against a linear plant with a known transfer function."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim import registry
from cosim.analysis.actuator import fit_lag_delay, frequency_response, lag_delay
from cosim.delay.multisine import multisine_frequencies
from cosim.master import System

from loops import run

ROOT = Path(__file__).resolve().parents[2]
PLANT = ROOT / "scenarios" / "actuator" / "linear_plant.yaml"


def analytic(freqs, T, tau):
    """Amplitude 1/sqrt(1 + (w T)^2) and phase -atan(w T) - w tau [deg]."""
    w = 2 * math.pi * np.asarray(freqs)
    return 1 / np.sqrt(1 + (w * T) ** 2), -np.degrees(np.arctan(w * T) + w * tau)


def lag_delay_run(T, tau, noise_seed=None, stop=32.0):
    s = System()
    s.add("ref", registry.create("multisine", "ref", {"period": 10.0, "f_min": 0.2,
                                                      "f_max": 3.0, "count": 12, "seed": 1}))
    s.add("lag", registry.create("first_order_lag", "lag", {"T": T}))
    s.add("line", registry.create("pure_delay", "line", {"delay": tau}))
    s.connect("ref.y", "lag.u")
    s.connect("lag.y", "line.u")
    df = run(s, ["ref.y", "line.y"], stop=stop)
    meas = df["line.y"].to_numpy()
    if noise_seed is not None:
        meas = meas + 10.0 * np.random.default_rng(noise_seed).standard_normal(len(meas))
    return df.time.to_numpy(), df["ref.y"].to_numpy(), meas


@pytest.mark.parametrize("T,tau", [(0.05, 0.03), (0.2, 0.01), (0.01, 0.04)])
def test_response_of_a_first_order_lag_plus_delay_is_analytic(T, tau):
    t, r, m = lag_delay_run(T, tau)
    f = multisine_frequencies(10.0, 0.2, 3.0, 12)
    res = frequency_response(t, r, m, f, 10.0, settle=2.0)
    amp, ph = analytic(f, T, tau)
    assert np.max(np.abs(np.array(res["amplitude_ratio"]) / amp - 1)) < 0.01
    assert np.max(np.abs(np.array(res["phase_deg"]) - ph)) < 1.0
    assert min(res["coherence"]) > 0.99
    fit = res["lag_delay_fit"]
    assert fit["T"] == pytest.approx(T, rel=0.01)
    assert fit["tau"] == pytest.approx(tau, rel=0.01)
    assert fit["K"] == pytest.approx(1.0, rel=0.001)


def test_noise_lowers_the_coherence_and_the_estimate_degrades_gracefully():
    """White noise of 10x each sine's amplitude (fixed seed): coherence 0.87-0.98."""
    t, r, m = lag_delay_run(0.05, 0.03, noise_seed=4)
    f = multisine_frequencies(10.0, 0.2, 3.0, 12)
    res = frequency_response(t, r, m, f, 10.0, settle=2.0)
    assert 0.8 < min(res["coherence"]) and max(res["coherence"]) < 0.99
    amp, ph = analytic(f, 0.05, 0.03)
    assert np.max(np.abs(np.array(res["amplitude_ratio"]) / amp - 1)) < 0.25   # measured 0.19
    assert np.max(np.abs(np.array(res["phase_deg"]) - ph)) < 20.0     # measured 15


def test_fit_lag_delay_recovers_exact_parameters():
    f = multisine_frequencies(20.0, 0.1, 5.0, 15)
    fit = fit_lag_delay(f, lag_delay(f, 0.8, 0.07, 0.025))
    assert (fit["K"], fit["T"], fit["tau"]) == pytest.approx((0.8, 0.07, 0.025), rel=1e-6)


def test_too_short_a_run_is_a_clear_error():
    from cosim.errors import UserError
    t, r, m = lag_delay_run(0.05, 0.03, stop=8.0)
    with pytest.raises(UserError, match="whole period"):
        frequency_response(t, r, m, [0.5], 10.0, settle=2.0)


def cosim(*args, cwd):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


def test_cli_bench_actuator_writes_json_and_figure(tmp_path):
    p = cosim("bench", "actuator", str(PLANT), "--ref", "ref.y", "--meas", "line.y",
              "-o", str(tmp_path / "out"), "--json", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    res = json.loads((tmp_path / "out" / "actuator.json").read_text())
    assert json.loads(p.stdout)["freqs_hz"] == res["freqs_hz"]
    amp, ph = analytic(res["freqs_hz"], 0.05, 0.03)
    assert np.max(np.abs(np.array(res["amplitude_ratio"]) / amp - 1)) < 0.01
    assert np.max(np.abs(np.array(res["phase_deg"]) - ph)) < 1.0
    assert res["max_phase_lag_deg"] == pytest.approx(-ph.min(), abs=1.0)
    assert (tmp_path / "out" / "actuator.png").stat().st_size > 1000


def test_cli_bench_actuator_needs_a_multisine_reference(tmp_path):
    p = cosim("bench", "actuator", str(PLANT), "--ref", "lag.y", "--meas", "line.y",
              "-o", str(tmp_path / "out"), cwd=tmp_path)
    assert p.returncode == 2
    assert p.stderr.startswith("error: --ref: ") and "multisine" in p.stderr
    p = cosim("bench", "actuator", str(PLANT), "--meas", "nope.y",
              "-o", str(tmp_path / "out"), cwd=tmp_path)
    assert p.returncode == 2 and "error: --meas: " in p.stderr, p.stderr


def test_the_rig_benchmark_and_its_compensation(tmp_path):
    """Simulated case-1 rig: ~22 deg lag at 2 Hz; with the reference advanced by the
    identified lag + delay (31 ms, order-2 predictor), within 5 deg over 0.1-2 Hz; with
    the feedforward (lead_lag + predictor) within 1 deg and 1 %."""
    from cosim.analysis.actuator import benchmark
    rig = benchmark(ROOT / "scenarios/actuator/case1_rig.yaml", out_dir=tmp_path / "a",
                    plot=False)
    comp = benchmark(ROOT / "scenarios/actuator/case1_rig_compensated.yaml",
                     out_dir=tmp_path / "b", plot=False)
    assert rig["exit_code"] == 0 and comp["exit_code"] == 0     # incl. the online estimate
    assert rig["max_phase_lag_deg"] > 15.0                     # measured 21.7
    fit = rig["lag_delay_fit"]
    assert 0.020 < fit["T"] + fit["tau"] < 0.040               # measured 24.2 + 6.6 ms
    assert max(abs(p) for p in comp["phase_deg"]) < 5.0         # measured 1.1
    ff = benchmark(ROOT / "scenarios/actuator/case1_rig_feedforward.yaml",
                   out_dir=tmp_path / "c", plot=False)
    assert ff["exit_code"] == 0
    assert max(abs(p) for p in ff["phase_deg"]) < 1.0           # measured 0.09
    assert max(abs(a - 1) for a in ff["amplitude_ratio"]) < 0.01   # measured 0.002
    assert min(rig["amplitude_ratio"]) < 0.97                    # measured 0.957


def test_lead_lag_cancels_a_first_order_lag_down_to_its_band_limit():
    """lead_lag(T, T_f) then first_order_lag(T) = 1 / (1 + j w T_f), analytically."""
    s = System()
    s.add("ref", registry.create("multisine", "ref", {"period": 10.0, "f_min": 0.2,
                                                      "f_max": 3.0, "count": 12, "seed": 1}))
    s.add("ff", registry.create("lead_lag", "ff", {"T": 0.05, "T_f": 0.005}))
    s.add("lag", registry.create("first_order_lag", "lag", {"T": 0.05}))
    s.connect("ref.y", "ff.u")
    s.connect("ff.y", "lag.u")
    df = run(s, ["ref.y", "lag.y"], stop=32.0)
    f = multisine_frequencies(10.0, 0.2, 3.0, 12)
    res = frequency_response(df.time, df["ref.y"], df["lag.y"], f, 10.0, settle=2.0)
    amp, ph = analytic(f, 0.005, 0.0)
    assert np.max(np.abs(np.array(res["amplitude_ratio"]) / amp - 1)) < 0.001
    assert np.max(np.abs(np.array(res["phase_deg"]) - ph)) < 0.1


def test_a_known_disturbance_is_fitted_out_and_its_amplitude_reported():
    """A sine of 0.37 at 0.6452 Hz (not a harmonic) added to the lag-delay plant's output."""
    t, r, m = lag_delay_run(0.05, 0.03)
    fw = 1 / 1.55
    m = m + 0.37 * np.sin(2 * math.pi * fw * t + 0.3)
    f = multisine_frequencies(10.0, 0.2, 3.0, 12)
    res = frequency_response(t, r, m, f, 10.0, settle=2.0, disturbance_hz=[fw])
    amp, ph = analytic(f, 0.05, 0.03)
    assert np.max(np.abs(np.array(res["amplitude_ratio"]) / amp - 1)) < 0.01
    assert np.max(np.abs(np.array(res["phase_deg"]) - ph)) < 1.0
    assert res["disturbance"][0]["meas_amplitude"] == pytest.approx(0.37, rel=1e-3)
    clean = frequency_response(t, r, lag_delay_run(0.05, 0.03)[2], f, 10.0, settle=2.0)
    assert abs(res["delay_xcorr_s"] - clean["delay_xcorr_s"]) < 1e-4   # projected out
    from cosim.errors import UserError
    with pytest.raises(UserError, match="within half a bin"):
        frequency_response(t, r, m, f, 10.0, settle=2.0, disturbance_hz=[f[3] + 0.001])


def test_the_rig_benchmark_under_heave_matches_the_still_rig(tmp_path):
    from cosim.analysis.actuator import benchmark
    still = benchmark(ROOT / "scenarios/actuator/case1_rig.yaml", out_dir=tmp_path / "a",
                      plot=False)
    heave = benchmark(ROOT / "scenarios/actuator/case1_rig_heave.yaml",
                      out_dir=tmp_path / "b", plot=False, disturbance_hz=[1 / 1.55])
    assert np.max(np.abs(np.array(heave["amplitude_ratio"])
                         / np.array(still["amplitude_ratio"]) - 1)) < 0.005
    assert np.max(np.abs(np.array(heave["phase_deg"]) - np.array(still["phase_deg"]))) < 0.5
    assert 0.05 < heave["disturbance"][0]["meas_amplitude"] < 2.0   # measured 0.35 N
    # the cross-correlation delay with the heave frequency projected out: 30.42 ms both
    assert abs(heave["delay_xcorr_s"] - still["delay_xcorr_s"]) < 1e-3


def test_a_run_stopped_by_a_safety_limit_is_not_analysed(tmp_path):
    text = PLANT.read_text() + "safety:\n  limits:\n    - {signal: line.y, max: 5.1}\n"
    p = tmp_path / "stopped.yaml"
    p.write_text(text)
    r = cosim("bench", "actuator", str(p), "--meas", "line.y", "-o", str(tmp_path / "o"),
              cwd=tmp_path)
    assert r.returncode == 5, r.stderr
    assert "not analysed" in r.stderr and not (tmp_path / "o" / "actuator.json").exists()
