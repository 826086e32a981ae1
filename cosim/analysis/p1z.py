"""One-pole-one-zero model of the drive's target-speed calculation (MODELS.md section 4).

w0 / u_ai (s) = Kp (1 + Tz s) / (1 + Tp1 s), u_ai the analog input (V), w0 the
target speed (the data's unit, e.g. rpm; Kp is then rpm/V), Tz and Tp1 in s.

Fit: ARX least squares for a start value, then output-error least squares
(scipy.optimize.least_squares) on the first half of the record; the model is
then simulated over the whole record from rest (initial state at equilibrium
with the first input sample) and the fit % is computed on the second half:
100 (1 - ||y - y_model|| / ||y - mean(y)||).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import scipy.signal

from cosim.errors import UserError

HOLDS = ("zoh", "zoh-prior", "foh")


def simulate(u: np.ndarray, dt: float, Kp: float, Tz: float, Tp1: float,
             hold: str = "zoh", y0_rest: bool = True) -> np.ndarray:
    """Output of Kp (1 + Tz s)/(1 + Tp1 s) for input samples ``u`` every ``dt`` s.

    ``hold``: ``zoh`` - sample k is held over [t_k, t_k+1) (a DAC updated when
    sampled); ``zoh-prior`` - sample k was held over (t_k-1, t_k] (a cosim
    recording of a component's input, or a logger of the command applied since
    the last sample); ``foh`` - the input is linear between samples.
    The filter state starts at equilibrium with ``u[0]`` (``y0_rest``) or at 0.
    """
    u = np.asarray(u, float)
    phi = np.exp(-dt / Tp1)
    if hold == "zoh":
        b = [0.0, 1.0 - phi]
    elif hold == "zoh-prior":
        b = [1.0 - phi, 0.0]
    elif hold == "foh":
        beta = 1.0 - (Tp1 / dt) * (1.0 - phi)
        b = [beta, 1.0 - phi - beta]
    else:
        raise ValueError(f"hold must be one of {HOLDS}")
    # x: first-order lag state, x' = (u - x)/Tp1; y = Kp (Tz/Tp1 u + (1 - Tz/Tp1) x)
    # x[k] = phi x[k-1] + b0 u[k] + b1 u[k-1]; choose the past x[-1] (with u[-1] = u[0])
    # so that x[0] is the wanted initial state
    x0 = u[0] if y0_rest else 0.0
    x_past = (x0 - (b[0] + b[1]) * u[0]) / phi
    zi = scipy.signal.lfiltic(b, [1.0, -phi], y=[x_past], x=[u[0]])
    x, _ = scipy.signal.lfilter(b, [1.0, -phi], u, zi=zi)
    return Kp * ((Tz / Tp1) * u + (1.0 - Tz / Tp1) * x)


def arx_start(u: np.ndarray, y: np.ndarray, dt: float) -> tuple[float, float, float]:
    """Start values (Kp, Tz, Tp1) from y[k] = a y[k-1] + b0 u[k] + b1 u[k-1]."""
    X = np.column_stack([y[:-1], u[1:], u[:-1]])
    try:
        (a, b0, b1), *_ = np.linalg.lstsq(X, y[1:], rcond=None)
    except np.linalg.LinAlgError:
        a = b0 = b1 = np.nan
    if not (0.0 < a < 1.0) or not np.isfinite(b0 + b1):
        a = np.exp(-1.0 / 20.0)  # fallback: pole at 20 samples
        Kp = float(np.dot(u, y) / max(np.dot(u, u), 1e-300))
        return Kp, 0.0, -dt / np.log(a)
    Tp1 = -dt / np.log(a)
    Kp = (b0 + b1) / (1.0 - a)
    Tz = b0 * Tp1 / Kp if Kp != 0 else 0.0
    return float(Kp), float(Tz), float(Tp1)


@dataclass
class P1zFit:
    """Fitted Kp (y unit / u unit), Tz (s), Tp1 (s), fit % on validation and identification."""

    Kp: float
    Tz: float
    Tp1: float
    fit_percent: float
    fit_percent_identification: float
    std: dict = field(default_factory=dict)
    y_model: np.ndarray | None = field(default=None, repr=False)
    n_identification: int = 0

    def as_json(self) -> dict:
        return {"Kp": self.Kp, "Tz": self.Tz, "Tp1": self.Tp1,
                "fit_percent": self.fit_percent}


def fit(t: np.ndarray, u: np.ndarray, y: np.ndarray, hold: str = "zoh",
        where: str = "") -> P1zFit:
    """Fit the model on the first half of (t [s], u, y), validate on the second half."""
    t = np.asarray(t, float)
    u = np.asarray(u, float)
    y = np.asarray(y, float)
    n = t.size
    if n < 20:
        raise UserError(f"{n} samples, need at least 20 for identify p1z", where or None)
    dt = float(np.median(np.diff(t)))
    half = n // 2
    ui, yi = u[:half], y[:half]
    if np.ptp(ui) == 0:
        raise UserError("the input is constant in the identification half; "
                        "need an exciting input (steps, chirp, noise)", where or None)
    su = float(np.max(np.abs(u))) or 1.0    # fit on unit-scaled data: Kp = Kp' sy / su
    sy = float(np.max(np.abs(y))) or 1.0
    u, y, ui, yi = u / su, y / sy, ui / su, yi / sy
    Kp0, Tz0, Tp10 = arx_start(ui, yi, dt)
    Tp_min, Tp_max = dt / 50.0, max(10.0 * (t[-1] - t[0]), 10 * dt)
    Tp10 = float(np.clip(Tp10, 2 * Tp_min, Tp_max / 2))

    def resid(p):
        return simulate(ui, dt, p[0], p[1], p[2], hold) - yi

    sol = scipy.optimize.least_squares(
        resid, [Kp0, Tz0, Tp10], bounds=([-np.inf, -np.inf, Tp_min], [np.inf, np.inf, Tp_max]),
        x_scale=[max(abs(Kp0), 1e-12), max(Tp10, dt), max(Tp10, dt)], method="trf",
        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    Kp, Tz, Tp1 = (float(v) for v in sol.x)
    std = _std_from_jacobian(sol, ["Kp", "Tz", "Tp1"])
    y_model = simulate(u, dt, Kp, Tz, Tp1, hold)
    from cosim.analysis.data import fit_percent
    return P1zFit(Kp=Kp * sy / su, Tz=Tz, Tp1=Tp1,
                  fit_percent=fit_percent(y[half:], y_model[half:]),
                  fit_percent_identification=fit_percent(yi, y_model[:half]),
                  std={**std, "Kp": std["Kp"] * sy / su}, y_model=y_model * sy,
                  n_identification=half)


def _std_from_jacobian(sol, names: list[str]) -> dict:
    """Standard deviations sqrt(diag(s^2 (J'J)^-1)), s^2 = SSR/(N - p)."""
    J = sol.jac
    m, p = J.shape
    s2 = 2.0 * sol.cost / max(m - p, 1)
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
        sd = np.sqrt(np.abs(np.diag(cov)))
    except np.linalg.LinAlgError:
        sd = np.full(p, np.inf)
    return {k: float(v) for k, v in zip(names, sd)}


def fit_file(path: str, time_col: str = "time", u_col: str = "u_ai", y_col: str = "w0",
             hold: str = "zoh", plot: str | None = None) -> P1zFit:
    """Read ``path`` and :func:`fit`; optionally plot measured vs model to ``plot``."""
    from cosim.analysis.data import read_columns

    d = read_columns(path, [u_col, y_col], time=time_col, min_samples=20,
                     purpose="identify p1z")
    res = fit(d[time_col], d[u_col], d[y_col], hold=hold, where=path)
    if plot:
        from cosim.analysis.plot import measured_vs_model
        t = d[time_col]
        measured_vs_model(plot, t, [
            {"ylabel": u_col, "measured": d[u_col], "model": d[u_col], "label": "input"},
            {"ylabel": y_col, "measured": d[y_col], "model": res.y_model,
             "label": f"model (validation fit {res.fit_percent:.1f} %)"}],
            title=f"p1z: Kp={res.Kp:.5g}, Tz={res.Tz:.4g} s, Tp1={res.Tp1:.4g} s",
            split=float(t[res.n_identification]))
    return res
