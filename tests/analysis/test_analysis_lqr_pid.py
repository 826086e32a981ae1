"""LQR-PID: closed loop stable and Riccati equation satisfied (no printed numbers used)."""

import json

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from cosim.analysis import lqr_pid, motor_params
from cosim.analysis.cli import main
from cosim.errors import UserError


@pytest.mark.parametrize("name", ["datasheet", "identified"])
def test_riccati_and_stability(name):
    p = motor_params.SETS[name]
    res = lqr_pid.design(p, q=(100, 5000, 0), r=1.0)
    A, B, Q, R, P = res.A, res.B, res.Q, res.R, res.P
    # independent residual of the continuous algebraic Riccati equation
    resid = A.T @ P + P @ A - P @ B @ np.linalg.inv(R) @ B.T @ P + Q
    assert np.linalg.norm(resid) <= 1e-8 * max(np.linalg.norm(Q), np.linalg.norm(A.T @ P))
    assert np.allclose(P, P.T) and np.all(np.linalg.eigvalsh(0.5 * (P + P.T)) > 0)
    # gains are -K with K = R^-1 B' P
    K = np.linalg.solve(R, B.T @ P).ravel()
    assert (res.ki, res.kp, res.kd) == pytest.approx(tuple(-K), rel=1e-12)
    # closed loop of the actual PID + motor transfer function is stable and
    # has the LQR poles
    poles = lqr_pid.closed_loop_poles(p, res.ki, res.kp, res.kd)
    assert np.all(poles.real < 0)
    assert np.allclose(np.sort_complex(poles), np.sort_complex(res.poles), rtol=1e-6)
    # steady state: a unit step of target speed is tracked (integral action)
    t, w, _ = lqr_pid.closed_loop_step(p, res.ki, res.kp, res.kd)
    assert w[-1] == pytest.approx(1.0, abs=0.02)


def test_optimality_against_perturbed_gains():
    """The LQR gain gives a lower cost z0' P z0 than perturbed stabilizing gains."""
    p = motor_params.SETS["identified"]
    res = lqr_pid.design(p, q=(100, 5000, 10))
    A, B, Q, R = res.A, res.B, res.Q, res.R
    z0 = np.array([1.0, 0.5, -2.0])
    base = z0 @ res.P @ z0
    rng = np.random.default_rng(0)
    for _ in range(5):
        K = res.K * (1 + 0.2 * rng.standard_normal(3))
        Acl = A - B @ K
        if np.any(np.linalg.eigvals(Acl).real >= 0):
            continue
        Pk = scipy.linalg.solve_continuous_lyapunov(Acl.T, -(Q + K.T @ R @ K))
        assert z0 @ Pk @ z0 >= base * (1 - 1e-9)


def test_motor_coefficients_match_transfer_function():
    p = motor_params.DATASHEET
    a, b, c = lqr_pid.motor_coefficients(p)
    # (L s + R)(J s + Kf) + KE KT, normalized
    den = np.polymul([p["L_a"], p["R_a"]], [p["J_m"], p["K_f"]])
    den[-1] += p["K_E"] * p["K_T"]
    assert np.allclose(np.array([1, a, b]), den / den[0])
    assert c == pytest.approx(p["K_T"] / den[0])


def test_cli_json_and_file(tmp_path, capsys):
    f = tmp_path / "m.yaml"
    f.write_text("R_a: 1.2\nK_E: 0.02012\nK_f: 2.2918e-6\nL_a: 1.94e-4\nK_T: 0.02012\nJ_m: 3.4e-6\n")
    assert main(["tune", "lqr-pid", "--motor", str(f), "--q", "100,5000,0", "--r", "1",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"ki", "kp", "kd", "poles"}
    ref = lqr_pid.design(motor_params.DATASHEET)
    assert out["kp"] == pytest.approx(ref.kp)
    assert all(re < 0 for re, _ in out["poles"]) and len(out["poles"]) == 3
    png = tmp_path / "s.png"
    assert main(["tune", "lqr-pid", "--motor", "identified", "--plot", str(png)]) == 0
    assert png.stat().st_size > 1000


def test_bad_motor_file(tmp_path, capsys):
    f = tmp_path / "m.json"
    f.write_text('{"R_a": 1.0, "K_E": 0.1}')
    assert main(["tune", "lqr-pid", "--motor", str(f)]) == 2
    assert "missing motor parameter(s) K_f, L_a, K_T, J_m" in capsys.readouterr().err
    assert main(["tune", "lqr-pid", "--motor", "nonesuch"]) == 2
    with pytest.raises(UserError, match="3 diagonal"):
        lqr_pid.design(motor_params.DATASHEET, q=(1, 2))
    with pytest.raises(UserError, match="integral state needs a weight > 0"):
        lqr_pid.design(motor_params.DATASHEET, q=(0, 0, 0))
    with pytest.raises(UserError, match="no stabilizing solution"):
        lqr_pid.design(motor_params.DATASHEET, q=(1, 1e300, 0))


@pytest.mark.parametrize("name", ["datasheet", "identified"])
def test_agrees_with_the_drive_parameter_sets(name):
    """cosim.models.drive carries the speed-loop gains the rig uses; they must be this
    design's output for the same motor (kp, ki; the drive is PI only)."""
    drive = pytest.importorskip("cosim.models.drive")
    ps = drive.PARAMETER_SETS[name]
    res = lqr_pid.design({k: ps[k] for k in motor_params.KEYS})
    assert ps["drive_kp"] == pytest.approx(res.kp, rel=1e-5)
    assert ps["drive_ki"] == pytest.approx(res.ki, rel=1e-5)
