"""Signal sources and metrics against hand-computed values."""

import math

import numpy as np
import pandas as pd
import pytest

from cosim import metrics
from cosim.master import Execution, System
from cosim.observers import MemoryRecorder
from cosim.registry import create


def run_source(type_name, params, stop=2.0, h=0.01):
    s = System()
    s.add("src", create(type_name, "src", params))
    ex = Execution(s, base_step=h, stop=stop)
    rec = MemoryRecorder(["src.y"])
    ex.add_observer(rec)
    ex.run()
    return rec.frame()


def test_sine_with_bias_and_amplitude_change():
    df = run_source("sine", {"bias": 1.0, "amplitude": 2.0, "period": 0.5,
                             "bias_change_time": 1.0, "bias_after": 3.0,
                             "amplitude_change_time": 1.5, "amplitude_after": 0.5})
    t = df["time"].to_numpy()
    expect = (np.where(t < 1.0 - 1e-12, 1.0, 3.0)
              + np.where(t < 1.5 - 1e-12, 2.0, 0.5) * np.sin(2 * np.pi * t / 0.5))
    np.testing.assert_allclose(df["src.y"], expect, atol=1e-12)


def test_zoh_sine_holds_samples():
    df = run_source("zoh_sine", {"amplitude": 1.0, "period": 2.0, "sample_time": 0.25})
    t = df["time"].to_numpy()
    expect = np.sin(2 * np.pi * np.floor(t / 0.25 + 1e-9) * 0.25 / 2.0)
    np.testing.assert_allclose(df["src.y"], expect, atol=1e-12)
    assert len(np.unique(df["src.y"].round(12))) <= 9


def test_step_and_table(tmp_path):
    df = run_source("step", {"initial": 1.0, "final": 4.0, "step_time": 0.5})
    assert df["src.y"][df["time"] < 0.5 - 1e-9].eq(1.0).all()
    assert df["src.y"][df["time"] >= 0.5 - 1e-9].eq(4.0).all()
    f = tmp_path / "tab.csv"
    pd.DataFrame({"time": [0.0, 1.0, 2.0], "force": [0.0, 10.0, 5.0]}).to_csv(f, index=False)
    df = run_source("table", {"file": str(f), "column": "force"})
    t = df["time"].to_numpy()
    np.testing.assert_allclose(df["src.y"], np.interp(t, [0, 1, 2], [0, 10, 5]), atol=1e-9)
    df = run_source("table", {"file": str(f), "column": "force", "interpolation": "previous"})
    assert df.set_index("time")["src.y"].loc[1.5] == 10.0


def test_table_errors(tmp_path):
    from cosim.errors import UserError
    f = tmp_path / "tab.csv"
    f.write_text("time,a\n0,1\n1,2\n")
    with pytest.raises(UserError, match="no column 'force'.*time, a"):
        create("table", "t", {"file": str(f), "column": "force"})
    with pytest.raises(UserError, match="does not exist"):
        create("table", "t", {"file": str(tmp_path / "nope.csv")})


def first_order(tau=0.1, t_step=1.0, h=1e-3, stop=3.0):
    t = np.arange(0, stop + h / 2, h)
    r = np.where(t >= t_step, 1.0, 0.0)
    y = np.where(t >= t_step, 1 - np.exp(-(t - t_step) / tau), 0.0)
    return t, y, r


def test_settling_and_rise_time_of_first_order_lag():
    t, y, r = first_order()
    # analytic: settling into 2 % takes tau ln(50); rise 10-90 % takes tau ln 9
    assert metrics.settling_time(t, y, r) == pytest.approx(0.1 * math.log(50), abs=2e-3)
    assert metrics.settling_time(t, y, r, band=0.05) == pytest.approx(0.1 * math.log(20), abs=2e-3)
    assert metrics.rise_time(t, y, r) == pytest.approx(0.1 * math.log(9), abs=2e-3)
    assert metrics.overshoot(t, y, r) == pytest.approx(0.0, abs=1e-9)


def test_overshoot_of_second_order_system():
    zeta, wn = 0.3, 20.0
    t = np.arange(0, 2, 1e-4)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    r = np.ones_like(t)
    r[0] = 0.0
    expect = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert metrics.overshoot(t, y, r) == pytest.approx(expect, rel=1e-3)


def test_worst_step_counts_and_errors():
    t = np.arange(0, 4, 1e-3)
    r = np.where(t < 1, 0.0, np.where(t < 2, 1.0, 3.0))
    y = r.copy()
    y[(t >= 2) & (t < 2.3)] = 1.5           # slow on the second step: 0.3 s
    assert metrics.settling_time(t, y, r) == pytest.approx(0.3, abs=2e-3)
    assert metrics.max_error(t, y, r) == pytest.approx(1.5)
    assert metrics.rms_error(t, y, r) == pytest.approx(math.sqrt(1.5**2 * 0.3 / 4), rel=1e-2)
    df = pd.DataFrame({"time": t, "y": y, "r": r})
    o = metrics.check(df, "max_error", "y", "r", window=(2.5, 4.0), max=1e-9)
    assert o.passed and o.value == 0.0
    assert not metrics.check(df, "settling_time", "y", "r", max=0.1).passed


def test_bias_step_on_a_sine_is_one_step_and_tracking_counts():
    t = np.arange(0, 4, 1e-3)
    r = 0.2 * np.sin(2 * np.pi * t) + np.where(t < 2, 1.0, 2.0)
    y = r - np.where(t >= 2, np.exp(-(t - 2) / 0.05), 0.0)   # first-order catch-up, tau 50 ms
    w = (t >= 1.5)
    assert metrics.settling_time(t[w], y[w], r[w]) == pytest.approx(0.05 * math.log(50), abs=2e-3)


def test_jump_at_window_end_is_ignored():
    t = np.arange(0, 2, 1e-3)
    r = np.where(t < 1.0, 0.0, 1.0)
    r[-1] = 5.0
    y = np.where(t < 1.0, 0.0, 1 - np.exp(-(t - 1.0) / 0.1))
    assert metrics.settling_time(t, y, r) == pytest.approx(0.1 * math.log(50), abs=2e-3)
