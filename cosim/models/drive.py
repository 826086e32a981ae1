"""Motor-winch drive: equations, parameter sets and parameter handling.

The equations below are implemented once, in C (``cosim/models/kernels/drive.c``), and
that kernel is called by the winch component, the force observer's model copy and the
``motor_winch`` FMU.  This module holds what is Python-side: the parameter sets, the
variable declarations, the parameter checks and the (offline) gain design.

Coordinates and signs
---------------------
* ``theta`` [rad], ``w`` [rad/s]: angle and speed of the *modelled shaft*.  Positive
  rotation winds line in (pulls the vessel down, towards the winch).
* ``shaft_ratio`` n_s: motor revolutions per revolution of the modelled shaft.  For the
  ``datasheet`` set the modelled shaft is the motor (n_s = 1); the ``identified`` set is a
  grey-box fit that lumps gearhead and pulley, so its shaft is the pulley (n_s = N = 43).
* ``gear_ratio`` N: motor revolutions per pulley revolution (43).
* line wound in on the drum  l = r theta n_s / N  [m], its rate  v = r w n_s / N  [m/s].
* load torque of the line tension T >= 0 [N] on the modelled shaft
  tau_L = r T n_s / (N eta)  [N m]  (eta: gear efficiency, applied as a plain divisor in
  both power directions - a sizing simplification, not an energy model).

Equations (MODELS.md section 4), states ``[q, xi, theta, w, i]``::

    u_in   = clamp(u, -u_max, u_max)                              analog input [V]
    Tp1 dq/dt = u_in - q                                           target filter state [V]
    w0     = clamp(Kp (q + Tz/Tp1 (u_in - q)), -w_max, w_max)      target motor speed [rpm]
             (= Kp (1 + Tz s)/(1 + Tp1 s) u_in)
    w0s    = w0 * 2 pi / 60 / n_s                                  target in shaft units [rad/s]
    e      = w0s - w
    ua_pi  = kp_drive e + ki_drive xi                              drive PI output [V]
    u_a    = clamp(ua_pi, -u_supply, u_supply), then clamp to
             [K_E w - R_a i_max, K_E w + R_a i_max]                (current limit: the steady
                                                                   current cannot exceed i_max)
    dxi/dt = e, except 0 while limited in the direction of e      (conditional anti-windup)
    L_a di/dt = -R_a i - K_E w + u_a
    J dw/dt   = -K_f w + K_T i - tau_L
    dtheta/dt = w

The speed-loop gains are the output of the LQR-PID tuning of Yu & Hwang (2004)
(:func:`lqr_pid_gains`, Q = diag(100, 5000, 0), R = 1), computed for each parameter set
on its own model; the drive is PI only, so the derivative gain is dropped.
"""

from __future__ import annotations

import math

from . import kernels   # bound at import: an FMU's reloaded copy never mixes cffi instances

RPM = 2.0 * math.pi / 60.0     # rad/s per rpm
INTEGRATORS = ("exact", "rk4")

#: built-in parameter sets.  Electrical/mechanical values from MODELS.md section 4.
PARAMETER_SETS: dict[str, dict[str, float]] = {
    "datasheet": {  # Faulhaber 3564 K024B, motor shaft
        "R_a": 1.2, "K_E": 0.02012, "K_f": 2.2918e-6, "L_a": 1.94e-4, "K_T": 20.12e-3,
        "J_m": 3.4e-6,
        "gear_ratio": 43.0, "gear_efficiency": 0.7, "shaft_ratio": 1.0,
        # continuous torque 44 mNm / K_T
        "i_max": 0.044 / 20.12e-3,
        # lqr_pid_gains(...) of this set (ki, kp); kd = 1.96e-3 dropped
        "drive_kp": 70.6907, "drive_ki": 10.0,
        # RK4 substep / switch-search grid: the closed speed loop has a mode at ~46 000 rad/s
        "max_substep": 4e-5,
    },
    "identified": {  # grey box from rig data; lumps gearhead and pulley (shaft = pulley)
        "R_a": 0.3915, "K_E": 0.0309, "K_f": 0.4611, "L_a": 0.0042, "K_T": 1.5120,
        "J_m": 0.00213,
        "gear_ratio": 43.0, "gear_efficiency": 1.0, "shaft_ratio": 43.0,
        # the lumped 'current' is not a physical current (friction alone needs ~7 A at full
        # speed), so no current limit is imposed by default
        "i_max": 1.0e3,
        "drive_kp": 70.5646, "drive_ki": 10.0,
        # closed speed loop mode at ~3 500 rad/s
        "max_substep": 2.5e-4,
    },
}

