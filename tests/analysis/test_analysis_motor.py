"""Grey-box motor identification: recovers known parameters from noisy synthetic data.

The oracle here is an independent RK4 integration of the motor + PI speed-loop
ODE (MODELS.md section 4) on a 10x finer grid; the estimator's own simulator
(exact ZOH discretization) is not used to make the data.
"""

import json

import numpy as np
import pytest

from cosim.analysis import motor
from cosim.analysis.cli import main
from cosim.errors import UserError

TRUE = dict(R_a=0.3915, K_E=0.0309, K_f=0.4611, L_a=0.0042, K_T=1.5120, J_m=0.00213,
            kp=0.5, ki=5.0)


def rk4_data(p, T=3.0, dt=1e-3, sub=10, seed=0, noise=0.02):
    rng = np.random.default_rng(seed)
    n = int(round(T / dt))
    t = np.arange(n) * dt
    w0 = np.repeat(rng.uniform(-30, 30, 15), int(np.ceil(n / 15)))[:n]

    def f(x, u0):
        xi, w, i = x
        ua = p["kp"] * (u0 - w) + p["ki"] * xi
        return np.array([u0 - w, (-p["K_f"] * w + p["K_T"] * i) / p["J_m"],
                         (-p["R_a"] * i - p["K_E"] * w + ua) / p["L_a"]])

    x = np.zeros(3)
    W, I = np.empty(n), np.empty(n)
    h = dt / sub
    for k in range(n):
        W[k], I[k] = x[1], x[2]
        for _ in range(sub):
            k1 = f(x, w0[k]); k2 = f(x + h / 2 * k1, w0[k])
            k3 = f(x + h / 2 * k2, w0[k]); k4 = f(x + h * k3, w0[k])
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    Wn = W + rng.normal(0, noise * W.std(), n)
    In = I + rng.normal(0, noise * I.std(), n)
    return t, w0, Wn, In


@pytest.fixture(scope="module")
def data():
    return rk4_data(TRUE)


def test_recovers_motor_parameters(data):
    t, w0, w, i = data
    res = motor.identify(t, w0, w, i, fixed={k: TRUE[k] for k in ("J_m", "kp", "ki")},
                         hold="zoh")  # the RK4 oracle holds w0 over each sample
    # stated tolerance: 5 % relative and within 4 standard deviations
    for k in motor.DEFAULT_FREE:
        assert res.parameters[k] == pytest.approx(TRUE[k], rel=0.05), k
        assert abs(res.parameters[k] - TRUE[k]) < 4 * res.std[k] + 1e-12, k
    assert res.fit_percent["w"] > 95 and res.fit_percent["i"] > 95
    # noise estimate is honest (2 % of the signal std was added)
    assert res.noise_std["w"] == pytest.approx(0.02 * np.std(w), rel=0.2)


def test_recovers_speed_loop_gains_with_motor_known(data):
    t, w0, w, i = data
    fixed = {k: TRUE[k] for k in ("R_a", "K_E", "K_f", "J_m")}
    res = motor.identify(t, w0, w, i, free=["L_a", "K_T", "kp", "ki"], fixed=fixed,
                         hold="zoh")
    for k in ("L_a", "K_T", "kp", "ki"):
        assert res.parameters[k] == pytest.approx(TRUE[k], rel=0.05), k


def test_unidentifiable_choice_is_user_error(data):
    t, w0, w, i = data
    with pytest.raises(UserError, match="not identifiable.*K_T.*J_m|not identifiable.*J_m.*K_T"):
        motor.identify(t, w0, w, i, free=["R_a", "K_E", "K_f", "L_a", "K_T", "J_m"],
                       fixed={"kp": 0.5, "ki": 5.0}, hold="zoh")
    with pytest.raises(UserError, match="give values .*J_m"):
        motor.identify(t, w0, w, i, fixed={"kp": 0.5, "ki": 5.0})


def test_cli_json_plot_rpm(tmp_path, capsys, data):
    t, w0, w, i = data
    k = 60 / (2 * np.pi)
    p = tmp_path / "m.csv"
    np.savetxt(p, np.column_stack([t, w0 * k, w * k, i]), delimiter=",",
               header="time,target_rpm,speed_rpm,current", comments="")
    png = tmp_path / "m.png"
    rc = main(["identify", "motor", str(p), "--input-col", "target_rpm", "--speed-col",
               "speed_rpm", "--current-col", "current", "--speed-unit", "rpm",
               "--fixed", "J_m=0.00213,kp=0.5,ki=5", "--hold", "zoh", "--json",
               "--plot", str(png)])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameters"]["K_T"] == pytest.approx(TRUE["K_T"], rel=0.05)
    assert set(out["fit_percent"]) == {"w", "i"} and set(out["std"]) == set(motor.DEFAULT_FREE)
    assert png.stat().st_size > 1000
    assert main(["identify", "motor", str(p), "--fixed", "J_m=1"]) == 2
    assert "missing columns 'w0', 'w', 'i'" in capsys.readouterr().err
    assert main(["identify", "motor", str(p), "--fixed", "Jm=1"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err
