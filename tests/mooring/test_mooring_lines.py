"""moordyn_mooring (MoorDyn) against catenary_mooring (MoorPy) and against itself at
full scale: statics, the slow-motion limit, Froude scaling, quiet console."""

import math

import pytest

from cosim.scaling import Froude

from mooring_helpers import make, run


@pytest.mark.parametrize("heave, surge", [(0.0, 0.0), (0.1, 0.0), (-0.1, 0.3)])
def test_static_tension_moordyn_vs_moorpy(heave, surge):
    """At rest at the start pose MoorDyn's relaxed line has MoorPy's catenary tension
    within 1 % (20 segments: 0.3 % measured at the rest pose)."""
    dyn = make("moordyn_mooring", heave=heave, surge=surge)
    qs = make("catenary_mooring", heave=heave, surge=surge)
    assert dyn.T1 == pytest.approx(qs.T1, rel=0.01)
    assert dyn.f_ref == pytest.approx(qs.f_ref, rel=0.01)
    assert dyn.fx == pytest.approx(qs.fx, rel=0.01)
    # full-scale numbers of the shipped line (documented in the file): ~1.9 MN top tension
    assert 1.5e6 < qs.T1 * Froude(70, 1.025).force < 2.2e6
    assert dyn.T2 == 0.0 and qs.T8 == 0.0
    dyn.free()


def test_dynamic_converges_to_quasi_static_as_the_motion_slows():
    """Full scale, 4 m heave: the largest gap between MoorDyn and MoorPy over the second
    period shrinks with the period and is < 1 % of the mean tension at 600 s."""
    gaps = []
    for period in (13.0, 60.0, 600.0):
        dt = period / 400
        heave = lambda t: 4.0 * math.sin(2 * math.pi * t / period)  # noqa: E731
        rows = []
        for typ in ("moordyn_mooring", "catenary_mooring"):
            c = make(typ, scale=1.0)
            rows.append(run(c, heave, dt, 800, ("T1",)))
            c.free()
        gap = max(abs(a[0] - b[0]) for a, b in zip(rows[0][400:], rows[1][400:]))
        gaps.append(gap / (sum(r[0] for r in rows[1]) / len(rows[1])))
    assert gaps[0] > gaps[1] > gaps[2], gaps
    assert gaps[0] > 0.2          # at the study's 13 s the line is far from static
    assert gaps[2] < 0.01, gaps


def test_froude_interface_reproduces_the_full_scale_run():
    """The model-scale run (1:70, 1 ms steps) equals the full-scale run (scale 1, the
    same motion and steps scaled) with the force scaled by rho_ratio * 70^3."""
    f = Froude(70.0, 1.025)
    amp, period, dt, n = 0.057, 1.55, 0.001, 3000
    model = make("moordyn_mooring", scale=70.0, rho_ratio=1.025)
    full = make("moordyn_mooring", scale=1.0, rho_ratio=1.0)
    m = run(model, lambda t: amp * math.sin(2 * math.pi * t / period), dt, n)
    F = run(full, lambda t: amp * f.length * math.sin(2 * math.pi * t / (period * f.time)),
            dt * f.time, n)
    for (fm, tm), (ff, tf) in zip(m, F):
        assert fm * f.force == pytest.approx(ff, rel=1e-6)
        assert tm * f.force == pytest.approx(tf, rel=1e-6)
    swing = max(r[0] for r in m[1500:]) - min(r[0] for r in m[1500:])
    assert swing > 2.0            # a real force history, not a constant
    model.free()
    full.free()


def test_moordyn_console_is_quiet(capfd):
    c = make("moordyn_mooring")
    run(c, lambda t: 0.05 * math.sin(t), 0.01, 50)
    c.terminate()
    c.free()
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_catenary_is_memoryless():
    """Quasi-static: the same pose gives the same force whatever the path."""
    c = make("catenary_mooring")
    a = run(c, lambda t: 0.05, 0.01, 1)[-1]
    run(c, lambda t: -0.08 * math.sin(7 * t), 0.01, 100)
    b = run(c, lambda t: 0.05, 0.01, 1)[-1]
    assert a == pytest.approx(b, rel=1e-7)   # MoorPy iterates from the last solution
