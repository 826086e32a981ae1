"""``barge_3dof`` against scipy solve_ivp of the same ODE, statics by hand, kinematics."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim import registry
from cosim.models.barge import M_A, M_RB, VesselMatrices
from cosim.scaling import Froude

LAM = 70.0


def barge(**params):
    b = registry.create("barge_3dof", "barge", {"scale": LAM, **params})
    b.setup_experiment(0.0)
    b.enter_initialization_mode()
    b.exit_initialization_mode()
    return b


def test_matrices_are_section_3_at_model_scale():
    full = VesselMatrices.barge()
    np.testing.assert_allclose(full.M, np.add(M_RB, M_A))
    model = full.to_model(Froude(LAM, 1.026))
    assert model.M[1, 1] == pytest.approx((7.555e6 + 2.219e7) / (1.026 * LAM ** 3))
    assert model.M[2, 2] == pytest.approx((7.555e6 + 1.391e10) / (1.026 * LAM ** 5))
    assert model.G[1, 2] == pytest.approx(-300.1 / (1.026 * LAM ** 3))
    assert model.wave_period == pytest.approx(7.0 / math.sqrt(LAM))


def test_resultant_inputs_exact_against_solve_ivp():
    """Piecewise-constant [X, Z, M] (random per step): the exact ZOH step equals a
    tight solve_ivp of s' = A s + B f over each step, to integration tolerance."""
    b = barge(z0=0.01, theta0=0.02)
    a, bm = b.matrices.state_space()
    rng = np.random.default_rng(1)
    h = 0.01
    s = np.array([0.0, 0.01, 0.02, 0, 0, 0])
    for k in range(200):
        f = rng.normal(size=3) * [5.0, 20.0, 2.0]
        b.X, b.Z, b.M = f
        b.do_step(k * h, h)
        s = solve_ivp(lambda t, y: a @ y + bm @ f, (0, h), s, method="DOP853",
                      rtol=1e-12, atol=1e-14).y[:, -1]
        got = np.array([b.x, b.z, b.theta, b.vx, b.vz, b.omega])
        np.testing.assert_allclose(got, s, rtol=1e-7, atol=1e-11)


def test_static_heave_pitch_by_hand():
    """Constant Z and M, no X: the barge settles at G[1:,1:] [z, theta] = [Z, M]
    (surge has no restoring: it only drifts during the transient, then stops)."""
    b = barge(Z=10.0, M=0.5)
    for k in range(4000):
        b.do_step(k * 0.05, 0.05)
    g = b.matrices.G[1:, 1:]
    z, th = np.linalg.solve(g, [10.0, 0.5])
    assert (b.z, b.theta) == pytest.approx((z, th), rel=1e-6)
    assert abs(b.vx) < 1e-9 and abs(b.vz) < 1e-9 and abs(b.omega) < 1e-9


def test_upward_pull_at_bow_pitches_bow_up():
    """A vertical pull up at the bow (a_x > 0): heave up and pitch negative (bow up),
    the moment being -a_x T."""
    b = barge(a1_x=0.5, w1_x=0.5, w1_z=10.0, T1=4.0)
    b.do_step(0.0, 0.01)
    assert (b.F_X, b.F_Z, b.F_M) == pytest.approx((0.0, 4.0, -2.0), abs=1e-12)
    for k in range(1, 300):
        b.do_step(k * 0.01, 0.01)
    assert b.z > 0 and b.theta < 0


def _lines():
    return dict(a1_x=0.6, a1_z=-0.04, w1_x=3.0, w1_z=-5.0, T1=30.0,
                a2_x=-0.6, a2_z=-0.04, w2_x=-3.0, w2_z=-5.0, T2=30.0,
                a3_x=0.6, a3_z=0.05, w3_x=1.5, w3_z=3.0, T3=10.0)


def _reference(b, stop, wave):
    """Independent: solve_ivp of the same ODE with the line forces evaluated
    continuously from the geometry (no hold)."""
    a, bm = b.matrices.state_space()
    lines = _lines()

    def rhs(t, s):
        x, z, th = s[:3]
        f = np.array(wave(t))
        for i in (1, 2, 3):
            ax, az = lines[f"a{i}_x"], lines[f"a{i}_z"]
            r = np.array([ax * math.cos(th) + az * math.sin(th),
                          -ax * math.sin(th) + az * math.cos(th)])
            d = np.array([lines[f"w{i}_x"], lines[f"w{i}_z"]]) - (np.array([x, z]) + r)
            fv = lines[f"T{i}"] * d / np.linalg.norm(d)
            f += [fv[0], fv[1], r[1] * fv[0] - r[0] * fv[1]]
        return a @ s + bm @ f
    return solve_ivp(rhs, (0, stop), np.zeros(6), method="DOP853", rtol=1e-10,
                     atol=1e-12, dense_output=True)