#: the drive's analog-voltage -> target-speed calculation (MODELS.md section 4)
TARGET_DEFAULTS = {"Kp_target": 988.63, "Tp1": 0.010566, "Tz": 0.0047011,
                   "u_max": 10.0, "w_max": 10000.0, "u_supply": 24.0, "r": 0.04}

MOTOR_KEYS = ("R_a", "K_E", "K_f", "L_a", "K_T", "J_m", "gear_ratio", "gear_efficiency",
              "shaft_ratio", "i_max", "drive_kp", "drive_ki", "max_substep")


def motor_parameter_variables():
    """The ``Real`` parameter declarations shared by ``motor_winch`` and ``force_observer``.

    Motor parameters start as NaN, meaning "take it from ``parameter_set``"; any value
    given overrides the set.
    """
    from ..component import Real, String
    nan = float("nan")
    units = {"R_a": "ohm", "K_E": "V.s/rad", "K_f": "N.m.s/rad", "L_a": "H", "K_T": "N.m/A",
             "J_m": "kg.m2", "gear_ratio": "1", "gear_efficiency": "1", "shaft_ratio": "1",
             "i_max": "A", "drive_kp": "V.s/rad", "drive_ki": "V/rad", "max_substep": "s"}
    desc = {"R_a": "armature resistance", "K_E": "back-EMF constant (modelled shaft)",
            "K_f": "viscous friction (modelled shaft)", "L_a": "armature inductance",
            "K_T": "torque constant (modelled shaft)", "J_m": "inertia of the modelled shaft",
            "gear_ratio": "motor revolutions per pulley revolution",
            "gear_efficiency": "gearhead efficiency (load torque divisor)",
            "shaft_ratio": "motor revolutions per modelled-shaft revolution (1: motor, 43: pulley)",
            "i_max": "drive current limit", "drive_kp": "drive speed-loop proportional gain",
            "drive_ki": "drive speed-loop integral gain",
            "max_substep": "largest internal step: RK4 substep, or grid interval of the exact step's switch search"}
    out = [String("parameter_set", start="datasheet",
                  description="built-in motor parameters: datasheet | identified")]
    out += [Real(k, "parameter", nan, units[k], desc[k] + " (NaN: from parameter_set)")
            for k in MOTOR_KEYS]
    out += [Real("Kp_target", "parameter", TARGET_DEFAULTS["Kp_target"], "rpm/V",
                 "analog input -> target speed gain (motor rpm per V)"),
            Real("Tp1", "parameter", TARGET_DEFAULTS["Tp1"], "s", "target-speed filter pole"),
            Real("Tz", "parameter", TARGET_DEFAULTS["Tz"], "s", "target-speed filter zero"),
            Real("u_max", "parameter", TARGET_DEFAULTS["u_max"], "V", "analog input limit (+-)"),
            Real("w_max", "parameter", TARGET_DEFAULTS["w_max"], "rpm",
                 "target motor speed limit (+-), configured maximum"),
            Real("u_supply", "parameter", TARGET_DEFAULTS["u_supply"], "V",
                 "armature voltage limit (+-)"),
            Real("r", "parameter", TARGET_DEFAULTS["r"], "m", "pulley radius")]
    return out


