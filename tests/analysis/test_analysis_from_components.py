"""Estimators recover the parameters of cosim's own rig components (``motor_winch``).

Synthetic data: the component is stepped in a plain loop (u held over each
step, outputs read after the step, so the input sample at t_k+1 is the one held
over (t_k, t_k+1]: ``zoh-prior``), 2 % white noise added to the outputs.
"""

import numpy as np
import pytest

winch = pytest.importorskip("cosim.models.winch")
from cosim.analysis import motor, p1z  # noqa: E402
from cosim.errors import UserError  # noqa: E402

RPM = 2 * np.pi / 60


def run_winch(params, levels, T=2.0, dt=1e-3, seed=0, n_levels=12):
    rng = np.random.default_rng(seed)
    c = winch.MotorWinch("winch", params)
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    n = int(round(T / dt))
    u = np.repeat(rng.uniform(-levels, levels, n_levels), int(np.ceil(n / n_levels)))[:n]
    u[:20] = 0.0
    out = np.empty((n, 5))
    for k in range(n):
        c.set({"u": float(u[k])})
        c.do_step(k * dt, dt)
        out[k] = [(k + 1) * dt, u[k], c.w0, c.w, c.i]
    return out, c


def noisy(x, rng, frac=0.02):
    return x + rng.normal(0.0, frac * np.std(x), x.size)


def test_p1z_from_motor_winch():
    rec, c = run_winch({"parameter_set": "identified", "drive_kp": 0.5, "drive_ki": 5.0}, 3.0)
    t, u, w0 = rec[:, 0], rec[:, 1], rec[:, 2]
    res = p1z.fit(t, u, noisy(w0, np.random.default_rng(1)), hold="zoh-prior")
    # stated tolerance: 1 % on Kp, 3 % on the time constants, and within 4 std
    for k, true, rel in (("Kp", c.Kp_target, 0.01), ("Tz", c.Tz, 0.03), ("Tp1", c.Tp1, 0.03)):
        assert getattr(res, k) == pytest.approx(true, rel=rel), k
        assert abs(getattr(res, k) - true) < 4 * res.std[k], k
    assert res.fit_percent > 95


def test_motor_and_speed_loop_from_motor_winch_soft_loop():
    """A soft speed loop (kp = 0.5) leaves all five motor constants identifiable."""
    rec, c = run_winch({"parameter_set": "identified", "drive_kp": 0.5, "drive_ki": 5.0}, 3.0)
    t, u, w, i = rec[:, 0], rec[:, 1], rec[:, 3], rec[:, 4]
    rng = np.random.default_rng(2)
    target = (c.Kp_target * RPM / c.shaft_ratio, c.Tz, c.Tp1)
    res = motor.identify(t, u, noisy(w, rng), noisy(i, rng), hold="zoh-prior", target=target,
                         fixed={"J_m": c.J_m, "kp": c.drive_kp, "ki": c.drive_ki})
    # stated tolerance: every parameter within 4 standard deviations; K_f, L_a,
    # K_T (well determined, std ~1 %) also within 5 %; R_a and K_E (back-EMF is
    # a small voltage next to R_a i and the loop's kp e) have std < 25 %
    for k in motor.DEFAULT_FREE:
        true = getattr(c, k)
        assert abs(res.parameters[k] - true) < 4 * res.std[k], k
        assert res.std[k] < 0.25 * res.parameters[k], k
    for k in ("K_f", "L_a", "K_T"):
        assert res.parameters[k] == pytest.approx(getattr(c, k), rel=0.05), k
    assert min(res.fit_percent.values()) > 95


def test_motor_from_motor_winch_lqr_loop():
    """With the LQR-PID drive gains (kp ~ 70 >> K_E) K_E is hidden (std > 30 %, or
    reported as not identifiable); with K_E known R_a, L_a, K_f, K_T are recovered
    (fine RK4 substeps in the component, see the report on max_substep)."""
    params = {"parameter_set": "identified", "max_substep": 2.5e-5}
    rec, c = run_winch(params, 0.15)
    t, u, w, i = rec[:, 0], rec[:, 1], rec[:, 3], rec[:, 4]
    rng = np.random.default_rng(3)
    wn, i_n = noisy(w, rng), noisy(i, rng)
    target = (c.Kp_target * RPM / c.shaft_ratio, c.Tz, c.Tp1)
    known = {"kp": c.drive_kp, "ki": c.drive_ki, "J_m": c.J_m}
    try:
        res = motor.identify(t, u, wn, i_n, hold="zoh-prior", target=target, fixed=known)
        assert res.std["K_E"] > 0.3 * res.parameters["K_E"]
    except UserError as exc:
        assert "not identifiable" in str(exc)
    res = motor.identify(t, u, wn, i_n, free=["R_a", "L_a", "K_f", "K_T"], hold="zoh-prior",
                         target=target, fixed={**known, "K_E": c.K_E})
    # stated tolerance: 3 % and within 4 standard deviations
    for k in ("R_a", "L_a", "K_f", "K_T"):
        true = getattr(c, k)
        assert res.parameters[k] == pytest.approx(true, rel=0.03), k
        assert abs(res.parameters[k] - true) < 4 * res.std[k], k
