"""Motion predictors for delay compensation: a motion predicted ahead by the loop delay.

Both take the horizon tau [s] from ``delay``, or from the input ``tau`` when
``adaptive`` is 1 (wire a delay_estimator to it), clipped to [0, ``max_delay``];
``max_tau_rate`` [s/s] limits how fast the tau in use follows, starting from 0
(bumpless: a step in tau, at the start or in the estimate, would otherwise step the
prediction by tau times the motion's rate).

``poly_predictor``: the last p + 1 samples x_0 (now), x_1 (one step ago) ... x_p, taken
at t, t - h, ..., t - p h (h the step), fix the polynomial of order p (``order``, 1..3)
through them; the prediction is its value at t + tau (Lagrange extrapolation),

    x_pred = sum_j w_j x_j,   w_j = prod_{m != j} (tau + m h) / ((m - j) h).

The same weights predict ``v`` (velocity, or any second channel).  For x = A sin(w t)
the error is at most A w^(p+1) prod_j (tau + j h) / (p+1)!  (the Lagrange remainder),
~ A (w tau)^(p+1) / (p+1)! when h << tau: small for w tau << 1, and growing with the
order when w tau > 1.  Until p + 1 samples are in, a lower order is used.

The weights grow fast with tau / h (order 3 at tau = 20 h: |w| up to ~1800), so the
predictor amplifies step-to-step content: in the test hybrid loop (tests/delay) order
3 at 20 ms / 1 ms made a velocity-coupled loop diverge where orders 1-2 reduced the
error 13x and 210x.  Prefer order 1-2 unless tau is a few steps.

``model_predictor``: the body's own linear heave model m x'' + c x' + k x = f
(x [m] up, f [N] the total force on it, up positive) propagated exactly over tau
from the current state (x, v):

    [x, v](t + tau) = Phi(tau) [x, v] + G0(tau) f + G1(tau) f'

with Phi, G0, G1 from one matrix exponential of the augmented system
[[A, B, 0], [0, 0, 1], [0, 0, 0]] tau (A = [[0, 1], [-k/m, -c/m]], B = [0, 1/m]).
``force_hold`` 0: f held at its current value (f' = 0); 1: f extrapolated linearly
(f' from the last two samples).  Exact when the model is the body's and f is
constant (0) or linear (1) over the horizon.  ``f`` is not declared feed-through to
the predictions (the force on the body usually depends, through the loop, on the
motion predicted): the master's order decides which sample of it is used.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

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


def heave_propagator(m: float, c: float, k: float, tau: float) -> np.ndarray:
    """2 x 4 matrix [Phi | G0 | G1]: [x, v](tau) from [x, v, f, f'] at 0 (exact)."""
    from scipy.linalg import expm
    a = np.zeros((4, 4))
    a[0, 1] = 1.0
    a[1] = [-k / m, -c / m, 1.0 / m, 0.0]
    a[2, 3] = 1.0
    return expm(a * tau)[:2]


class _Predictor(NativeComponent):
    """Shared horizon handling (delay / adaptive tau, clipping, rate limit)."""

    horizon_variables = [
        Real("delay", "parameter", 0.0, "s", "prediction horizon tau (adaptive = 0)",
             variability="tunable"),
        Integer("adaptive", start=0, description="1: take tau from the input tau"),
        Real("max_delay", "parameter", 0.2, "s", "tau is clipped to [0, max_delay]"),
        Real("max_tau_rate", "parameter", math.inf, "s/s",
             "tau in use follows at most this fast (from 0)"),
        Real("tau", "input", 0.0, "s", "estimated delay (adaptive = 1)"),
    ]

    def check_parameters(self):
        if self.adaptive not in (0, 1):
            raise ValueError(f"adaptive must be 0 or 1, got {self.adaptive}")
        for key in ("delay", "max_delay"):
            if not (math.isfinite(getattr(self, key)) and getattr(self, key) >= 0):
                raise ValueError(f"{key} must be a time >= 0 s, got {getattr(self, key)}")
        if not self.max_tau_rate > 0:
            raise ValueError(f"max_tau_rate must be > 0 s/s (inf: no limit), "
                             f"got {self.max_tau_rate}")

    def initialize(self):
        self._tau = 0.0                      # tau in use: from 0, at most max_tau_rate
        self._key = None

    def _horizon(self, dt: float) -> float:
        tau = self.tau if self.adaptive else self.delay
        tau = min(max(tau, 0.0), self.max_delay)
        step = self.max_tau_rate * dt
        self._tau = min(max(tau, self._tau - step), self._tau + step)
        return self._tau


@register
class PolyPredictor(_Predictor):
    """x_pred(t) = x(t + tau) by polynomial extrapolation of order 1..3 (and v alike)."""

    type_name = "poly_predictor"
    variables = [
        Integer("order", start=2, description="polynomial order 1..3"),
        *_Predictor.horizon_variables,
        Real("x", "input", 0.0, "", "signal to predict (e.g. heave [m], a force [N])"),
        Real("v", "input", 0.0, "", "second channel (e.g. heave velocity [m/s])"),
        Real("x_pred", "output", 0.0, "", "x predicted tau ahead", depends_on=("x", "tau")),
        Real("v_pred", "output", 0.0, "", "v predicted tau ahead", depends_on=("v", "tau")),
    ]

    def check_parameters(self):
        if self.order not in (1, 2, 3):
            raise ValueError(f"order must be 1, 2 or 3, got {self.order}")
        super().check_parameters()

    def initialize(self):
        super().initialize()
        self._xs = deque([self.x], maxlen=self.order + 1)
        self._vs = deque([self.v], maxlen=self.order + 1)
        self.x_pred, self.v_pred = self.x, self.v

    def step(self, t, dt):
        self._xs.appendleft(self.x)
        self._vs.appendleft(self.v)
        key = (len(self._xs) - 1, self._horizon(dt), dt)
        if key != self._key:                 # weights change only with tau (adaptive)
            self._key, self._w = key, lagrange_weights(*key)
        w = self._w
        self.x_pred = sum(wj * xj for wj, xj in zip(w, self._xs))
        self.v_pred = sum(wj * vj for wj, vj in zip(w, self._vs))


@register
class ModelPredictor(_Predictor):
    """[x, v](t + tau) from the linear heave model m x'' + c x' + k x = f, propagated exactly."""

    type_name = "model_predictor"
    variables = [
        Real("m", "parameter", 1.0, "kg", "mass (with added mass), > 0"),
        Real("c", "parameter", 0.0, "N.s/m", "linear damping"),
        Real("k", "parameter", 0.0, "N/m", "stiffness (hydrostatic)"),
        Integer("force_hold", start=0, description="0: f held; 1: f extrapolated linearly"),
        *_Predictor.horizon_variables,
        Real("x", "input", 0.0, "m", "position now (up positive)"),
        Real("v", "input", 0.0, "m/s", "velocity now"),
        Real("f", "input", 0.0, "N", "total force on the body now (up positive)"),
        Real("x_pred", "output", 0.0, "m", "x predicted tau ahead",
             depends_on=("x", "v", "tau")),
        Real("v_pred", "output", 0.0, "m/s", "v predicted tau ahead",
             depends_on=("x", "v", "tau")),
    ]

    def check_parameters(self):
        if not (math.isfinite(self.m) and self.m > 0):
            raise ValueError(f"m must be a mass > 0 kg, got {self.m}")
        for key in ("c", "k"):
            if not math.isfinite(getattr(self, key)):
                raise ValueError(f"{key} must be finite, got {getattr(self, key)}")
        if self.force_hold not in (0, 1):
            raise ValueError(f"force_hold must be 0 or 1, got {self.force_hold}")
        super().check_parameters()

    def initialize(self):
        super().initialize()
        self._f0 = self.f
        self.x_pred, self.v_pred = self.x, self.v

    def step(self, t, dt):
        tau = self._horizon(dt)
        if tau != self._key:
            self._key, self._p = tau, heave_propagator(self.m, self.c, self.k, tau)
        fdot = (self.f - self._f0) / dt if self.force_hold else 0.0
        self._f0 = self.f
        (a, b, g0, g1), (d, e, h0, h1) = self._p
        x, v, f = self.x, self.v, self.f
        self.x_pred = a * x + b * v + g0 * f + g1 * fdot
        self.v_pred = d * x + e * v + h0 * f + h1 * fdot
