"""Motor-winch physics shared by the winch component and the force observer's model copy.

Everything here is plain floats and ``math`` so it can be ported line by line to C
(the FMU port of ``motor_winch`` uses these equations).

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

RPM = 2.0 * math.pi / 60.0     # rad/s per rpm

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
        # RK4 substep: the closed speed loop has a mode at ~46 000 rad/s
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
            "max_substep": "largest internal RK4 substep"}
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
                  description="exact: matrix-exponential step while no drive limit is active, "
                              "RK4 substeps otherwise | rk4: RK4 substeps always")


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


def motor_constants(comp) -> tuple:
    """Constants tuple used by :func:`motor_rhs` (precomputed once per run)."""
    n_s, N = comp.shaft_ratio, comp.gear_ratio
    return (comp.u_max, comp.Tp1, comp.Tz / comp.Tp1, comp.Kp_target, comp.w_max,
            RPM / n_s, comp.drive_kp, comp.drive_ki, comp.u_supply, comp.R_a * comp.i_max,
            comp.R_a, comp.K_E, comp.L_a, comp.K_f, comp.K_T,
            comp.r * n_s / (N * comp.gear_efficiency),   # tau_L per N of tension
            comp.r * n_s / N)                            # line metres per shaft radian


def motor_rhs(c, q, xi, w, i, u_in, T, J):
    """Derivatives (dq, dxi, dtheta, dw, di) and the armature voltage u_a.

    ``c`` from :func:`motor_constants`, ``u_in`` the already clamped analog input [V],
    ``T`` the line tension [N] acting on the drum, ``J`` the inertia on the modelled
    shaft [kg m^2] (the observer adds the reflected vessel mass).
    """
    (_, Tp1, tz_tp1, Kp, w_max, rpm_s, kp, ki, u_sup, ri_max, R, KE, L, Kf, KT,
     tau_per_N, _) = c
    du = u_in - q
    w0 = Kp * (q + tz_tp1 * du)
    if w0 > w_max:
        w0 = w_max
    elif w0 < -w_max:
        w0 = -w_max
    e = w0 * rpm_s - w
    ua_pi = kp * e + ki * xi
    ua = ua_pi
    if ua > u_sup:
        ua = u_sup
    elif ua < -u_sup:
        ua = -u_sup
    emf = KE * w
    if ua > emf + ri_max:
        ua = emf + ri_max
    elif ua < emf - ri_max:
        ua = emf - ri_max
    dxi = e
    if ua != ua_pi and e * (ua_pi - ua) > 0.0:
        dxi = 0.0
    return du / Tp1, dxi, w, (-Kf * w + KT * i - tau_per_N * T) / J, (ua - R * i - emf) / L, ua


def clamp_input(c, u: float) -> float:
    """The analog command clamped to the drive's input range +-u_max [V]."""
    u_max = c[0]
    return u_max if u > u_max else (-u_max if u < -u_max else u)


def target_speed(c, q, u_in) -> float:
    """Target motor speed [rpm] for filter state q [V] and analog input u_in [V]."""
    w0 = c[3] * (q + c[2] * (u_in - q))
    return max(-c[4], min(c[4], w0))


def substeps_for(dt: float, max_substep: float) -> int:
    """Number of equal RK4 substeps so that none is longer than ``max_substep``."""
    return max(1, int(math.ceil(dt / max_substep - 1e-9)))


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


