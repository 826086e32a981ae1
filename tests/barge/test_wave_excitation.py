"""froude_krylov_box against a direct quadrature of the incident-wave pressure over the
box's wetted surface, and its long-wave (hydrostatic) limit."""

import cmath
import math

import pytest
from scipy.integrate import quad

from cosim.models.barge import froude_krylov_box

L, B, T, A, RHO, G = 91.0, 27.0, 3.0, 2.0, 1025.0, 9.81


def _quadrature(period, t, z_g):
    """[X, Z, M] at time t: -int p n dS over bottom and end walls (n outward)."""
    w = 2 * math.pi / period
    k = w * w / G

    def integral(f, a, b):
        return quad(f, a, b, epsabs=1e-6, epsrel=1e-12, limit=200)[0]

    def p(x, z):
        return RHO * G * A * math.exp(k * z) * math.cos(w * t - k * x)

    Z = B * integral(lambda x: p(x, -T), -L / 2, L / 2)
    aft = B * integral(lambda z: p(-L / 2, z), -T, 0)      # pushes +x
    bow = B * integral(lambda z: p(L / 2, z), -T, 0)       # pushes -x
    m_bottom = -B * integral(lambda x: x * p(x, -T), -L / 2, L / 2)
    m_walls = B * integral(lambda z: (z - z_g) * (p(-L / 2, z) - p(L / 2, z)), -T, 0)
    return aft - bow, Z, m_bottom + m_walls


@pytest.mark.parametrize("period, z_g", [(7.0, 0.0), (7.0, -1.0), (12.0, 0.5)])
def test_matches_pressure_quadrature(period, z_g):
    c = froude_krylov_box(L, B, T, A, period, RHO, G, z_g)
    w = 2 * math.pi / period
    for t in (0.0, 0.9, 2.3, 5.1):
        want = _quadrature(period, t, z_g)
        for ci, wi, scale in zip(c, want, (1e6, 1e6, 1e8)):
            assert (ci * cmath.exp(1j * w * t)).real == pytest.approx(wi, rel=1e-9,
                                                                       abs=1e-9 * scale)


def test_long_wave_limit_is_hydrostatic():
    """A wave much longer than the barge heaves it by rho g a A_wp and hardly pitches it."""
    X, Z, M = froude_krylov_box(L, B, T, A, 300.0, RHO, G)
    assert abs(Z) == pytest.approx(RHO * G * A * L * B, rel=1e-3)
    assert abs(M) < 0.01 * abs(Z) * L


def test_scenario_amplitudes_are_the_function_at_model_scale():
    """The amplitudes and phases in barge3dof_moordyn_winches.yaml (model scale 1:70)."""
    from pathlib import Path

    import yaml

    from cosim.scaling import Froude

    sc = yaml.safe_load((Path(__file__).resolve().parents[2] / "scenarios" /
                         "barge3dof_moordyn_winches.yaml").read_text())
    f = Froude(70.0, 1.026)
    for name, c, fac in zip(("wx", "wz", "wm"), froude_krylov_box(L, B, T, A, 7.0),
                            (f.force, f.force, f.factor("N.m"))):
        par = sc["components"][name]["parameters"]
        assert par["amplitude"] == pytest.approx(abs(c) / fac, abs=0.006)
        assert par["period"] == pytest.approx(7.0 / f.time, abs=1e-4)
        d = (par.get("phase", 0.0) - cmath.phase(c) - math.pi / 2) % (2 * math.pi)
        assert min(d, 2 * math.pi - d) < 1e-4
