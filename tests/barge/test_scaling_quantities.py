"""Froude scaling of every MODELS.md section 2 quantity, both ways, and of matrices
entry by entry from units (rotational DOFs add a power of length per index)."""

import numpy as np
import pytest

from cosim.scaling import DOF_3, DOF_6, QUANTITIES, SEA_OVER_BASIN, Froude

LAM = 70.0
RHO = SEA_OVER_BASIN

# MODELS.md section 2 table: quantity, lambda exponent, density-ratio exponent
SECTION_2 = [
    ("length", 1.0, 0), ("time", 0.5, 0), ("velocity", 0.5, 0), ("acceleration", 0.0, 0),
    ("angle", 0.0, 0), ("angular_velocity", -0.5, 0), ("angular_acceleration", -1.0, 0),
    ("mass", 3.0, 1), ("force", 3.0, 1), ("moment", 4.0, 1), ("stiffness", 2.0, 1),
    ("damping", 2.5, 1),
]


def test_density_ratio_default_is_the_tables():
    assert SEA_OVER_BASIN == 1.026


@pytest.mark.parametrize("quantity, a, b", SECTION_2)
def test_quantity_both_ways(quantity, a, b):
    f = Froude(LAM, RHO)
    expected = LAM ** a * RHO ** b
    unit = QUANTITIES[quantity]
    assert f.quantity_factor(quantity) == pytest.approx(expected, rel=1e-13)
    assert f.to_full(2.5, unit) == pytest.approx(2.5 * expected, rel=1e-13)
    assert f.to_model(2.5, unit) == pytest.approx(2.5 / expected, rel=1e-13)
    assert f.to_model(f.to_full(0.37, unit), unit) == pytest.approx(0.37, rel=1e-13)


def test_unknown_quantity_is_named():
    with pytest.raises(ValueError, match="unknown quantity 'forse'"):
        Froude(LAM).quantity_factor("forse")


@pytest.mark.parametrize("kind, base_a", [("mass", 3.0), ("damping", 2.5), ("stiffness", 2.0)])
def test_matrix_3dof_entries_scale_by_their_units(kind, base_a):
    """Translational entries rho lambda^a, surge/heave-pitch couplings rho lambda^(a+1),
    pitch-pitch rho lambda^(a+2) (mass: lambda^3, lambda^4, lambda^5)."""
    f = Froude(LAM, RHO)
    k = f.matrix_factors(kind, DOF_3)
    t, c, r = (RHO * LAM ** base_a, RHO * LAM ** (base_a + 1), RHO * LAM ** (base_a + 2))
    expected = np.array([[t, t, c], [t, t, c], [c, c, r]])
    np.testing.assert_allclose(k, expected, rtol=1e-13)
    # the factors agree with the units the entries really have
    pp_unit = {"mass": "kg.m2", "damping": "N.m.s", "stiffness": "N.m"}[kind]
    cp_unit = {"mass": "kg.m", "damping": "N.s", "stiffness": "N"}[kind]
    assert k[2, 2] == pytest.approx(f.factor(pp_unit), rel=1e-13)
    assert k[0, 2] == pytest.approx(f.factor(cp_unit), rel=1e-13)


def test_mass_matrix_round_trip_and_dynamics_invariant():
    """Scaling M, D, G of a 3-DOF body keeps its natural frequencies Froude-similar
    (omega_full = omega_model / sqrt(lambda)) - which whole-column scaling also does,
    so check the moment input too: G^-1 applied to a scaled [X, Z, M] gives a scaled
    [x, z, theta] (theta unscaled) only with per-entry scaling."""
    rng = np.random.default_rng(3)
    f = Froude(LAM, RHO)
    a = rng.normal(size=(3, 3))
    m_model = a @ a.T + 3 * np.eye(3)
    b = rng.normal(size=(3, 3))
    g_model = b @ b.T + 2 * np.eye(3)
    m_full = f.matrix_to_full(m_model, "mass", DOF_3)
    g_full = f.matrix_to_full(g_model, "stiffness", DOF_3)
    np.testing.assert_allclose(f.matrix_to_model(m_full, "mass", DOF_3), m_model, rtol=1e-13)
    w_model = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(m_model, g_model)).real))
    w_full = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(m_full, g_full)).real))
    np.testing.assert_allclose(w_full, w_model / np.sqrt(LAM), rtol=1e-9)
    f_model = np.array([1.0, -2.0, 0.5])           # N, N, N m
    f_full = f_model * np.array([f.force, f.force, f.quantity_factor("moment")])
    eta_model = np.linalg.solve(g_model, f_model)  # m, m, rad
    eta_full = np.linalg.solve(g_full, f_full)
    np.testing.assert_allclose(eta_full, eta_model * np.array([LAM, LAM, 1.0]), rtol=1e-9)


def test_matrix_6dof_and_shape_error():
    f = Froude(LAM, 1.0)
    k = f.matrix_factors("mass", DOF_6)
    assert k[0, 1] == pytest.approx(LAM ** 3)
    assert k[2, 4] == pytest.approx(LAM ** 4)
    assert k[3, 5] == pytest.approx(LAM ** 5)
    with pytest.raises(ValueError, match="3x3"):
        f.matrix_to_full(np.eye(2), "mass", DOF_3)
