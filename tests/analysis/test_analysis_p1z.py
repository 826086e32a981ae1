"""p1z: recovers Kp, Tz, Tp1 from synthetic noisy data (oracle: scipy.signal.lsim)."""

import json

import numpy as np
import pytest
import scipy.signal

from cosim.analysis import p1z
from cosim.analysis.cli import main

KP, TZ, TP1 = 988.63, 0.0047011, 0.010566  # rpm/V, s, s (MODELS.md section 4)


def _data(noise=30.0, seed=1, dt=1e-3, T=4.0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, T, dt)
    n_lev = 50
    u = np.repeat(rng.uniform(-5, 5, n_lev), int(np.ceil(t.size / n_lev)))[: t.size]
    sys = scipy.signal.lti([KP * TZ, KP], [TP1, 1.0])
    _, y, _ = scipy.signal.lsim(sys, u, t)  # linear interpolation between samples
    return t, u, y + rng.normal(0.0, noise, t.size), y


def test_recovers_parameters_with_noise():
    t, u, y, y_clean = _data()
    res = p1z.fit(t, u, y, hold="foh")  # lsim interpolates the input linearly
    # stated tolerances: Kp 0.5 %, Tp1 2 %, Tz 5 %; also within 5 std
    assert res.Kp == pytest.approx(KP, rel=0.005)
    assert res.Tp1 == pytest.approx(TP1, rel=0.02)
    assert res.Tz == pytest.approx(TZ, rel=0.05)
    for k, true in (("Kp", KP), ("Tz", TZ), ("Tp1", TP1)):
        assert abs(getattr(res, k) - true) < 5 * res.std[k] + 1e-12
    # validation fit close to what the noise allows (clean model vs noisy data)
    best = 100 * (1 - np.linalg.norm(y[t.size // 2:] - y_clean[t.size // 2:])
                  / np.linalg.norm(y[t.size // 2:] - y[t.size // 2:].mean()))
    assert res.fit_percent > best - 0.5
    assert res.fit_percent > 90


def test_zoh_hold_is_half_a_sample_off_in_tz_only():
    t, u, y, _ = _data(noise=0.0)
    res = p1z.fit(t, u, y, hold="zoh")
    assert res.Kp == pytest.approx(KP, rel=1e-3)
    assert res.Tp1 == pytest.approx(TP1, rel=1e-2)
    assert res.Tz == pytest.approx(TZ + 0.5e-3, rel=0.05)  # ZOH vs linear input: dt/2


def test_simulate_matches_lsim_exactly_for_foh():
    t, u, _, y = _data(noise=0.0)
    assert np.allclose(p1z.simulate(u, 1e-3, KP, TZ, TP1, hold="foh", y0_rest=False), y,
                       atol=1e-6 * np.abs(y).max())


def test_cli_json_plot_and_columns(tmp_path, capsys):
    t, u, y, _ = _data()
    p = tmp_path / "d.csv"
    np.savetxt(p, np.column_stack([t, u, y]), delimiter=",", header="t,volt,speed_rpm",
               comments="")
    png = tmp_path / "p.png"
    assert main(["identify", "p1z", str(p), "--time-col", "t", "--input-col", "volt",
                 "--output-col", "speed_rpm", "--hold", "foh", "--json",
                 "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"Kp", "Tz", "Tp1", "fit_percent"}
    assert out["Kp"] == pytest.approx(KP, rel=0.005) and out["fit_percent"] > 90
    assert png.stat().st_size > 1000
    assert main(["identify", "p1z", str(p)]) == 2
    assert "missing columns 'time', 'u_ai', 'w0'" in capsys.readouterr().err


def test_too_few_samples_and_constant_input(tmp_path, capsys):
    p = tmp_path / "s.csv"
    p.write_text("time,u_ai,w0\n" + "".join(f"{k*0.01},1,{k}\n" for k in range(5)))
    assert main(["identify", "p1z", str(p)]) == 2
    assert "5 samples, need at least 20" in capsys.readouterr().err
    p.write_text("time,u_ai,w0\n" + "".join(f"{k*0.01},1,{k}\n" for k in range(40)))
    assert main(["identify", "p1z", str(p)]) == 2
    assert "input is constant" in capsys.readouterr().err