def drive_rk4(c, q, xi, th, w, i, u_in, n, h, J, T0, kT=0.0, inj=None):
    """Advance the drive/motor states by ``n`` RK4 substeps of ``h`` seconds.

    The line tension on the drum is affine in the shaft angle, T = T0 + kT theta (the
    winch passes its held input T0 = T, kT = 0; the observer's stiff-line model passes
    the spring law).  ``inj = (a, b, c, d)`` are constant terms added to the derivatives
    of (xi, theta, w, i) - an observer's output injection K_j f_tilde, with the residual
    sampled at the start of the step and held over it.  Returns (q, xi, theta, w, i).

    Same arithmetic as :func:`motor_rhs` (which stays the reference), with the constants
    in locals because this is the hot loop of the rig (4 n evaluations per step).
    """
    (_, Tp1, tz_tp1, Kp, w_max, rpm_s, kp, ki, u_sup, ri_max, R, KE, L, Kf, KT,
     tau_per_N, _) = c
    g1, g2, g3, g4 = inj if inj is not None else (0.0, 0.0, 0.0, 0.0)

    # the right-hand side of motor_rhs written out once, evaluated at the four RK4 stage
    # points (no function calls in the hot loop); same operations in the same order
    h2 = 0.5 * h
    h6 = h / 6.0
    advance = (h2, h2, h, 0.0)   # where the next stage point lies along this stage's slope
    for _ in range(n):
        qs, xs, ts, ws, is_ = q, xi, th, w, i
        ka, kb, kc, kd, ke = [], [], [], [], []
        for hs in advance:
            du = u_in - qs
            w0 = Kp * (qs + tz_tp1 * du)
            if w0 > w_max:
                w0 = w_max
            elif w0 < -w_max:
                w0 = -w_max
            e = w0 * rpm_s - ws
            ua_pi = kp * e + ki * xs
            ua = ua_pi
            if ua > u_sup:
                ua = u_sup
            elif ua < -u_sup:
                ua = -u_sup
            emf = KE * ws
            if ua > emf + ri_max:
                ua = emf + ri_max
            elif ua < emf - ri_max:
                ua = emf - ri_max
            if ua != ua_pi and e * (ua_pi - ua) > 0.0:
                e = 0.0
            a = du / Tp1
            b = e + g1
            cc = ws + g2
            d = (-Kf * ws + KT * is_ - tau_per_N * (T0 + kT * ts)) / J + g3
            ee = (ua - R * is_ - emf) / L + g4
            ka.append(a)
            kb.append(b)
            kc.append(cc)
            kd.append(d)
            ke.append(ee)
            if hs:
                qs = q + hs * a
                xs = xi + hs * b
                ts = th + hs * cc
                ws = w + hs * d
                is_ = i + hs * ee
        q += h6 * (ka[0] + 2.0 * (ka[1] + ka[2]) + ka[3])
        xi += h6 * (kb[0] + 2.0 * (kb[1] + kb[2]) + kb[3])
        th += h6 * (kc[0] + 2.0 * (kc[1] + kc[2]) + kc[3])
        w += h6 * (kd[0] + 2.0 * (kd[1] + kd[2]) + kd[3])
        i += h6 * (ke[0] + 2.0 * (ke[1] + ke[2]) + ke[3])
    return q, xi, th, w, i


