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
half of the record with the input held between samples (ZOH) and the model
starting at rest; fit % per output on the second half. Standard deviations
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


def speed_scale(unit: str) -> float:
    """Factor from ``unit`` (rad/s or rpm) to rad/s."""
    u = unit.strip().lower()
    if u in ("rad/s", "rad_s", "rads"):
        return 1.0
    if u in ("rpm", "r/min", "1/min"):
        return 2 * np.pi / 60.0
    raise UserError(f"unknown speed unit '{unit}', expected rad/s or rpm", "--speed-unit")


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


def state_space(p: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) for states [xi, w, i], input w0, outputs [w, i]."""
    R, KE, Kf, L, KT, J, kp, ki = (p[k] for k in NAMES)
    A = np.array([[0.0, -1.0, 0.0],
                  [0.0, -Kf / J, KT / J],
                  [ki / L, -(KE + kp) / L, -R / L]])
    B = np.array([[1.0], [0.0], [kp / L]])
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return A, B, C


def simulate(p: dict, w0: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(w, i) for target-speed samples ``w0`` (rad/s, held over each ``dt`` s), from rest."""
    A, B, C = state_space(p)
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A * dt
    M[:n, n:] = B * dt
    E = scipy.linalg.expm(M)
    Ad, Bd = E[:n, :n], E[:n, n:]
    if not np.all(np.isfinite(Ad)) or np.max(np.abs(np.linalg.eigvals(Ad))) > 1.0 + 1e-9:
        bad = np.full(w0.shape, 1e6)
        return bad, bad
    out = []
    for row in C:
        num, den = scipy.signal.ss2tf(Ad, Bd, row[None, :], np.zeros((1, 1)))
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


def identify(t, w0, w, i, free=None, fixed=None, start=None, where: str = "") -> MotorFit:
    """Estimate the ``free`` parameters from t (s), w0, w (rad/s), i (A).

    ``fixed``: values of the parameters not estimated (all of NAMES must be
    covered by free + fixed). ``start``: start values for free ones (default:
    the better of the datasheet and identified sets of MODELS.md).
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
        wm, im = simulate(params_of(theta), w0[:half], dt)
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
    wm, im = simulate(p, w0, dt)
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
        raise UserError("parameters not identifiable from speed and current: "
                        f"{', '.join(involved)} can trade off against each other "
                        "(only R_a/L_a, (K_E+kp)/L_a, kp/L_a, ki/L_a, K_f/J_m, K_T/J_m are "
                        "determined); fix one of them with --fixed", where or None)


def identify_file(path: str, time_col="time", w0_col="w0", w_col="w", i_col="i",
                  free=None, fixed=None, start=None, speed_scale: float = 1.0,
                  plot: str | None = None) -> MotorFit:
    """Read ``path`` and :func:`identify`; ``speed_scale`` converts the speed columns to rad/s."""
    from cosim.analysis.data import read_columns

    d = read_columns(path, [w0_col, w_col, i_col], time=time_col, min_samples=40,
                     purpose="identify motor")
    res = identify(d[time_col], d[w0_col] * speed_scale, d[w_col] * speed_scale, d[i_col],
                   free=free, fixed=fixed, start=start, where=path)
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
