"""``delay_estimator``: online delay from a reference to a measured signal.

Every ``update_every`` steps, over the last ``window`` seconds of ``meas`` and the
matching ``ref`` shifted by 0..``max_delay``, it computes the normalised
cross-correlation (means removed)

    rho(k) = sum_i m_i r_{i-k} / (|m| |r_k|),   k = 0 .. max_delay / dt   (whole steps)

takes the lag of its peak, refines it by a parabola through the peak and its two
neighbours (sub-step), and outputs ``delay`` = lag * dt [s] (meas lags ref: positive)
and ``rho`` (the peak correlation, 1 for a pure delay; low means: do not trust it).
Until a full window is in, ``delay`` holds ``delay_start`` and ``rho`` is 0.  The
reference must be rich enough (a multisine, waves) that the peak is unique.

A known disturbance (``disturbance: 1``, its signal on the input ``dist``, e.g. the
heave motion z [m]): ``meas`` also holds a response to it that is not in ``ref``.
Over a short window that response correlates with the reference's components near
its frequency (case-1 rig: 0.35 N at the 0.645 Hz heave against 0.1 N sines, one of
them at 0.7 Hz, 0.11 beat cycles per 2 s window), and the peak wanders (measured
0-100 ms, mean 42 ms, for the rig's 30.4 ms; differencing both signals still
leaves +-10 ms).  With ``disturbance: 1`` the window's ``dist`` and its rate
(d/dt, central differences), which span the response at one frequency in any
phase, are projected out of ``meas`` and of every shifted ``ref`` window before
correlating (a partial correlation), so rho(k) is the correlation of what is left:
measured 30.3 +- 0.3 ms under heave.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from ..component import Integer, NativeComponent, Real
from ..registry import register
from .transport import history_steps


def _basis(n: int, regressors) -> np.ndarray:
    """Orthonormal columns spanning a constant and ``regressors`` (n x p), rank-checked."""
    cols = [np.ones(n)]
    if regressors is not None:
        reg = np.asarray(regressors, float).reshape(n, -1)
        cols += list(reg.T)
    q, r = np.linalg.qr(np.column_stack(cols))
    d = np.abs(np.diag(r))
    keep = d > 1e-10 * max(d.max(), 1e-300)     # a zero or repeated regressor adds nothing
    return q[:, keep]


def xcorr_delay(ref: np.ndarray, meas: np.ndarray, max_lag: int,
                regressors=None) -> tuple[float, float]:
    """(lag in samples, peak rho) of ``meas`` behind ``ref``.

    ``ref`` has ``max_lag`` more samples than ``meas`` at its start (it reaches back
    further); both end at the same instant.  ``regressors`` (n x p, aligned with
    ``meas``): signals projected out of ``meas`` and of each shifted ``ref`` window
    before correlating (the mean always is).
    """
    n = len(meas)
    if len(ref) != n + max_lag:
        raise ValueError(f"ref needs {n + max_lag} samples, has {len(ref)}")
    q = _basis(n, regressors)
    m = meas - q @ (q.T @ meas)
    # c[j] = sum_i ref[j + i] m[i]  -> lag k = max_lag - j  (m is orthogonal to q, so
    # correlating with the projected ref window gives the same)
    c = np.correlate(ref, m, "valid")
    # normalise each lag by the norm of its projected ref window: |r|^2 - |q^T r|^2
    csq = np.concatenate(([0.0], np.cumsum(ref * ref)))
    s2 = csq[n:] - csq[:-n]
    qr = np.array([np.correlate(ref, q[:, i], "valid") for i in range(q.shape[1])])
    var = np.maximum(s2 - (qr * qr).sum(axis=0), 0.0)
    denom = np.sqrt(var) * math.sqrt(float(m @ m))
    rho = np.divide(c, denom, out=np.zeros_like(c), where=denom > 0)[::-1]  # index = lag
    k = int(np.argmax(rho))
    lag = float(k)
    if 0 < k < len(rho) - 1:
        a, b, d = rho[k - 1], rho[k], rho[k + 1]
        curv = a - 2 * b + d
        if curv < 0:
            lag += 0.5 * (a - d) / curv
    return lag, float(rho[k])


@register
class DelayEstimator(NativeComponent):
    """Online delay estimate [s] of ``meas`` behind ``ref`` (cross-correlation)."""

    type_name = "delay_estimator"
    variables = [
        Real("window", "parameter", 2.0, "s", "correlation window"),
        Real("max_delay", "parameter", 0.1, "s", "largest delay looked for"),
        Integer("update_every", start=10, description="steps between estimates"),
        Real("delay_start", "parameter", 0.0, "s", "output until a window is full"),
        Integer("disturbance", start=0,
                description="1: project dist and its rate out before correlating"),
        Real("ref", "input", 0.0, description="reference (e.g. force asked for)"),
        Real("meas", "input", 0.0, description="measured (e.g. force delivered)"),
        Real("dist", "input", 0.0, description="known disturbance (e.g. heave motion), "
                                               "used with disturbance = 1"),
        Real("delay", "output", 0.0, "s", "estimated delay of meas behind ref"),
        Real("rho", "output", 0.0, description="peak normalised correlation (0..1)"),
    ]

    def check_parameters(self):
        for key in ("window", "max_delay"):
            if not (math.isfinite(getattr(self, key)) and getattr(self, key) > 0):
                raise ValueError(f"{key} must be a time > 0 s, got {getattr(self, key)}")
        if self.update_every < 1:
            raise ValueError(f"update_every must be >= 1, got {self.update_every}")
        if self.disturbance not in (0, 1):
            raise ValueError(f"disturbance must be 0 or 1, got {self.disturbance}")

    def initialize(self):
        self._ref = self._meas = None
        self._count = 0
        self.delay, self.rho = self.delay_start, 0.0

    def step(self, t, dt):
        if self._ref is None:
            self._n = max(3, int(round(history_steps(self, "window", dt))))
            self._lag = max(2, int(math.ceil(history_steps(self, "max_delay", dt, self._n))))
            self._ref = deque(maxlen=self._n + self._lag)
            self._meas = deque(maxlen=self._n)
            self._dist = deque(maxlen=self._n)
        self._ref.append(self.ref)
        self._meas.append(self.meas)
        self._dist.append(self.dist)
        self._count += 1
        if len(self._ref) == self._ref.maxlen and self._count % self.update_every == 0:
            reg = None
            if self.disturbance:
                d = np.fromiter(self._dist, float)
                reg = np.column_stack([d, np.gradient(d)])
            lag, rho = xcorr_delay(np.fromiter(self._ref, float), np.fromiter(self._meas, float),
                                   self._lag, reg)
            if rho > 0:
                self.delay, self.rho = lag * dt, rho
