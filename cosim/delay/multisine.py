"""``multisine``: a sum of sines at whole harmonics of ``period`` (a test reference).

    y(t) = offset + amplitude * sum_k sin(2 pi f_k t + phi_k)

The frequencies f_k = n_k / period [Hz] are ``count`` harmonics spread log-evenly over
[f_min, f_max] (see :func:`multisine_frequencies`), so any whole number of periods holds
whole cycles of each: the analysis is then free of leakage.  The phases phi_k are
uniform random from ``seed`` (numpy ``default_rng``), which keeps the crest factor low.
"""

from __future__ import annotations

import math

import numpy as np

from ..component import Integer, Real
from ..registry import register
from ..signals import Source


MAX_COUNT = 10_000          # sines in one multisine
MAX_HARMONIC = 10**12       # highest harmonic number f_max * period (int64 with margin)


def multisine_frequencies(period: float, f_min: float, f_max: float, count: int) -> np.ndarray:
    """Distinct harmonics of 1/period [Hz] in [f_min, f_max], about ``count``, log-spread."""
    if not (period > 0 and 0 < f_min <= f_max and 1 <= count <= MAX_COUNT):
        raise ValueError(f"need period > 0, 0 < f_min <= f_max, 1 <= count <= {MAX_COUNT}; "
                         f"got period={period}, f_min={f_min}, f_max={f_max}, count={count}")
    if not f_max * period <= MAX_HARMONIC:
        raise ValueError(f"f_max * period must be at most {MAX_HARMONIC:.0e} harmonics, got "
                         f"f_max={f_max} Hz, period={period} s")
    lo, hi = math.ceil(f_min * period - 1e-9), math.floor(f_max * period + 1e-9)
    if hi < lo:
        raise ValueError(f"no harmonic of 1/{period} s lies in [{f_min}, {f_max}] Hz")
    n = np.unique(np.round(np.geomspace(lo, hi, count)).astype(int))
    return n / period


def multisine_phases(count: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(0.0, 2 * math.pi, count)


@register
class Multisine(Source):
    """Multisine reference (amplitude per component, frequencies in Hz)."""

    type_name = "multisine"
    variables = [Real("period", "parameter", 20.0, "s", "base period: frequencies are n/period"),
                 Real("f_min", "parameter", 0.1, "Hz"), Real("f_max", "parameter", 2.0, "Hz"),
                 Integer("count", start=10, description="number of sines (about)"),
                 Real("amplitude", "parameter", 1.0, description="amplitude of each sine"),
                 Real("offset", "parameter", 0.0),
                 Integer("seed", start=0, description="random phases")] + Source.variables

    def check_parameters(self):
        self._f = multisine_frequencies(self.period, self.f_min, self.f_max, self.count)
        self._w = 2 * math.pi * self._f
        self._phi = multisine_phases(len(self._f), self.seed)

    def signal(self, t):
        return self.offset + self.amplitude * float(np.sin(self._w * t + self._phi).sum())
