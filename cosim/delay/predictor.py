"""``poly_predictor``: a motion predicted ahead by the loop delay (delay compensation).

The last p + 1 samples x_0 (now), x_1 (one step ago) ... x_p, taken at t, t - h, ...,
t - p h (h the step), fix the polynomial of order p (``order``, 1..3) through them; the
prediction is its value at t + tau (Lagrange extrapolation),

    x_pred = sum_j w_j x_j,   w_j = prod_{m != j} (tau + m h) / ((m - j) h).

The same weights predict ``v`` (velocity, or any second channel).  tau is ``delay``
[s], or the input ``tau`` when ``adaptive`` is 1 (wire a delay_estimator to it), clipped
to [0, ``max_delay``]; ``max_tau_rate`` [s/s] limits how fast the tau in use follows,
starting from 0 (bumpless: a step in tau, at the start or in the estimate, would
otherwise step the prediction by tau times the motion's rate).
For x = A sin(w t) the error is at most
A w^(p+1) prod_j (tau + j h) / (p+1)!  (the Lagrange remainder), ~ A (w tau)^(p+1) / (p+1)!
when h << tau: small for w tau << 1, and growing with the order when w tau > 1.
Until p + 1 samples are in, a lower order is used.

The weights grow fast with tau / h (order 3 at tau = 20 h: |w| up to ~1800), so the
predictor amplifies step-to-step content: in the test hybrid loop (tests/delay) order
3 at 20 ms / 1 ms made a velocity-coupled loop diverge where orders 1-2 reduced the
error 13x and 210x.  Prefer order 1-2 unless tau is a few steps.
"""

from __future__ import annotations

import math
from collections import deque

from ..component import Integer, NativeComponent, Real
from ..registry import register


def lagrange_weights(order: int, tau: float, h: float) -> list[float]:
    """Weights w_j (j = 0 now .. order) extrapolating samples at -j h to +tau."""
    nodes = [-j * h for j in range(order + 1)]
    out = []
    for j, tj in enumerate(nodes):
        w = 1.0
        for m, tm in enumerate(nodes):
            if m != j:
                w *= (tau - tm) / (tj - tm)
        out.append(w)
    return out


@register
class PolyPredictor(NativeComponent):
    """x_pred(t) = x(t + tau) by polynomial extrapolation of order 1..3 (and v alike)."""

    type_name = "poly_predictor"
    variables = [
        Integer("order", start=2, description="polynomial order 1..3"),
        Real("delay", "parameter", 0.0, "s", "prediction horizon tau (adaptive = 0)",
             variability="tunable"),
        Integer("adaptive", start=0, description="1: take tau from the input tau"),
        Real("max_delay", "parameter", 0.2, "s", "tau is clipped to [0, max_delay]"),
        Real("max_tau_rate", "parameter", math.inf, "s/s",
             "tau in use follows at most this fast (adaptive)"),
        Real("x", "input", 0.0, "", "signal to predict (e.g. heave [m], a force [N])"),
        Real("v", "input", 0.0, "", "second channel (e.g. heave velocity [m/s])"),
        Real("tau", "input", 0.0, "s", "estimated delay (adaptive = 1)"),
        Real("x_pred", "output", 0.0, "", "x predicted tau ahead", depends_on=("x", "tau")),
        Real("v_pred", "output", 0.0, "", "v predicted tau ahead", depends_on=("v", "tau")),
    ]

    def check_parameters(self):
        if self.order not in (1, 2, 3):
            raise ValueError(f"order must be 1, 2 or 3, got {self.order}")
        if self.adaptive not in (0, 1):
            raise ValueError(f"adaptive must be 0 or 1, got {self.adaptive}")
        for key in ("delay", "max_delay"):
            if not (math.isfinite(getattr(self, key)) and getattr(self, key) >= 0):
                raise ValueError(f"{key} must be a time >= 0 s, got {getattr(self, key)}")
        if not self.max_tau_rate > 0:
            raise ValueError(f"max_tau_rate must be > 0 s/s (inf: no limit), "
                             f"got {self.max_tau_rate}")

    def initialize(self):
        self._xs = deque([self.x], maxlen=self.order + 1)
        self._vs = deque([self.v], maxlen=self.order + 1)
        self._key = None
        self._tau = 0.0                      # tau in use: from 0, at most max_tau_rate
        self.x_pred, self.v_pred = self.x, self.v

    def step(self, t, dt):
        self._xs.appendleft(self.x)
        self._vs.appendleft(self.v)
        tau = self.tau if self.adaptive else self.delay
        tau = min(max(tau, 0.0), self.max_delay)
        step = self.max_tau_rate * dt
        tau = self._tau = min(max(tau, self._tau - step), self._tau + step)
        key = (len(self._xs) - 1, tau, dt)
        if key != self._key:                 # weights change only with tau (adaptive)
            self._key, self._w = key, lagrange_weights(*key)
        w = self._w
        self.x_pred = sum(wj * xj for wj, xj in zip(w, self._xs))
        self.v_pred = sum(wj * vj for wj, vj in zip(w, self._vs))