def integrator_variable():
    """The ``integrator`` parameter of ``motor_winch`` and ``force_observer``."""
    from ..component import String
    return String("integrator", start="exact",
                  description="exact: piecewise matrix-exponential step with the limit "
                              "switches located inside the step | rk4: RK4 substeps")


def resolve_motor_parameters(comp) -> None:
    """Fill NaN motor parameters of ``comp`` from its ``parameter_set``; check them.

    Called at creation and again at initialization: a parameter still holding the
    value the set filled in earlier is refilled from the *current* set, so a
    ``parameter_set`` changed after creation (an exported FMU or a remote server gets
    its parameters set after instantiation) takes effect; values given explicitly
    (different from the filled ones) are kept."""
    if comp.integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, "
                         f"got '{comp.integrator}'")
    try:
        ps = PARAMETER_SETS[comp.parameter_set]
    except KeyError:
        raise ValueError(f"parameter_set must be one of {', '.join(PARAMETER_SETS)}, "
                         f"got '{comp.parameter_set}'") from None
    filled = comp.__dict__.get("_motor_filled") or {}
    now = {}
    for k in MOTOR_KEYS:
        v = getattr(comp, k)
        if math.isnan(v) or (k in filled and v == filled[k]):
            now[k] = float(ps[k])
            setattr(comp, k, now[k])
    comp._motor_filled = now
    for k in ("R_a", "L_a", "K_T", "J_m", "gear_ratio", "gear_efficiency", "shaft_ratio",
              "i_max", "max_substep", "Tp1", "u_max", "w_max", "u_supply", "r"):
        if not getattr(comp, k) > 0:
            raise ValueError(f"{k} must be > 0, got {getattr(comp, k)}")
    for k in ("Tz", "K_f", "K_E", "drive_kp", "drive_ki"):
        if not getattr(comp, k) >= 0:
            raise ValueError(f"{k} must be >= 0, got {getattr(comp, k)}")
    for k in MOTOR_KEYS + ("Kp_target", "Tp1", "Tz", "r"):
        if not math.isfinite(getattr(comp, k)):
            raise ValueError(f"{k} must be a finite number, got {getattr(comp, k)}")


def motor_params(comp):
    """The resolved motor/drive parameters of ``comp`` as the kernel's
    ``cosim_motor_params`` struct."""
    return kernels.struct("cosim_motor_params", {k: float(getattr(comp, k)) for k in PARAMS_STRUCT})


#: fields of the C struct cosim_motor_params
PARAMS_STRUCT = MOTOR_KEYS + ("Kp_target", "Tp1", "Tz", "u_max", "w_max", "u_supply", "r")


def lqr_pid_gains(R_a, K_E, K_f, L_a, K_T, J_m, Q=(100.0, 5000.0, 0.0), Rw=1.0):
    """LQR-PID speed-loop gains (Yu & Hwang 2004) for w/u_a = c/(s^2 + a s + b).

    Augmented state z = [e, e_d, e_dd] (e = w0 - w); returns (k_i, k_p, k_d) = -K of the
    LQR state feedback on the input derivative.  Units: k_p V/(rad/s), k_i V/rad,
    k_d V s^2/rad.  (Offline helper; needs numpy/scipy.)
    """
    import numpy as np
    from scipy.linalg import solve_continuous_are
    c = K_T / (L_a * J_m)
    a = (L_a * K_f + R_a * J_m) / (L_a * J_m)
    b = (R_a * K_f + K_T * K_E) / (L_a * J_m)
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -b, -a]])
    B = np.array([[0.0], [0.0], [-c]])
    P = solve_continuous_are(A, B, np.diag(Q), np.array([[Rw]]))
    K = (B.T @ P) / Rw
    ki, kp, kd = (-K[0]).tolist()
    return ki, kp, kd
