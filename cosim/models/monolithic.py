"""Monolithic oracle: the whole heave rig as one ODE, integrated by ``solve_ivp``.

Written afresh from MODELS.md section 4 - it does not call the components - so that a
co-simulation of ``wave_sine + motor_winch + heave_vessel`` can be checked against it
(tests/models/test_models_fidelity.py).  Open loop: the analog command u(t) [V] and the
oscillator z(t) [m] are given functions of time.

State vector (SI; positions down from the roof):

    y = [q, xi, theta, w, i, x, v]      elastic line (``line="elastic"``)
    y = [q, xi, theta, w, i]            stiff line x = x0 + lambda theta  (``line="rigid"``;
                                        the thesis's stiff-line model with the drive loop)

with lambda = r n_s / N (line metres per shaft radian), alpha = lambda / eta (drum torque
per newton), and

    drive:  Tp1 q' = u - q,  w0 = clamp(Kp (q + Tz (u - q)/Tp1)) rpm,  e = w0 2pi/60/n_s - w
            u_a = PI with supply and current limits, xi' = e unless winding up
    motor:  L i' = -R i - K_E w + u_a,   J w' = -K_f w + K_T i - alpha T,   theta' = w
    line:   s = x0 + lambda theta - x,  T = max(0, k s + c (lambda w - v)) for s > 0
    mass:   m v' = m g + T - k1 (x - z - y0),  x' = v           (m > 0)
    m = 0:  c x' = k s + c lambda w - k1 (x - z - y0) while taut, else x = z + y0
            (integrated as the ODE; slack is not reached in the oracle's use)
    rigid:  (J + alpha m lambda) w' = -K_f w + K_T i
                                       - alpha (k1 (x0 + lambda theta - z - y0) - m g)
            (+ the oscillator-acceleration term, zero here as the line is rigid to the drum)

The derivative is a vector expression; solve_ivp with Radau (stiff: the drive loop has a
46 000 rad/s mode) at rtol 1e-8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp


@dataclass
class RigParameters:
    """Physical parameters (SI; datasheet motor of MODELS.md, geometry of the rig)."""
    # motor (Faulhaber 3564 K024B datasheet)
    R: float = 1.2
    KE: float = 0.02012
    Kf: float = 2.2918e-6
    L: float = 1.94e-4
    KT: float = 20.12e-3
    J: float = 3.4e-6
    N: float = 43.0          # gearhead
    eta: float = 0.7
    n_s: float = 1.0         # motor turns per modelled-shaft turn
    r: float = 0.04          # pulley radius
    # drive: target-speed filter, PI speed loop, limits
    Kp: float = 988.63       # rpm/V
    Tp1: float = 0.010566
    Tz: float = 0.0047011
    kp: float = 70.6907      # LQR-PID output for the datasheet motor
    ki: float = 10.0
    u_max: float = 10.0
    w_max: float = 10000.0   # rpm
    u_sup: float = 24.0
    i_max: float = 0.044 / 20.12e-3
    # vessel, spring, line
    m: float = 0.0
    k1: float = 50.0
    y0: float = 0.3
    x0: float = 0.8
    g: float = 9.81
    k: float = 2.0e4
    c: float = 100.0
    extra: dict = field(default_factory=dict)


def _drive(p: RigParameters, u, q, xi, w, i):
    u = min(max(u, -p.u_max), p.u_max)
    w0 = p.Kp * (q + p.Tz * (u - q) / p.Tp1)
    w0 = min(max(w0, -p.w_max), p.w_max)
    e = w0 * (2.0 * math.pi / 60.0) / p.n_s - w
    ua_free = p.kp * e + p.ki * xi
    ua = min(max(ua_free, -p.u_sup), p.u_sup)
    ua = min(max(ua, p.KE * w - p.R * p.i_max), p.KE * w + p.R * p.i_max)
    winding = ua != ua_free and e * (ua_free - ua) > 0
    return (u - q) / p.Tp1, (0.0 if winding else e), ua


def rhs_elastic(t, y, p: RigParameters, u_of_t, z_of_t):
    q, xi, th, w, i, x, v = y
    lam = p.r * p.n_s / p.N
    dq, dxi, ua = _drive(p, u_of_t(t), q, xi, w, i)
    z = z_of_t(t)
    s = p.x0 + lam * th - x
    T = max(0.0, p.k * s + p.c * (lam * w - v)) if s > 0 else 0.0
    di = (-p.R * i - p.KE * w + ua) / p.L
    dw = (-p.Kf * w + p.KT * i - lam / p.eta * T) / p.J
    if p.m > 0:
        dx, dv = v, p.g + (T - p.k1 * (x - z - p.y0)) / p.m
    else:
        dx = (p.k * s + p.c * lam * w - p.k1 * (x - z - p.y0)) / p.c
        dv = 0.0
    return [dq, dxi, w, dw, di, dx, dv]


def rhs_rigid(t, y, p: RigParameters, u_of_t, z_of_t):
    q, xi, th, w, i = y
    lam = p.r * p.n_s / p.N
    alpha = lam / p.eta
    dq, dxi, ua = _drive(p, u_of_t(t), q, xi, w, i)
    Ts = p.k1 * (p.x0 + lam * th - z_of_t(t) - p.y0) - p.m * p.g
    di = (-p.R * i - p.KE * w + ua) / p.L
    dw = (-p.Kf * w + p.KT * i - alpha * Ts) / (p.J + alpha * p.m * lam)
    return [dq, dxi, w, dw, di]


def static_state(p: RigParameters, l0: float, z0: float, u0: float = 0.0, line="elastic"):
    """Rest state for drum line l0 [m] and oscillator z0 [m]: held by the drive."""
    lam = p.r * p.n_s / p.N
    th = l0 / lam
    kk = p.k1 + p.k
    x = (p.m * p.g + p.k * (p.x0 + l0) + p.k1 * (z0 + p.y0)) / kk
    T = p.k * (p.x0 + l0 - x) if p.x0 + l0 - x > 0 else 0.0
    if line == "rigid":
        T = p.k1 * (p.x0 + l0 - z0 - p.y0) - p.m * p.g
    i = lam / p.eta * T / p.KT
    xi = p.R * i / p.ki
    y = [u0, xi, th, 0.0, i]
    return y + [x, 0.0] if line == "elastic" else y


def simulate(p: RigParameters, u_of_t, z_of_t, t_eval, l0: float, line="elastic",
             rtol=1e-8, atol=1e-10):
    """Integrate from rest at t_eval[0]; returns dict of arrays (time, l_w, T, x, w, i)."""
    t_eval = np.asarray(t_eval, float)
    y0 = static_state(p, l0, z_of_t(t_eval[0]), u_of_t(t_eval[0]), line)
    f = rhs_elastic if line == "elastic" else rhs_rigid
    sol = solve_ivp(f, (t_eval[0], t_eval[-1]), y0, method="Radau", t_eval=t_eval,
                    args=(p, u_of_t, z_of_t), rtol=rtol, atol=atol, max_step=1e-3)
    if not sol.success:
        raise RuntimeError(sol.message)
    lam = p.r * p.n_s / p.N
    th, w, i = sol.y[2], sol.y[3], sol.y[4]
    z = np.array([z_of_t(t) for t in sol.t])
    if line == "elastic":
        x, v = sol.y[5], sol.y[6]
        s = p.x0 + lam * th - x
        T = np.where(s > 0, np.maximum(0.0, p.k * s + p.c * (lam * w - v)), 0.0)
        if p.m == 0:
            T = p.k1 * (x - z - p.y0)
    else:
        x = p.x0 + lam * th
        T = p.k1 * (x - z - p.y0) - p.m * p.g
    return {"time": sol.t, "l_w": lam * th, "T": T, "x": x, "w": w, "i": i}