# -- exact discretization of the unclamped drive ------------------------------------------
#
# While no limit is active (|w0| <= w_max, |ua_pi| <= u_supply, |ua_pi - K_E w| <= R_a i_max,
# hence no anti-windup either) the drive/motor equations are linear with inputs held over
# the step (u_in, the tension T0 + kT theta, the observer's injection):
#
#     dX/dt = A X + b,   X = [q, xi, theta, w, i]
#
# and the step is exact:  X(tau) = X0 + Gamma(tau) (A X0 + b),  Gamma(tau) = int_0^tau e^{As} ds,
# i.e. X(h) = X0 + Gamma(h) f(X0), f the (unclamped) right-hand side at the start.  The
# analog input is clamped before the step (u_in is a held input), so an input beyond
# +-u_max needs no fallback.  The clamps are checked on the exact solution:
#
# * w0 is affine in q and q relaxes monotonically to u_in (nothing else drives it), so
#   |w0| <= w_max at both ends of the step means over the whole step;
# * y1 = ua_pi and y2 = ua_pi - K_E w are linear functionals, y(tau) = y(0) + g(tau) . f(X0)
#   with g = c^T Gamma(tau), so  y(tau) - y(0) = sum_k f_k g_k(tau)  lies between
#   sum_k min(f_k Gmin_k, f_k Gmax_k) and sum_k max(f_k Gmin_k, f_k Gmax_k), where
#   Gmin_k <= 0 <= Gmax_k are the extremes of g_k over [0, dt] (a sum of maxima bounds the
#   maximum of the sum), tabulated once per (parameters, dt) on a grid of spacing
#   dt / (32 n) <= max_substep / 32 (the fast drive mode moves < 0.06 rad between grid
#   points; the extremes are widened by 2 % of their range to cover the samples' miss of
#   a peak, < 0.05 % of the oscillation).  If that range leaves a limit (in particular if
#   a limit is active at the start), the step is taken with the RK4 substeps instead
#   (saturation behaves exactly as before).
#   Signed extremes matter: after a command step the PI output decays fast from its
#   start value towards the end value, far from any straight line between them.
#
# expm is a scaling-and-squaring Pade (6, 6) (Moler & Van Loan's "method 3", the error of
# the approximant < 4e-16 for a scaled norm <= 1/2), written in plain floats with a fixed
# order of operations so that the C port (fmus/common/cosim_expm.h) gives the same bits.

EXACT_GRID = 32           # grid points per RK4 substep for the extremes of g
EXACT_MARGIN = 0.02       # the extremes of g are widened by this share of their range
INTEGRATORS = ("exact", "rk4")


def _matmul(a, b, n):
    out = []
    for r in range(n):
        ar = a[r]
        row = []
        for col in range(n):
            s = 0.0
            for k in range(n):
                s += ar[k] * b[k][col]
            row.append(s)
        out.append(row)
    return out


def _solve(a, b, n):
    """Solve a x = b (n x n, b n x n) by Gaussian elimination with partial pivoting."""
    a = [list(r) for r in a]
    b = [list(r) for r in b]
    for k in range(n):
        p = k
        big = abs(a[k][k])
        for r in range(k + 1, n):
            if abs(a[r][k]) > big:
                big = abs(a[r][k])
                p = r
        if p != k:
            a[k], a[p] = a[p], a[k]
            b[k], b[p] = b[p], b[k]
        piv = a[k][k]
        for r in range(k + 1, n):
            f = a[r][k] / piv
            if f != 0.0:
                ar, ak = a[r], a[k]
                for col in range(k, n):
                    ar[col] -= f * ak[col]
                br, bk = b[r], b[k]
                for col in range(n):
                    br[col] -= f * bk[col]
    x = [[0.0] * n for _ in range(n)]
    for k in range(n - 1, -1, -1):
        ak = a[k]
        for col in range(n):
            s = b[k][col]
            for j in range(k + 1, n):
                s -= ak[j] * x[j][col]
            x[k][col] = s / ak[k]
    return x


def expm(m):
    """Matrix exponential of the square matrix ``m`` (list of rows), plain floats."""
    n = len(m)
    nrm = 0.0
    for col in range(n):
        s = 0.0
        for r in range(n):
            s += abs(m[r][col])
        if s > nrm:
            nrm = s
    sq = 0
    if nrm > 0.5:
        sq = math.frexp(2.0 * nrm)[1]          # nrm / 2**sq < 1/2
    x = [[math.ldexp(v, -sq) for v in row] for row in m]
    num = [[1.0 if r == col else 0.0 for col in range(n)] for r in range(n)]
    den = [list(row) for row in num]
    p = [list(row) for row in num]
    c = 1.0
    for k in range(1, 7):
        c = c * (7 - k) / (k * (13 - k))       # Pade (6, 6) coefficients
        p = _matmul(p, x, n)
        sgn = c if k % 2 == 0 else -c
        for r in range(n):
            nr, dr, pr = num[r], den[r], p[r]
            for col in range(n):
                nr[col] += c * pr[col]
                dr[col] += sgn * pr[col]
    f = _solve(den, num, n)
    for _ in range(sq):
        f = _matmul(f, f, n)
    return f


