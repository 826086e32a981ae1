"""Control allocation: the resultant reproduced exactly when feasible (linprog decides
feasibility independently), bounds never violated, minimum norm, infeasible demands
reported with the best achievable resultant; randomized."""

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from cosim import registry
from cosim.models.allocation import allocate, configuration


def random_geometry(rng, n):
    arms = [rng.uniform([-0.7, -0.1], [0.7, 0.1]) for _ in range(n)]
    ang = rng.uniform(0, 2 * np.pi, n)
    return configuration(arms, [(np.cos(a), np.sin(a)) for a in ang])


def linprog_feasible(b, tau, lo, hi):
    r = linprog(np.zeros(b.shape[1]), A_eq=b, b_eq=tau, bounds=list(zip(lo, hi)),
                method="highs")
    return r.status == 0


def best_residual_oracle(b, tau, lo, hi, rng):
    """min ||B T - tau|| over the box by L-BFGS-B from several starts (independent)."""
    best = np.inf
    for _ in range(3):
        x0 = rng.uniform(lo, hi)
        r = minimize(lambda x: np.sum((b @ x - tau) ** 2), x0,
                     jac=lambda x: 2 * b.T @ (b @ x - tau), bounds=list(zip(lo, hi)),
                     method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-12})
        best = min(best, np.sqrt(r.fun))
    return best


def test_randomized_feasible_infeasible_bounds():
    rng = np.random.default_rng(14)
    seen = {True: 0, False: 0}
    for case in range(100):
        n = int(rng.integers(3, 7))
        b = random_geometry(rng, n)
        lo, hi = np.full(n, 2.0), np.full(n, 40.0)
        tau = rng.normal(size=3) * [30.0, 30.0, 8.0]
        a = allocate(b, tau, 2.0, 40.0)
        assert np.all(a.tensions >= lo) and np.all(a.tensions <= hi), case
        np.testing.assert_allclose(a.achieved, b @ a.tensions, rtol=1e-12, atol=1e-12)
        feas = linprog_feasible(b, tau, lo, hi)
        assert a.feasible == feas, case
        seen[feas] += 1
        if feas:
            np.testing.assert_allclose(a.achieved, tau, rtol=0, atol=1e-7 * np.abs(tau).max())
        else:
            assert a.residual > 0
            assert a.residual <= best_residual_oracle(b, tau, lo, hi, rng) * (1 + 1e-6) + 1e-9
    assert seen[True] > 10 and seen[False] > 10          # both branches exercised


def test_minimum_norm_when_no_bound_is_active():
    """Inside the bounds the weighted minimum-norm solution is W^-1 B^T (B W^-1 B^T)^-1 tau."""
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(60):
        b = random_geometry(rng, 5)
        w = rng.uniform(0.5, 2.0, 5)
        tau = b @ rng.uniform(2.0, 10.0, 5)
        winv = np.diag(1 / w)
        t_star = winv @ b.T @ np.linalg.solve(b @ winv @ b.T, tau)
        if np.all(t_star > 0.01) and np.all(t_star < 100):
            a = allocate(b, tau, 0.0, 1000.0, weights=w)
            assert a.feasible
            np.testing.assert_allclose(a.tensions, t_star, rtol=1e-6, atol=1e-8)
            checked += 1
    assert checked >= 5


def test_minimum_norm_with_active_bounds_beats_any_feasible_point():
    rng = np.random.default_rng(9)
    for _ in range(30):
        b = random_geometry(rng, 6)
        tau = rng.normal(size=3) * [20.0, 20.0, 5.0]
        lo, hi = np.full(6, 5.0), np.full(6, 30.0)
        if not linprog_feasible(b, tau, lo, hi):
            continue
        a = allocate(b, tau, 5.0, 30.0)
        # random other feasible points: linprog vertices for random costs
        for _ in range(5):
            r = linprog(rng.normal(size=6), A_eq=b, b_eq=tau, bounds=list(zip(lo, hi)),
                        method="highs")
            assert a.tensions @ a.tensions <= r.x @ r.x * (1 + 1e-7)


def test_bad_bounds_refused():
    with pytest.raises(ValueError, match="t_min"):
        allocate(np.eye(3), [1, 1, 1], -1.0, 2.0)


def four_lines():
    """The vertical-plane spread: two lines down-forward/down-aft at each end."""
    return dict(n_lines=4, T_min=5.0, T_max=60.0,
                w1_x=4.0, w1_z=-5.0, w2_x=-4.0, w2_z=-5.0, w3_x=-1.0, w3_z=-5.0,
                w4_x=1.0, w4_z=-5.0,
                p1_x=0.6, p1_z=-0.04, p2_x=-0.6, p2_z=-0.04, p3_x=-0.6, p3_z=-0.04,
                p4_x=0.6, p4_z=-0.04)


def test_component_reproduces_demand_and_reports_infeasible():
    c = registry.create("line_allocation", "alloc", {**four_lines(), "X_d": 3.0, "Z_d": -60.0,
                                                      "M_d": 1.0})
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    assert c.feasible
    assert (c.X_a, c.Z_a, c.M_a) == pytest.approx((3.0, -60.0, 1.0), abs=1e-7)
    ts = [c.T1, c.T2, c.T3, c.T4]
    assert min(ts) >= 5.0 and max(ts) <= 60.0
    c.Z_d = +50.0                   # lines below cannot lift the barge
    c.do_step(0.0, 0.01)
    assert not c.feasible and c.infeasible_steps == 1
    assert c.residual > 49.0 and min(c.T1, c.T2, c.T3, c.T4) >= 5.0


def test_component_bad_parameters():
    with pytest.raises(ValueError, match="n_lines"):
        registry.create("line_allocation", "a", {"n_lines": 7})
    with pytest.raises(ValueError, match="T_min"):
        registry.create("line_allocation", "a", {"T_min": 5.0, "T_max": 1.0})


def test_six_dof_spread_and_plane_consistency():
    """General 6-DOF: eight lines from the corners of a box to points below and out;
    a feasible wrench is reproduced within bounds; and the vertical-plane B is the
    6-DOF one's X, Z, M rows for lines in the x-z plane (y to port, pitch bow down)."""
    from cosim.models.allocation import configuration_6dof
    rng = np.random.default_rng(6)
    corners = np.array([[sx * 0.6, sy * 0.2, -0.04] for sx in (1, -1) for sy in (1, -1)
                        for _ in range(2)])
    ends = np.array([c * [4, 6, 1] + [rng.uniform(-1, 1), rng.uniform(-1, 1), -3.0]
                     for c in corners])
    dirs = (ends - corners) / np.linalg.norm(ends - corners, axis=1)[:, None]
    b6 = configuration_6dof(corners, dirs)
    for _ in range(20):
        t0 = rng.uniform(10.0, 50.0, 8)
        tau = b6 @ t0                                  # feasible by construction
        a = allocate(b6, tau, 5.0, 60.0)
        assert a.feasible and np.all(a.tensions >= 5.0) and np.all(a.tensions <= 60.0)
        np.testing.assert_allclose(a.achieved, tau, atol=1e-7 * np.abs(tau).max())
        assert a.tensions @ a.tensions <= t0 @ t0 * (1 + 1e-9)     # min norm
    arms2 = [(0.6, -0.04), (-0.5, 0.03)]
    dirs2 = [(0.6, -0.8), (-0.8, -0.6)]
    b3 = configuration(arms2, dirs2)
    b6p = configuration_6dof([(x, 0, z) for x, z in arms2], [(x, 0, z) for x, z in dirs2])
    np.testing.assert_allclose(b3, b6p[[0, 2, 4]], atol=1e-15)
