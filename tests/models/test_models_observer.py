"""Force observer: with sensor noise on, its estimate beats the raw measurement."""

import math

import numpy as np
import pytest

from cosim import registry
from models_helpers import Loop

WIRES = [("wave.z", "vessel.z_osc"), ("wave.z", "obs.z_meas"),
         ("winch.l_w", "vessel.l_w"), ("winch.v_w", "vessel.v_w"), ("vessel.T", "winch.T"),
         ("vessel.T", "ring.f"), ("ring.f_meas", "obs.f_meas"), ("ref.y", "ctrl.f_ref"),
         ("obs.f_hat", "ctrl.f_fb"), ("ctrl.u", "winch.u"), ("ctrl.u", "obs.u")]
ORDER = ["wave", "ref", "winch", "vessel", "ring", "obs", "ctrl"]


def closed_loop(noise, seconds=3.0, obs_params=None, parameter_set="datasheet"):
    c = {
        "wave": registry.create("wave_sine", "wave", {"amplitude": 0.057, "period": 1.55}),
        "ref": registry.create("sine", "ref", {"bias": 5.0, "amplitude": 1.0, "period": 2.0}),
        "winch": registry.create("motor_winch", "winch", {"l_start": 0.1,
                                                          "parameter_set": parameter_set}),
        "vessel": registry.create("heave_vessel", "vessel", {}),
        "ring": registry.create("force_ring", "ring", {"noise_std": noise, "seed": 7,
                                                       "quantization": 0.001}),
        "obs": registry.create("force_observer", "obs", {"parameter_set": parameter_set,
                                                        **(obs_params or {})}),
        "ctrl": registry.create("force_controller", "ctrl", {"kp": 8.0, "ki": 0.0}),
    }
    loop = Loop(c, WIRES, ORDER)
    rows = []
    for k in range(int(seconds * 1000)):
        loop.step(1e-3)
        rows.append((loop.t, c["vessel"].T, c["ring"].f_meas, c["obs"].f_hat,
                     c["ref"].y, c["winch"].l_w, c["obs"].l_hat))
    return np.array(rows)


def test_estimate_error_well_below_measurement_noise():
    r = closed_loop(noise=0.2)[1000:]                    # after 1 s
    true, meas, est = r[:, 1], r[:, 2], r[:, 3]
    e_meas = math.sqrt(np.mean((meas - true) ** 2))
    e_est = math.sqrt(np.mean((est - true) ** 2))
    assert e_meas == pytest.approx(0.2, rel=0.1)         # the noise really is on
    assert e_est / e_meas < 0.35                         # ~ sqrt(omega_o h / 2) = 0.17 + tracking
    # and the loop still tracks the reference through the heave disturbance
    assert math.sqrt(np.mean((true - r[:, 4]) ** 2)) < 0.25


@pytest.mark.parametrize("parameter_set", ["datasheet", "identified"])
def test_model_copy_without_injection_follows_the_winch(parameter_set):
    """K = 0: the copy is driven only by u and must reproduce the winch's motion (it uses
    the plant's -K_f w; with the identified set's K_f = 0.46 the study's +K_f slip would
    not)."""
    r = closed_loop(noise=0.0, seconds=2.0, parameter_set=parameter_set,
                    obs_params={"K1": 0.0, "K2": 0.0, "K3": 0.0, "K4": 0.0})
    l_w, l_hat = r[:, 5], r[:, 6]
    # (the copy starts 0.36 mm off: it reads the start force through a rigid line)
    drift = (l_hat - l_hat[0]) - (l_w - l_w[0])
    assert np.max(np.abs(drift)) < 2e-5                  # m, over a 6 cm stroke
    assert np.ptp(l_w) > 0.05


def test_observer_init_is_bumpless():
    obs = registry.create("force_observer", "o", {"m": 0.64, "x0": 1.0})
    obs.setup_experiment(0.0)
    obs.enter_initialization_mode()
    obs.set({"f_meas": 4.2, "z_meas": 0.52})
    obs.exit_initialization_mode()
    assert obs.f_hat == pytest.approx(4.2)
    obs.do_step(0.0, 1e-3)
    assert obs.f_hat == pytest.approx(4.2, abs=1e-6)     # at rest, with the holding current


def test_the_studys_friction_sign_slip_would_make_the_copy_drift():
    """Put the study's +K_f w back into the copy (identified set, K_f = 0.46 N m s/rad)
    and the open-loop copy leaves the winch; with the plant's -K_f w it does not."""
    from cosim.models import observer as obs_mod

    drifts = {}
    for slip in (False, True):
        original = obs_mod.ForceObserver.initialize

        def initialize(self, _orig=original, _slip=slip):
            _orig(self)
            if _slip:                      # kernel constants: index 13 is K_f
                c = self._k.ptr.d.c
                c[13] = -c[13]

        obs_mod.ForceObserver.initialize = initialize
        try:
            r = closed_loop(noise=0.0, seconds=1.0, parameter_set="identified",
                            obs_params={"K1": 0.0, "K2": 0.0, "K3": 0.0, "K4": 0.0})
        finally:
            obs_mod.ForceObserver.initialize = original
        drift = (r[:, 6] - r[0, 6]) - (r[:, 5] - r[0, 5])
        drifts[slip] = float(np.max(np.abs(drift)))
    assert drifts[False] < 2e-5
    assert drifts[True] > 20 * drifts[False]