def drive_matrix(c, J, kT=0.0):
    """The 5 x 5 matrix A of the unclamped drive (states q, xi, theta, w, i)."""
    (_, Tp1, tz_tp1, Kp, _, rpm_s, kp, ki, _, _, R, KE, L, Kf, KT, tau_per_N, _) = c
    a = Kp * (1.0 - tz_tp1) * rpm_s            # d(w0 in rad/s)/dq
    return [[-1.0 / Tp1, 0.0, 0.0, 0.0, 0.0],
            [a, 0.0, 0.0, -1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, -(tau_per_N * kT) / J, -Kf / J, KT / J],
            [kp * a / L, ki / L, 0.0, (-kp - KE) / L, -R / L]]


def balance(a):
    """Diagonal similarity by powers of two (exact) that evens out row and column norms
    (EISPACK ``balanc`` without permutations).  Returns (D^-1 a D, d) with d = diag(D)."""
    n = len(a)
    a = [list(r) for r in a]
    d = [1.0] * n
    done = False
    while not done:
        done = True
        for k in range(n):
            c = 0.0
            r = 0.0
            for j in range(n):
                if j != k:
                    c += abs(a[j][k])
                    r += abs(a[k][j])
            if c == 0.0 or r == 0.0:
                continue
            g = r / 2.0
            f = 1.0
            s = c + r
            while c < g:
                f *= 2.0
                c *= 4.0
            g = r * 2.0
            while c >= g:
                f /= 2.0
                c /= 4.0
            if (c + r) / f < 0.95 * s:
                done = False
                d[k] *= f
                for j in range(n):
                    a[k][j] /= f
                    a[j][k] *= f
    return a, d


def _gamma(A, tau):
    """(e^{A tau}, int_0^tau e^{As} ds) from the exponential of [[A, I], [0, 0]] tau.

    A is balanced first (exact power-of-two scaling: the drive's matrix mixes volts,
    amperes and rad/s, and its norm is ~500 times its spectral radius)."""
    Ab, d = balance(A)
    m = [[Ab[r][col] * tau for col in range(5)] + [tau if col == r else 0.0 for col in range(5)]
         for r in range(5)]
    m += [[0.0] * 10 for _ in range(5)]
    e = expm(m)
    # undo the similarity: X = D Xb D^-1
    P = [[e[r][col] * d[r] / d[col] for col in range(5)] for r in range(5)]
    G = [[e[r][5 + col] * d[r] / d[col] for col in range(5)] for r in range(5)]
    return P, G


