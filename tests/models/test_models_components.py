"""Unit checks of the rig components against hand values and the reference data."""

import math
from pathlib import Path

import numpy as np
import pytest

from cosim import registry
from cosim.models.drive import PARAMETER_SETS, lqr_pid_gains
from cosim.models.mooring import DEFAULT_TABLE, read_table
from models_helpers import started

REF = Path("/work/shared/reference/force_ring_calibration.csv")


def test_all_types_registered():
    names = set(registry.types())
    assert {"wave_sine", "heave_vessel", "motor_winch", "force_ring", "force_observer",
            "force_controller", "lookup_mooring"} <= names


# -- force ring -----------------------------------------------------------------
@pytest.mark.skipif(not REF.exists(), reason="reference calibration data not present")
def test_ring_default_calibration_is_the_least_squares_fit():
    d = np.loadtxt(REF, delimiter=",", skiprows=1)
    slope, intercept = np.polyfit(d[:, 0] / 1000.0, d[:, 1], 1)   # N/V, N
    ring = started("force_ring")
    assert ring.slope == pytest.approx(slope, rel=1e-6)
    assert ring.intercept == pytest.approx(intercept, rel=1e-6)


def test_ring_chain_bias_quantization_delay():
    ring = started("force_ring", inputs={"f": 5.0}, bias=0.5, quantization=0.01,
                   delay_steps=3)
    assert ring.f_meas == pytest.approx(5.5, abs=abs(ring.slope) * 0.005)
    out = []
    for k, f in enumerate([6.0, 7.0, 8.0, 9.0, 10.0]):
        ring.set({"f": f})
        ring.do_step(k * 1e-3, 1e-3)
        out.append(ring.f_meas)
    lsb_force = abs(ring.slope) * 0.01
    assert out[:3] == [pytest.approx(out[0])] * 3                 # the initial value, delayed
    assert out[3] == pytest.approx(6.5, abs=lsb_force / 2 + 1e-9)  # 6 N + bias, 3 steps late
    u = ring.u_meas / 0.01
    assert u == pytest.approx(round(u), abs=1e-9)                  # on the ADC grid


def test_ring_delay_in_seconds_and_noise_is_seeded():
    def run(seed):
        ring = started("force_ring", inputs={"f": 3.0}, noise_std=0.1, seed=seed, delay=0.005)
        vals = []
        for k in range(2000):
            ring.do_step(k * 1e-3, 1e-3)
            vals.append(ring.f_meas)
        return np.array(vals)
    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.all(a[:5] == a[0])                                   # 5 ms = 5 steps of delay
    assert np.std(a[5:]) == pytest.approx(0.1, rel=0.1)
    assert np.mean(a[5:]) == pytest.approx(3.0, abs=0.01)


# -- wave ---------------------------------------------------------------------------
def test_wave_sine_values_and_heave_sign():
    w = started("wave_sine", amplitude=0.057, period=1.55, bias=0.5)
    w.do_step(0.0, 1.55 / 4)
    assert w.z == pytest.approx(0.557) and w.dz == pytest.approx(0.0, abs=1e-12)
    assert w.heave == pytest.approx(-0.057)                        # down is negative heave
    w.do_step(1.55 / 4, 1.55 / 4)
    assert w.dz == pytest.approx(-0.057 * 2 * math.pi / 1.55)
    assert w.heave_rate == pytest.approx(0.057 * 2 * math.pi / 1.55)


def test_wave_table_source(tmp_path):
    p = tmp_path / "z.csv"
    p.write_text("time,z\n0,0.5\n1,0.6\n2,0.5\n")
    w = started("wave_sine", file=str(p))
    w.do_step(0.0, 0.5)
    assert w.z == pytest.approx(0.55) and w.dz == pytest.approx(0.1)
    assert w.heave == pytest.approx(0.5 - 0.55)


# -- winch ----------------------------------------------------------------------------
def test_parameter_sets_and_overrides():
    a = registry.create("motor_winch", "a", {})
    b = registry.create("motor_winch", "b", {"parameter_set": "identified", "R_a": 0.5})
    assert a.R_a == 1.2 and a.K_T == 20.12e-3 and a.shaft_ratio == 1.0
    assert b.R_a == 0.5 and b.K_T == 1.512 and b.shaft_ratio == 43.0
    with pytest.raises(ValueError, match="parameter_set"):
        registry.create("motor_winch", "c", {"parameter_set": "nope"})


@pytest.mark.parametrize("name", ["datasheet", "identified"])
def test_drive_gains_are_the_lqr_pid_output(name):
    p = PARAMETER_SETS[name]
    ki, kp, kd = lqr_pid_gains(p["R_a"], p["K_E"], p["K_f"], p["L_a"], p["K_T"], p["J_m"])
    assert kp == pytest.approx(p["drive_kp"], rel=1e-5)
    assert ki == pytest.approx(p["drive_ki"], rel=1e-5)


