"""Grey-box identification of the DC motor and the drive's speed loop.

Model (MODELS.md section 4, free shaft, no line load), input target speed w0
(rad/s), outputs shaft speed w (rad/s) and armature current i (A):

    xi_d  = w0 - w
    J_m w_d = -K_f w + K_T i
    L_a i_d = -R_a i - K_E w + u_a,   u_a = kp (w0 - w) + ki xi

Parameters: R_a (ohm), K_E (V.s/rad), K_f (N.m.s/rad), L_a (H), K_T (N.m/A),
J_m (kg.m2), kp (V.s/rad), ki (V/rad). Only six combinations are identifiable
from w0 -> (w, i): R_a/L_a, (K_E + kp)/L_a, kp/L_a, ki/L_a, K_f/J_m, K_T/J_m.
So some parameters must be fixed: by default R_a, K_E, K_f, L_a, K_T are
estimated with J_m, kp and ki known (``fixed``). A non-identifiable choice is a
UserError naming the parameters involved.

Output-error fit (scipy.optimize.least_squares, log-parameters) on the first
half of the record with the input linear (FOH, default) or held (ZOH) between
samples and the model starting at rest (the record should start at rest; the
drive must stay out of its voltage and current limits, the model is linear); fit % per output on the second half. Standard deviations
come from the Jacobian with the residual variance of each output.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal

from cosim.analysis.data import fit_percent
from cosim.analysis.motor_params import DATASHEET, IDENTIFIED
from cosim.errors import UserError

NAMES = ("R_a", "K_E", "K_f", "L_a", "K_T", "J_m", "kp", "ki")
UNITS = {"R_a": "ohm", "K_E": "V.s/rad", "K_f": "N.m.s/rad", "L_a": "H", "K_T": "N.m/A",
         "J_m": "kg.m2", "kp": "V.s/rad", "ki": "V/rad"}
DEFAULT_FREE = ("R_a", "K_E", "K_f", "L_a", "K_T")


def speed_scale(unit: str, option: str = "--speed-unit") -> float:
    """Factor from ``unit`` (rad/s or rpm) to rad/s; a UserError names ``option``."""
    u = unit.strip().lower()
    if u in ("rad/s", "rad_s", "rads"):
        return 1.0
    if u in ("rpm", "r/min", "1/min"):
        return 2 * np.pi / 60.0
    raise UserError(f"unknown speed unit '{unit}', expected rad/s or rpm", option)


def parse_assignments(text: str, opt: str) -> dict:
    """'J_m=3.4e-6,kp=0.05' -> {'J_m': 3.4e-6, 'kp': 0.05}."""
    out = {}
    for part in text.split(","):
        if not part.strip():
            continue
        key, sep, val = part.partition("=")
        key = key.strip()
        if not sep or key not in NAMES:
            raise UserError(f"expected NAME=VALUE with NAME one of {', '.join(NAMES)}, "
                            f"got {part.strip()!r}", opt)
        try:
            out[key] = float(val)
        except ValueError:
            raise UserError(f"'{key}' needs a number, got {val.strip()!r}", opt) from None
        if not out[key] > 0:
            raise UserError(f"'{key}' must be > 0", opt)
    return out


def state_space(p: dict, target: tuple | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C): states [xi, w, i], input w0 (rad/s), outputs [w, i].

    With ``target = (Kp, Tz, Tp1)`` the input is the analog voltage u_ai (V) and
    the drive's target filter w0 = Kp (1 + Tz s)/(1 + Tp1 s) u_ai (Kp in rad/s
    per V of the modelled shaft) is prepended: states [q, xi, w, i].
    """
    R, KE, Kf, L, KT, J, kp, ki = (p[k] for k in NAMES)
    A = np.array([[0.0, -1.0, 0.0],
                  [0.0, -Kf / J, KT / J],
                  [ki / L, -(KE + kp) / L, -R / L]])
    B = np.array([[1.0], [0.0], [kp / L]])
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    if target is None:
        return A, B, C
    Kt, Tz, Tp1 = target
    g = Tz / Tp1
    # w0 = Kt (1 - g) q + Kt g u, q' = (u - q)/Tp1
    A4 = np.zeros((4, 4))
    A4[0, 0] = -1.0 / Tp1
    A4[1:, 1:] = A
    A4[1:, 0] = B[:, 0] * Kt * (1.0 - g)
    B4 = np.concatenate([[[1.0 / Tp1]], B * Kt * g])
    C4 = np.concatenate([np.zeros((2, 1)), C], axis=1)
    return A4, B4, C4