@pytest.mark.parametrize("h", [0.004, 0.002])
def test_lines_and_waves_against_solve_ivp(h):
    """Three lines (tension held, direction from the moving geometry) and a wave force:
    the error against the continuous solution is small and first order in h."""
    def wave(t):
        w = 2 * math.pi / 0.84
        return (3.0 * math.cos(w * t), 8.0 * math.sin(w * t), 0.4 * math.sin(w * t + 0.3))
    stop = 4.0
    ref = _reference(barge(), stop, wave)
    errs = []
    for hh in (h, h / 2):
        b = barge(**_lines())
        n = round(stop / hh)
        worst = 0.0
        for k in range(n):
            t = k * hh
            # the wave force held over the step at its mid-step value (a ZOH of the
            # average), the lines held at their start-of-step geometry
            b.X, b.Z, b.M = wave(t + hh / 2)
            b.do_step(t, hh)
            y = ref.sol((k + 1) * hh)
            worst = max(worst, np.max(np.abs(np.array([b.x, b.z, b.theta]) - y[:3])
                                      / np.array([0.05, 0.05, 0.02])))
        errs.append(worst)
    assert errs[0] < 2.0 * h                  # 0.6 % of 5 cm at h = 4 ms
    assert 1.6 < errs[0] / errs[1] < 2.6          # first order (the held line directions)


def test_attachment_point_kinematics():
    """p_vx, p_vz and l1_rate equal the time derivatives of p_x, p_z and l1 (central
    differences)."""
    b = barge(a1_x=0.6, a1_z=-0.04, w1_x=3.0, w1_z=-5.0, Z=20.0, M=3.0, X=5.0)
    h = 1e-4
    ps, vs = [], []
    for k in range(3000):
        b.do_step(k * h, h)
        ps.append((b.p1_x, b.p1_z, b.l1))
        vs.append((b.p1_vx, b.p1_vz, b.l1_rate))
    ps, vs = np.array(ps), np.array(vs)
    fd = (ps[2:] - ps[:-2]) / (2 * h)
    np.testing.assert_allclose(fd, vs[1:-1], atol=1e-5 * np.abs(vs).max() + 1e-12)
    assert b.l1 == pytest.approx(math.hypot(3.0 - b.p1_x, -5.0 - b.p1_z))


def test_slack_line_does_not_push():
    b = barge(a1_x=0.5, w1_x=0.5, w1_z=10.0, T1=-7.0)
    b.do_step(0.0, 0.01)
    assert (b.F_X, b.F_Z, b.F_M) == (0.0, 0.0, 0.0)


def test_bad_scale_is_refused():
    with pytest.raises(ValueError, match="scale must be"):
        registry.create("barge_3dof", "b", {"scale": 0.0})


def test_model_scale_run_is_the_full_scale_run_froude_scaled():
    """The same manoeuvre at 1:70 and at full scale: forces, moments and the step scale
    by Froude, and the motions then agree exactly (x, z by lambda, theta by 1, time by
    sqrt(lambda)) - only if every matrix entry is scaled by its own units."""
    f = Froude(LAM, 1.026)
    model = barge(z0=0.01, theta0=0.01)
    full = registry.create("barge_3dof", "full", {"scale": 1.0, "z0": 0.01 * LAM,
                                                  "theta0": 0.01})
    full.setup_experiment(0.0)
    full.enter_initialization_mode()
    full.exit_initialization_mode()
    h = 0.01
    for k in range(400):
        w = 2 * math.pi * k * h / 0.84
        model.X, model.Z, model.M = 3 * math.cos(w), 8 * math.sin(w), 0.4 * math.sin(w + 1)
        full.X, full.Z = model.X * f.force, model.Z * f.force
        full.M = model.M * f.quantity_factor("moment")
        model.do_step(k * h, h)
        full.do_step(k * h * f.time, h * f.time)
    assert (full.x, full.z, full.theta) == pytest.approx(
        (model.x * LAM, model.z * LAM, model.theta), rel=1e-9, abs=1e-12)
    assert (full.vx, full.vz, full.omega) == pytest.approx(
        (model.vx * f.velocity, model.vz * f.velocity,
         model.omega * f.quantity_factor("angular_velocity")), rel=1e-9, abs=1e-12)


def test_tension_on_a_line_without_geometry_stops_the_step():
    from cosim.component import ComponentError
    b = barge(T2=3.0)
    with pytest.raises(ComponentError, match="line 2 has tension 3.0 N but no geometry"):
        b.do_step(0.0, 0.01)
