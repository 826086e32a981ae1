"""Tests of the template component against the analytic free decay of a damped
oscillator (the oracle), plus the state and safe-state contract cosim relies on."""

import math

import pytest

from my_component.spring_mass import SpringMass


def run(comp, stop, dt):
    comp.setup_experiment(0.0, stop)
    comp.enter_initialization_mode()
    comp.exit_initialization_mode()
    n = round(stop / dt)
    for i in range(n):
        comp.do_step(i * dt, dt)
    return comp


def decay(t, m, k, c, z0):
    """z(t) of m z'' + c z' + k z = 0, z(0) = z0, z'(0) = 0 (underdamped)."""
    wn = math.sqrt(k / m)
    zeta = c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta ** 2)
    return z0 * math.exp(-zeta * wn * t) * (math.cos(wd * t)
                                            + zeta / math.sqrt(1 - zeta ** 2) * math.sin(wd * t))


def test_free_decay_matches_the_analytic_solution():
    p = {"m": 2.0, "k": 200.0, "c": 4.0, "z0": 0.1}
    comp = run(SpringMass("body", p), 2.0, 0.001)
    assert comp.get("z") == pytest.approx(decay(2.0, **p), abs=1e-9)
    assert comp.get("f_spring") == pytest.approx(-200.0 * comp.get("z") - 4.0 * comp.get("w"))


def test_constant_force_settles_at_f_over_k():
    comp = SpringMass("body", {"m": 1.0, "k": 50.0, "c": 20.0})
    comp.set({"f_ext": 5.0})
    run(comp, 10.0, 0.001)
    assert comp.get("z") == pytest.approx(0.1, abs=1e-9)


def test_state_rollback_repeats_a_step_exactly():
    comp = run(SpringMass("body", {"z0": 0.05}), 0.3, 0.001)
    state = comp.get_state()
    comp.do_step(0.3, 0.01)
    first = comp.get(["z", "w"])
    comp.set_state(state)
    comp.do_step(0.3, 0.01)
    assert comp.get(["z", "w"]) == first


def test_bad_mass_is_rejected():
    with pytest.raises(ValueError, match="m must be > 0"):
        SpringMass("body", {"m": 0.0})
