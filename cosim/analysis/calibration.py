"""Force-ring calibration: linear least squares f = slope U + intercept.

U is the amplifier voltage (the file's unit, e.g. mV), f the hung weight's force
(N); the slope is in N per voltage unit, the intercept in N.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cosim.errors import UserError


@dataclass
class Calibration:
    """Result of :func:`fit_linear`: slope (N/unit of U), intercept (N), R^2 and more."""

    slope: float
    intercept: float
    r2: float
    residuals: np.ndarray = field(repr=False)
    slope_std: float = float("nan")
    intercept_std: float = float("nan")
    rms_residual: float = float("nan")
    n: int = 0

    def as_json(self, full: bool = False) -> dict:
        out = {"slope": self.slope, "intercept": self.intercept, "r2": self.r2}
        if full:
            out.update(slope_std=self.slope_std, intercept_std=self.intercept_std,
                       rms_residual=self.rms_residual, n=self.n,
                       residuals=[float(r) for r in self.residuals])
        return out

    def __call__(self, u):
        """Force (N) for voltage ``u``."""
        return self.slope * np.asarray(u, float) + self.intercept


def fit_linear(u, f, where: str = "") -> Calibration:
    """Least-squares line through (u, f); standard errors from the residual variance.

    Solved on centred, unit-scaled data (then mapped back), so that neither
    large offsets nor very large or very small magnitudes degrade the fit.
    """
    u = np.asarray(u, float)
    f = np.asarray(f, float)
    n = u.size
    if n < 2:
        raise UserError(f"{n} calibration point(s), need at least 2", where or None)
    if np.ptp(u) == 0:
        raise UserError("all voltages are equal; cannot fit a slope", where or None)
    u_mean, f_mean = float(np.mean(u)), float(np.mean(f))
    su = float(np.ptp(u))          # ranges, not standard deviations: no squares to underflow
    sf = float(np.ptp(f)) or 1.0
    if not su > 0:
        raise UserError("the voltages differ by too little to fit a slope", where or None)
    X = np.column_stack([(u - u_mean) / su, np.ones(n)])
    fs = (f - f_mean) / sf
    theta, *_ = np.linalg.lstsq(X, fs, rcond=None)
    res_s = fs - X @ theta
    ss_res = float(res_s @ res_s)
    ss_tot = float(fs @ fs)
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    slope = theta[0] * sf / su
    intercept = f_mean + sf * theta[1] - slope * u_mean
    if n > 2:   # covariance of (slope, intercept) from that of the scaled fit
        T = np.array([[sf / su, 0.0], [-u_mean * sf / su, sf]])
        cov = T @ (ss_res / (n - 2) * np.linalg.inv(X.T @ X)) @ T.T
        sd = np.sqrt(np.diag(cov))
    else:
        sd = np.array([np.nan, np.nan])
    return Calibration(slope=float(slope), intercept=float(intercept), r2=float(r2),
                       residuals=res_s * sf, slope_std=float(sd[0]), intercept_std=float(sd[1]),
                       rms_residual=float(np.sqrt(ss_res / n) * sf), n=n)


def calibrate_file(path: str, u_col: str = "voltage_mV", f_col: str = "force_N",
                   plot: str | None = None) -> Calibration:
    """Read ``path`` (columns ``u_col``, ``f_col``) and fit; optionally plot to ``plot``."""
    from cosim.analysis.data import read_columns

    d = read_columns(path, [u_col, f_col], min_samples=3, purpose="calibrate force-ring")
    cal = fit_linear(d[u_col], d[f_col], where=path)
    if plot:
        from cosim.analysis.plot import scatter_fit
        scatter_fit(plot, d[u_col], d[f_col], cal(d[u_col]), xlabel=u_col, ylabel=f_col,
                    title=f"force ring: f = {cal.slope:.6g} U + {cal.intercept:.6g}, "
                          f"R^2 = {cal.r2:.6f}")
    return cal