def exact_tables(c, J, kT, dt, n):
    """Table of the exact step over ``dt``: Gamma(dt) (25, row-major), then for y1 and y2
    in turn Gmax (5) and Gmin (5), the extremes of c^T Gamma(tau) over 0 <= tau <= dt.

    ``n`` is the RK4 substep count for dt; the grid has EXACT_GRID n intervals.
    """
    kp, ki, KE = c[6], c[7], c[11]
    A = drive_matrix(c, J, kT)
    _, G = _gamma(A, dt)
    N = EXACT_GRID * n
    Pd, Gd = _gamma(A, dt / N)
    a = A[1][0]
    rows = ([kp * a, ki, 0.0, -kp, 0.0],       # y1 = ua_pi
            [kp * a, ki, 0.0, -kp - KE, 0.0])  # y2 = ua_pi - K_E w
    # the grid recursion written out (this is the table's cost); the sums in the order
    # of _dot_col: rg(tau + d) = rg + rp Gamma(d),  rp(tau + d) = rp e^{A d}
    (g00, g01, g02, g03, g04,
     g10, g11, g12, g13, g14,
     g20, g21, g22, g23, g24,
     g30, g31, g32, g33, g34,
     g40, g41, g42, g43, g44) = (v for row in Gd for v in row)
    (p00, p01, p02, p03, p04,
     p10, p11, p12, p13, p14,
     p20, p21, p22, p23, p24,
     p30, p31, p32, p33, p34,
     p40, p41, p42, p43, p44) = (v for row in Pd for v in row)
    ext = []
    for cr in rows:
        r0, r1, r2, r3, r4 = cr                # c^T e^{A tau}
        s0 = s1 = s2 = s3 = s4 = 0.0            # c^T Gamma(tau)
        x0 = x1 = x2 = x3 = x4 = 0.0            # max
        m0 = m1 = m2 = m3 = m4 = 0.0            # min
        for _ in range(N):
            s0, s1, s2, s3, s4, r0, r1, r2, r3, r4 = (
                s0 + (r0 * g00 + r1 * g10 + r2 * g20 + r3 * g30 + r4 * g40),
                s1 + (r0 * g01 + r1 * g11 + r2 * g21 + r3 * g31 + r4 * g41),
                s2 + (r0 * g02 + r1 * g12 + r2 * g22 + r3 * g32 + r4 * g42),
                s3 + (r0 * g03 + r1 * g13 + r2 * g23 + r3 * g33 + r4 * g43),
                s4 + (r0 * g04 + r1 * g14 + r2 * g24 + r3 * g34 + r4 * g44),
                r0 * p00 + r1 * p10 + r2 * p20 + r3 * p30 + r4 * p40,
                r0 * p01 + r1 * p11 + r2 * p21 + r3 * p31 + r4 * p41,
                r0 * p02 + r1 * p12 + r2 * p22 + r3 * p32 + r4 * p42,
                r0 * p03 + r1 * p13 + r2 * p23 + r3 * p33 + r4 * p43,
                r0 * p04 + r1 * p14 + r2 * p24 + r3 * p34 + r4 * p44)
            if s0 > x0:
                x0 = s0
            elif s0 < m0:
                m0 = s0
            if s1 > x1:
                x1 = s1
            elif s1 < m1:
                m1 = s1
            if s2 > x2:
                x2 = s2
            elif s2 < m2:
                m2 = s2
            if s3 > x3:
                x3 = s3
            elif s3 < m3:
                m3 = s3
            if s4 > x4:
                x4 = s4
            elif s4 < m4:
                m4 = s4
        gmax = (x0, x1, x2, x3, x4)
        gmin = (m0, m1, m2, m3, m4)
        # widened by EXACT_MARGIN of the range (covers the samples' miss of a peak)
        ext += [x + EXACT_MARGIN * (x - m) for x, m in zip(gmax, gmin)]
        ext += [m - EXACT_MARGIN * (x - m) for x, m in zip(gmax, gmin)]
    return tuple(v for row in G for v in row) + tuple(ext)


def _dot_col(row, m, col):
    s = 0.0
    for k in range(5):
        s += row[k] * m[k][col]
    return s