def discretize(A, B, dt: float, hold: str = "foh"):
    """(Ad, Bd, Dd_state) so that x[k+1] = Ad x[k] + Bd u[k] for z = x - Dd_state u.

    ``zoh``: sample k held over [t_k, t_k+1) (Dd_state = 0); ``zoh-prior``: sample
    k was held over (t_k-1, t_k]; ``foh``: input linear between samples. For the
    last two the state is shifted, z = x - G u, so the output gets a direct term C G u.
    """
    n, m = A.shape[0], B.shape[1]
    if hold == "zoh":
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = A * dt, B * dt
        E = scipy.linalg.expm(M)
        return E[:n, :n], E[:n, n:], np.zeros((n, m))
    if hold == "zoh-prior":  # x[k+1] = Phi x[k] + G u[k+1]
        Phi, G, _ = discretize(A, B, dt, "zoh")
        return Phi, Phi @ G, G
    if hold != "foh":
        raise ValueError("hold must be zoh, zoh-prior or foh")
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n:n + m] = A * dt, B * dt
    M[n:n + m, n + m:] = np.eye(m)
    E = scipy.linalg.expm(M)
    Phi, G1, G2 = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    return Phi, Phi @ G2 + G1 - G2, G2


def simulate(p: dict, w0: np.ndarray, dt: float, hold: str = "foh",
             target: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(w, i) for target-speed samples ``w0`` (rad/s) every ``dt`` s, from rest.

    ``hold``: the target speed between samples is linear (``foh``, default: a
    measured or filtered target) or held (``zoh``, ``zoh-prior``; see
    :func:`discretize`). ``target``: the input is the analog voltage (V), see
    :func:`state_space`.
    """
    A, B, C = state_space(p, target)
    Ad, Bd, G2 = discretize(A, B, dt, hold)
    if not np.all(np.isfinite(Ad)) or np.max(np.abs(np.linalg.eigvals(Ad))) > 1.0 + 1e-9:
        bad = np.full(w0.shape, 1e6)
        return bad, bad
    out = []
    for row in C:
        num, den = scipy.signal.ss2tf(Ad, Bd, row[None, :], row[None, :] @ G2)
        out.append(scipy.signal.lfilter(num[0], den, w0))
    return out[0], out[1]


@dataclass
class MotorFit:
    """Estimated and fixed parameters, standard deviations (free only), fit % per output."""

    parameters: dict
    std: dict
    fixed: list
    fit_percent: dict
    fit_percent_identification: dict
    noise_std: dict
    w_model: np.ndarray | None = field(default=None, repr=False)
    i_model: np.ndarray | None = field(default=None, repr=False)
    n_identification: int = 0
    nfev: int = 0

    def as_json(self) -> dict:
        return {"parameters": self.parameters, "std": self.std, "fixed": self.fixed,
                "units": {k: UNITS[k] for k in self.parameters},
                "fit_percent": self.fit_percent,
                "fit_percent_identification": self.fit_percent_identification,
                "noise_std": self.noise_std}


def identify(t, w0, w, i, free=None, fixed=None, start=None, hold: str = "foh",
             target: tuple | None = None, where: str = "") -> MotorFit:
    """Estimate the ``free`` parameters from t (s), w0, w (rad/s), i (A).

    ``fixed``: values of the parameters not estimated (all of NAMES must be
    covered by free + fixed). ``start``: start values for free ones (default:
    the better of the datasheet and identified sets of MODELS.md). ``target``:
    (Kp [rad/s per V], Tz [s], Tp1 [s]) of a known target filter; ``w0`` is then
    the analog voltage (V), e.g. with the p1z model from ``identify p1z``.
    """
    t, w0, w, i = (np.asarray(a, float) for a in (t, w0, w, i))
    free = list(free or DEFAULT_FREE)
    fixed = dict(fixed or {})
    unknown = [k for k in free if k not in NAMES]
    if unknown:
        raise UserError(f"unknown parameter(s) {', '.join(unknown)}; "
                        f"expected some of {', '.join(NAMES)}", "--free")
    both = [k for k in free if k in fixed]
    if both:
        raise UserError(f"{', '.join(both)} both free and fixed", "--fixed")
    missing = [k for k in NAMES if k not in free and k not in fixed]
    if missing:
        raise UserError(f"give values for the parameters that are not estimated: "
                        f"{', '.join(missing)} (e.g. --fixed " +
                        ",".join(f"{k}=..." for k in missing) + ")", "--fixed")
    n = t.size
    if n < 40:
        raise UserError(f"{n} samples, need at least 40 for identify motor", where or None)
    dt = float(np.median(np.diff(t)))
    half = n // 2
    if np.ptp(w0[:half]) == 0:
        raise UserError("target speed is constant in the identification half; "
                        "need steps or another exciting input", where or None)
    ys = [w[:half], i[:half]]
    scale = np.array([max(np.std(y), 1e-12) for y in ys])

    def params_of(theta):
        p = dict(fixed)
        p.update({k: float(np.exp(v)) for k, v in zip(free, theta)})
        return p

    def resid(theta, weights):
        wm, im = simulate(params_of(theta), w0[:half], dt, hold, target)
        return np.concatenate([(wm - ys[0]) * weights[0], (im - ys[1]) * weights[1]])

    starts = [start] if start else [DATASHEET | {"kp": 1.0, "ki": 10.0},
                                    IDENTIFIED | {"kp": 1.0, "ki": 10.0}]
    weights = 1.0 / scale
    best = None
    for s in starts:
        s = {**DATASHEET, "kp": 1.0, "ki": 10.0, **s}
        th0 = np.log([s[k] for k in free])
        try:
            sol = scipy.optimize.least_squares(resid, th0, args=(weights,), method="trf",
                                               x_scale=1.0, max_nfev=400 * len(free),
                                               xtol=1e-10, ftol=1e-10)
        except (ValueError, np.linalg.LinAlgError):
            continue
        if best is None or sol.cost < best.cost:
            best = sol
    if best is None:
        raise UserError("the fit failed from every start value; give --start", where or None)
    # reweight by the estimated noise of each output and refine once
    r = resid(best.x, np.ones(2))
    noise = np.array([np.std(r[:half]), np.std(r[half:])])
    weights = 1.0 / np.maximum(noise, 1e-12 * scale)
    best = scipy.optimize.least_squares(resid, best.x, args=(weights,), method="trf",
                                        jac="3-point", max_nfev=200 * len(free),
                                        xtol=1e-12, ftol=1e-12)
    r = resid(best.x, np.ones(2))
    noise = np.array([np.std(r[:half]), np.std(r[half:])])
    Jw = best.jac  # already weighted by 1/noise (up to the refined noise estimate)
    _check_identifiable(Jw, free, where)
    cov = np.linalg.inv(Jw.T @ Jw) * (2 * best.cost / max(Jw.shape[0] - len(free), 1))
    p = params_of(best.x)
    std = {k: float(p[k] * np.sqrt(abs(cov[j, j]))) for j, k in enumerate(free)}
    wm, im = simulate(p, w0, dt, hold, target)
    return MotorFit(parameters={k: p[k] for k in NAMES}, std=std, fixed=sorted(fixed),
                    fit_percent={"w": fit_percent(w[half:], wm[half:]),
                                 "i": fit_percent(i[half:], im[half:])},
                    fit_percent_identification={"w": fit_percent(w[:half], wm[:half]),
                                                "i": fit_percent(i[:half], im[:half])},
                    noise_std={"w": float(noise[0]), "i": float(noise[1])},
                    w_model=wm, i_model=im, n_identification=half, nfev=best.nfev)


def _check_identifiable(J: np.ndarray, free: list, where: str) -> None:
    """UserError if the Jacobian (log-parameters) is near rank deficient; names the culprits.

    Threshold: smallest/largest singular value < 1e-4 (a well-posed fit on
    rig-like data is around 1e-3 to 1e-1; a true null direction, computed by
    finite differences, comes out around 1e-5).
    """
    u, s, vt = np.linalg.svd(J, full_matrices=False)
    if s[0] == 0 or s[-1] / s[0] < 1e-4:
        v = vt[-1]
        involved = [free[j] for j in np.argsort(-np.abs(v)) if abs(v[j]) > 0.2]
        raise UserError("parameters not identifiable from these data: "
                        f"{', '.join(involved)} trade off against each other (at most "
                        "R_a/L_a, (K_E+kp)/L_a, kp/L_a, ki/L_a, K_f/J_m, K_T/J_m are "
                        "determined, and a stiff speed loop, kp >> K_E, hides K_E and R_a); "
                        "fix one of them with --fixed", where or None)


def identify_file(path: str, time_col="time", w0_col="w0", w_col="w", i_col="i",
                  free=None, fixed=None, start=None, speed_scale: float = 1.0,
                  input_scale: float | None = None, hold: str = "foh",
                  target: tuple | None = None, plot: str | None = None) -> MotorFit:
    """Read ``path`` and :func:`identify`.

    ``speed_scale`` converts the speed column to rad/s of the modelled shaft,
    ``input_scale`` the target-speed column (default: same as ``speed_scale``;
    for a target in motor rpm with a pulley-side model use 2 pi / 60 / 43).
    ``target``: (Kp [target unit per V], Tz, Tp1) - the input column is then the
    analog voltage and ``input_scale`` converts Kp instead.
    """
    if input_scale is None:
        input_scale = speed_scale
    u_scale = input_scale
    if target is not None:
        target = (target[0] * input_scale, float(target[1]), float(target[2]))
        u_scale = 1.0
    from cosim.analysis.data import read_columns

    d = read_columns(path, [w0_col, w_col, i_col], time=time_col, min_samples=40,
                     purpose="identify motor")
    res = identify(d[time_col], d[w0_col] * u_scale, d[w_col] * speed_scale, d[i_col],
                   free=free, fixed=fixed, start=start, hold=hold, target=target, where=path)
    if plot:
        from cosim.analysis.plot import measured_vs_model
        t = d[time_col]
        measured_vs_model(plot, t, [
            {"ylabel": f"{w_col} [rad/s]", "measured": d[w_col] * speed_scale,
             "model": res.w_model, "label": f"model (fit {res.fit_percent['w']:.1f} %)"},
            {"ylabel": f"{i_col} [A]", "measured": d[i_col], "model": res.i_model,
             "label": f"model (fit {res.fit_percent['i']:.1f} %)"}],
            title="grey-box motor + speed loop: measured vs model",
            split=float(t[res.n_identification]))
    return res
