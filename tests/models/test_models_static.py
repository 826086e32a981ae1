"""Static equilibrium of the rig at rest, against hand-derived closed forms."""

import math

import pytest

from models_helpers import Loop
from cosim import registry


def rig_at_rest(m, x0, l_start, z=0.5):
    comps = {
        "wave": registry.create("wave_sine", "wave", {"amplitude": 0.0, "bias": z}),
        "winch": registry.create("motor_winch", "winch", {"l_start": l_start}),
        "vessel": registry.create("heave_vessel", "vessel", {"m": m, "x0": x0}),
    }
    wires = [("wave.z", "vessel.z_osc"), ("winch.l_w", "vessel.l_w"),
             ("winch.v_w", "vessel.v_w"), ("vessel.T", "winch.T")]
    return Loop(comps, wires, ["wave", "winch", "vessel"])


@pytest.mark.parametrize("m,x0,l0", [(0.0, 0.8, 0.1), (0.64, 1.0, 0.03)])
def test_static_equilibrium_balances_spring_gravity_line(m, x0, l0):
    k1, y0, g, kl, z = 50.0, 0.3, 9.81, 2.0e4, 0.5
    loop = rig_at_rest(m, x0, l0, z)
    for _ in range(500):                       # 0.5 s at 1 kHz, winch commanded u = 0
        loop.step(1e-3)
    v, w = loop.c["vessel"], loop.c["winch"]
    # closed form: spring k1 and line k_line in series around the mass, gravity on the mass
    x = (m * g + kl * (x0 + l0) + k1 * (z + y0)) / (k1 + kl)
    T = kl * (x0 + l0 - x)
    assert v.x == pytest.approx(x, abs=1e-9)
    assert v.T == pytest.approx(T, rel=1e-7)
    # force balance on the mass: spring up = gravity + line down
    assert v.f_spring == pytest.approx(m * g + v.T, rel=1e-9, abs=1e-9)
    # the drum is held still by a holding current K_T i = r T / (N eta)
    assert w.l_w == pytest.approx(l0, abs=1e-12)
    assert w.K_T * w.i == pytest.approx(0.04 * T / (43 * 0.7), rel=1e-9)
    assert abs(w.w) < 1e-9


def test_vessel_settles_to_equilibrium_after_a_line_jump():
    v = registry.create("heave_vessel", "v", {"m": 0.64, "x0": 1.0})
    v.setup_experiment(0.0)
    v.enter_initialization_mode()
    v.set({"z_osc": 0.5, "l_w": 0.0})
    v.exit_initialization_mode()
    v.set({"l_w": 0.02})                       # drum jumps 2 cm: the mass rings, then rests
    for k in range(2000):
        v.do_step(k * 1e-3, 1e-3)
    x = (0.64 * 9.81 + 2e4 * 1.02 + 50.0 * 0.8) / (2e4 + 50.0)
    assert v.x == pytest.approx(x, abs=1e-7)
    assert v.v == pytest.approx(0.0, abs=1e-6)
    assert v.T == pytest.approx(50.0 * (x - 0.8) - 0.64 * 9.81, rel=1e-5)


def test_case1_quasi_static_series_stiffness():
    """Massless junction: T = k1 k_line / (k1 + k_line) * (x0 + l_w - z - y0)."""
    v = registry.create("heave_vessel", "v", {"m": 0.0})
    v.setup_experiment(0.0)
    v.enter_initialization_mode()
    v.set({"z_osc": 0.45, "l_w": 0.07})
    v.exit_initialization_mode()
    ks = 50.0 * 2e4 / (50.0 + 2e4)
    assert v.T == pytest.approx(ks * (0.8 + 0.07 - 0.45 - 0.3), rel=1e-12)
    assert v.T == v.f_spring
    assert math.isfinite(v.x)


def test_mooring_table_script_documents_its_constants():
    """The generator's docstring gave c1 = 120 kN s/m; the code (and the table) use 150."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "tools" / "data" / "make_mooring_table.py"
    spec = importlib.util.spec_from_file_location("make_mooring_table", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    doc = " ".join(mod.__doc__.split())
    assert f"c1 = {mod.C1 / 1e3:g} kN s/m" in doc
    assert f"c2 = {mod.C2 / 1e3:g} kN s^2/m^2" in doc
    assert f"EA = {mod.EA:g} N".replace("e+09", "e9") in doc
    header = (Path(__file__).resolve().parents[2] / "cosim/models/data/"
              "mooring_table_1to70.csv").read_text().splitlines()[0]
    assert f"c1={mod.C1:g}" in header and f"c2={mod.C2:g}" in header
