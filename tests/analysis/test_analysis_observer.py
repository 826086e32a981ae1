"""Force observer gains: pole placement and Kalman designs, checked on the linear
model and against cosim's own ``force_observer`` component."""

import json

import numpy as np
import pytest
import scipy.linalg

from cosim.analysis import observer
from cosim.analysis.cli import main
from cosim.errors import UserError


@pytest.mark.parametrize("case,motor", [("1", "identified"), ("2", "identified"),
                                        ("1", "datasheet")])
def test_place_puts_poles_where_asked(case, motor):
    m = observer.rig_model(case, motor)
    fast = d_fast(m)  # the drive loop's pair, moved 20 % further left
    want = np.array([-40.0, -50.0] + [complex(1.2 * p.real, p.imag) for p in fast])
    d = observer.place(m, poles=want)
    got = np.linalg.eigvals(m.A - d.gains[:, None] @ m.C)
    assert np.allclose(np.sort_complex(got), np.sort_complex(want), rtol=1e-6)


def test_default_moves_integrator_only_and_matches_component_default():
    """The default design moves the integrating pole to -omega; for this plant the
    unique gain doing that is (close to) force_observer's default K2 = omega/kT."""
    m = observer.rig_model("1", "identified")
    d = observer.place(m, omega=60.0)
    plant = np.sort_complex(np.linalg.eigvals(m.A))
    poles = np.sort_complex(d.poles)
    assert np.min(np.abs(poles + 60.0)) < 1e-6
    assert np.all(poles.real < 0)
    kept = [p for p in plant if abs(p) > 1e-6]
    for p in kept:
        assert np.min(np.abs(poles - p)) < 1e-6 * max(1.0, abs(p))
    assert d.gains[1] == pytest.approx(60.0 / m.kT, rel=0.05)


def test_kalman_riccati_and_optimality():
    m = observer.rig_model("2", "identified")
    W = np.array([0.0, 2e-3, 1e-3, 1e-2])
    V = 2.5e-6
    d = observer.kalman(m, W, V)
    A, C, P = m.A, m.C, d.P
    res = A @ P + P @ A.T - P @ C.T @ C @ P / V + np.diag(W)
    assert np.linalg.norm(res) <= 1e-8 * max(np.linalg.norm(A @ P), np.linalg.norm(np.diag(W)))
    assert np.all(d.poles.real < 0)

    def err_cov(K):  # steady-state error covariance of e_d = (A - KC) e + w - K v
        Acl = A - K[:, None] @ C
        return scipy.linalg.solve_continuous_lyapunov(Acl, -(np.diag(W) + V * np.outer(K, K)))

    base = np.trace(err_cov(d.gains))
    rng = np.random.default_rng(0)
    for _ in range(5):
        K = d.gains * (1 + 0.3 * rng.standard_normal(4))
        if np.all(np.linalg.eigvals(A - K[:, None] @ C).real < 0):
            assert np.trace(err_cov(K)) >= base * (1 - 1e-6)


def _component(name, K, l_start, case):
    from cosim.models.observer import ForceObserver
    p = {"parameter_set": "identified", "init_from_measurement": 0, "l_start": l_start,
         "m": observer.CASE_MASS[case]}
    p.update({f"K{j + 1}": float(g) for j, g in enumerate(K)})
    c = ForceObserver(name, p)
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    return c


@pytest.mark.parametrize("case", ["1", "2"])
def test_gains_work_in_the_force_observer_component(case):
    """A K = 0 copy is the 'plant'; the observer with designed gains, started 0.44 N
    off, converges at the placed rate (validates the linearization against the
    component's own equations)."""
    pytest.importorskip("cosim.models.observer")
    m = observer.rig_model(case, "identified")
    d = observer.place(m, poles=[-40.0, -45.0] + [p for p in d_fast(m)])
    plant = _component("plant", [0, 0, 0, 0], 0.01, case)
    obs = _component("obs", d.gains, 0.0, case)
    dt, err = 1e-3, []
    for k in range(300):
        u = 0.05 if k * dt > 0.1 else 0.0
        plant.set({"u": u})
        obs.set({"u": u, "f_meas": plant.f_hat})
        plant.do_step(k * dt, dt)
        obs.do_step(k * dt, dt)
        err.append(plant.f_hat - obs.f_hat)
    err = np.abs(err)
    assert err[0] > 0.3
    assert err[149] < 0.05 * err[0]     # 150 ms, e^{-40*0.15} ~ 0.25 %, margin for the
    assert err[-1] < 2e-3 * err[0]      # -45 pole's overshoot and the u step


def d_fast(m):
    return [p for p in np.linalg.eigvals(m.A) if abs(p) > 100]


def test_cli(tmp_path, capsys):
    out = tmp_path / "g.json"
    png = tmp_path / "o.png"
    assert main(["tune", "observer", "--case", "2", "--json", "--out", str(out),
                 "--plot", str(png)]) == 0
    j = json.loads(capsys.readouterr().out)
    assert {"K1", "K2", "K3", "K4", "poles"} <= set(j)
    assert json.loads(out.read_text())["K2"] == j["K2"]
    assert png.stat().st_size > 1000
    assert main(["tune", "observer", "--method", "kalman", "--json"]) == 0
    j = json.loads(capsys.readouterr().out)
    assert j["riccati_residual"] < 1e-8 and all(re < 0 for re, _ in j["poles"])
    assert main(["tune", "observer", "--poles=-1,-2"]) == 2
    assert "need 4 observer poles" in capsys.readouterr().err
    assert main(["tune", "observer", "--poles=-1,-2+1j,-3,-4"]) == 2
    assert "conjugate" in capsys.readouterr().err


def test_bad_parameter_file(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("k1: 50\nspring: 3\n")
    with pytest.raises(UserError, match="unknown parameter.*spring"):
        observer.rig_model("1", "identified", params_file=str(f))
    f.write_text("k1: -5\n")
    with pytest.raises(UserError, match="k1 must be > 0"):
        observer.rig_model("1", "identified", params_file=str(f))
