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
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from ..component import Integer, NativeComponent, Real
from ..registry import register


def xcorr_delay(ref: np.ndarray, meas: np.ndarray, max_lag: int) -> tuple[float, float]:
    """(lag in samples, peak rho) of ``meas`` behind ``ref``.

    ``ref`` has ``max_lag`` more samples than ``meas`` at its start (it reaches back
    further); both end at the same instant.
    """
    n = len(meas)
    if len(ref) != n + max_lag:
        raise ValueError(f"ref needs {n + max_lag} samples, has {len(ref)}")
    m = meas - meas.mean()
    # c[j] = sum_i ref[j + i] m[i]  -> lag k = max_lag - j
    c = np.correlate(ref, m, "valid")
    # normalise each lag by the norm of its ref window (means removed)
    csum = np.concatenate(([0.0], np.cumsum(ref)))
    csq = np.concatenate(([0.0], np.cumsum(ref * ref)))
    s1 = csum[n:] - csum[:-n]
    s2 = csq[n:] - csq[:-n]
    var = np.maximum(s2 - s1 * s1 / n, 0.0)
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
        Real("ref", "input", 0.0, description="reference (e.g. force asked for)"),
        Real("meas", "input", 0.0, description="measured (e.g. force delivered)"),
        Real("delay", "output", 0.0, "s", "estimated delay of meas behind ref"),
        Real("rho", "output", 0.0, description="peak normalised correlation (0..1)"),
    ]

    def check_parameters(self):
        for key in ("window", "max_delay"):
            if not (math.isfinite(getattr(self, key)) and getattr(self, key) > 0):
                raise ValueError(f"{key} must be a time > 0 s, got {getattr(self, key)}")
        if self.update_every < 1:
            raise ValueError(f"update_every must be >= 1, got {self.update_every}")

    def initialize(self):
        self._ref = self._meas = None
        self._count = 0
        self.delay, self.rho = self.delay_start, 0.0

    def step(self, t, dt):
        if self._ref is None:
            self._n = max(3, int(round(self.window / dt)))
            self._lag = max(2, int(math.ceil(self.max_delay / dt)))
            self._ref = deque(maxlen=self._n + self._lag)
            self._meas = deque(maxlen=self._n)
        self._ref.append(self.ref)
        self._meas.append(self.meas)
        self._count += 1
        if len(self._ref) == self._ref.maxlen and self._count % self.update_every == 0:
            lag, rho = xcorr_delay(np.fromiter(self._ref, float), np.fromiter(self._meas, float),
                                   self._lag)
            if rho > 0:
                self.delay, self.rho = lag * dt, rho