def drive_exact(c, tab, q, xi, th, w, i, u_in, J, T0, kT=0.0, g1=0.0, g2=0.0, g3=0.0, g4=0.0):
    """One exact step (table from :func:`exact_tables`), or None if a limit is or may
    become active during it (the caller then takes the RK4 substeps of :func:`drive_rk4`).

    Same arguments and right-hand side as :func:`drive_rk4` (T = T0 + kT theta, injection
    g1..g4 into xi, theta, w, i held over the step).  Returns (q, xi, theta, w, i, u_a),
    u_a the armature voltage at the end (= ua_pi, no limit active).

    (Tried and dropped: RK4 substeps while limited, then an exact jump over the rest of
    the step.  It resolves the lightly damped drive mode exactly after coarse RK4 substeps
    across the limit, and the mix made the rig ~100 times more sensitive to last-bit
    perturbations - e.g. libcosim's dt = t(n+1) - t(n) - than RK4 or the true dynamics.)
    """
    (_, Tp1, tz_tp1, Kp, w_max, rpm_s, kp, ki, u_sup, ri_max, R, KE, L, Kf, KT,
     tau_per_N, _) = c
    du = u_in - q
    w0 = Kp * (q + tz_tp1 * du)
    if w0 > w_max or w0 < -w_max:
        return None
    e = w0 * rpm_s - w
    y1 = kp * e + ki * xi
    emf = KE * w
    y2 = y1 - emf
    if y1 > u_sup or y1 < -u_sup or y2 > ri_max or y2 < -ri_max:
        return None
    (G00, G01, G02, G03, G04, G10, G11, G12, G13, G14, G20, G21, G22, G23, G24,
     G30, G31, G32, G33, G34, G40, G41, G42, G43, G44,
     P10, P11, P12, P13, P14, M10, M11, M12, M13, M14,
     P20, P21, P22, P23, P24, M20, M21, M22, M23, M24) = tab
    f0 = du / Tp1
    f1 = e + g1
    f2 = w + g2
    f3 = (-Kf * w + KT * i - tau_per_N * (T0 + kT * th)) / J + g3
    f4 = (y1 - R * i - emf) / L + g4
    # range of y1 - y1(0) and y2 - y2(0) over the step: sum of the signed extremes
    if f0 > 0.0:
        up1 = f0 * P10
        lo1 = f0 * M10
        up2 = f0 * P20
        lo2 = f0 * M20
    else:
        up1 = f0 * M10
        lo1 = f0 * P10
        up2 = f0 * M20
        lo2 = f0 * P20
    if f1 > 0.0:
        up1 += f1 * P11
        lo1 += f1 * M11
        up2 += f1 * P21
        lo2 += f1 * M21
    else:
        up1 += f1 * M11
        lo1 += f1 * P11
        up2 += f1 * M21
        lo2 += f1 * P21
    if f2 > 0.0:
        up1 += f2 * P12
        lo1 += f2 * M12
        up2 += f2 * P22
        lo2 += f2 * M22
    else:
        up1 += f2 * M12
        lo1 += f2 * P12
        up2 += f2 * M22
        lo2 += f2 * P22
    if f3 > 0.0:
        up1 += f3 * P13
        lo1 += f3 * M13
        up2 += f3 * P23
        lo2 += f3 * M23
    else:
        up1 += f3 * M13
        lo1 += f3 * P13
        up2 += f3 * M23
        lo2 += f3 * P23
    if f4 > 0.0:
        up1 += f4 * P14
        lo1 += f4 * M14
        up2 += f4 * P24
        lo2 += f4 * M24
    else:
        up1 += f4 * M14
        lo1 += f4 * P14
        up2 += f4 * M24
        lo2 += f4 * P24
    if (y1 + up1 > u_sup or y1 + lo1 < -u_sup or y2 + up2 > ri_max
            or y2 + lo2 < -ri_max):
        return None
    q1 = q + (G00 * f0 + G01 * f1 + G02 * f2 + G03 * f3 + G04 * f4)
    xi1 = xi + (G10 * f0 + G11 * f1 + G12 * f2 + G13 * f3 + G14 * f4)
    th1 = th + (G20 * f0 + G21 * f1 + G22 * f2 + G23 * f3 + G24 * f4)
    w1 = w + (G30 * f0 + G31 * f1 + G32 * f2 + G33 * f3 + G34 * f4)
    i1 = i + (G40 * f0 + G41 * f1 + G42 * f2 + G43 * f3 + G44 * f4)
    w0 = Kp * (q1 + tz_tp1 * (u_in - q1))
    if w0 > w_max or w0 < -w_max:
        return None
    z1 = kp * (w0 * rpm_s - w1) + ki * xi1
    return q1, xi1, th1, w1, i1, z1