@pytest.mark.parametrize("name", ["datasheet", "identified"])
def test_winch_speed_follows_the_analog_command(name):
    w = started("motor_winch", parameter_set=name, inputs={"u": 0.0})
    w.set({"u": 5.0})
    for k in range(300):
        w.do_step(k * 1e-3, 1e-3)
    # 988.63 rpm/V at the motor; the drive's P loop leaves < 1 % droop
    assert w.speed == pytest.approx(5 * 988.63, rel=0.01)
    assert w.w0 == pytest.approx(5 * 988.63, rel=1e-6)
    w.set({"u": 50.0})                                   # clamped at 10 V -> 9886 rpm
    for k in range(300, 800):
        w.do_step(k * 1e-3, 1e-3)
    assert w.w0 == pytest.approx(9886.3, rel=1e-6)
    assert abs(w.u_a) <= w.u_supply + 1e-12


def test_winch_current_limit_caps_acceleration():
    w = started("motor_winch", inputs={"u": 0.0})
    w.set({"u": 10.0})
    peak = 0.0
    for k in range(100):
        w.do_step(k * 1e-3, 1e-3)
        peak = max(peak, abs(w.i))
    assert peak <= w.i_max * 1.001
    assert peak > 0.9 * w.i_max


# -- controller -------------------------------------------------------------------------
def test_controller_bumpless_start_and_antiwindup():
    c = started("force_controller", kp=2.0, ki=50.0, u_start=1.0,
                inputs={"f_ref": 6.0, "f_fb": 5.0})
    assert c.u == pytest.approx(1.0)                      # bumpless despite e = 1 N
    c.do_step(0.0, 1e-3)
    assert c.u == pytest.approx(1.0 + 50.0 * 1.0 * 1e-3)  # only the integral moved
    c.set({"f_ref": 100.0})                               # saturate for a while
    for k in range(1, 1000):
        c.do_step(k * 1e-3, 1e-3)
    assert c.u == 10.0
    c.set({"f_ref": 5.0})                                 # error reverses: leaves saturation
    c.do_step(1.0, 1e-3)                                  # at once (no wound-up integral)
    assert c.u < 10.0


def test_controller_manual_mode_and_return_without_bump():
    c = started("force_controller", kp=2.0, ki=10.0, inputs={"f_ref": 5.0, "f_fb": 5.0})
    c.set({"enable": 0.0, "u_manual": 3.0})
    c.do_step(0.0, 1e-3)
    assert c.u == 3.0
    c.set({"enable": 1.0})
    c.do_step(1e-3, 1e-3)
    assert c.u == pytest.approx(3.0, abs=1e-9)


# -- mooring -------------------------------------------------------------------------------
def test_lookup_branches_and_interpolation():
    h, up, down = read_table(DEFAULT_TABLE)
    m = started("lookup_mooring", inputs={"heave": 0.5 * (h[3] + h[4]), "heave_rate": 0.1})
    assert m.f_ref == pytest.approx(0.5 * (up[3] + up[4]))
    assert m.branch == 1.0
    m.set({"heave_rate": -0.1})
    m.do_step(0.0, 1e-3)
    assert m.f_ref == pytest.approx(0.5 * (down[3] + down[4])) and m.branch == -1.0
    m.set({"heave_rate": 0.0})                               # zero rate keeps the branch
    m.do_step(1e-3, 1e-3)
    assert m.branch == -1.0
    m.set({"heave": 1.0})                                    # beyond the grid: end held
    m.do_step(2e-3, 1e-3)
    assert m.f_ref == pytest.approx(down[-1])


def test_default_table_is_hysteretic_and_closed():
    h, up, down = read_table(DEFAULT_TABLE)
    assert h[0] == pytest.approx(-0.057, abs=1e-3) and h[-1] == pytest.approx(0.057, abs=1e-3)
    assert up[0] == pytest.approx(down[0]) and up[-1] == pytest.approx(down[-1])
    mid = len(h) // 2
    assert up[mid] - down[mid] > 1.0                          # N: two forces per heave value


@pytest.mark.parametrize("type_name,params", [
    ("force_ring", {"noise_std": 0.1, "delay_steps": 2}), ("motor_winch", {}),
    ("heave_vessel", {"m": 0.64, "x0": 1.0}), ("heave_vessel", {}), ("force_observer", {}),
    ("force_controller", {}), ("lookup_mooring", {}), ("wave_sine", {})])
def test_state_rollback_reproduces_the_step(type_name, params):
    c = started(type_name, **params)
    c.do_step(0.0, 1e-3)
    state = c.get_state()
    c.do_step(1e-3, 1e-3)
    first = [c.get(v.name) for v in c.description.outputs]
    c.set_state(state)
    c.do_step(1e-3, 1e-3)
    assert [c.get(v.name) for v in c.description.outputs] == first
