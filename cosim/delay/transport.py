"""Transport blocks for delay studies: a pure (transport) delay, a first-order lag and
its band-limited inverse (a lead-lag).

Both see their input as a sequence of samples, one per communication point (the value
the master wrote before the step), and treat it as linear between samples.
"""

from __future__ import annotations

import math
from collections import deque

from ..component import NativeComponent, Real
from ..registry import register


MAX_HISTORY = 10**7     # samples a delay block keeps (2.8 h of 1 ms steps, 80 MB)


def history_steps(comp, key: str, dt: float, extra: float = 0.0) -> float:
    """Parameter ``key`` [s] of ``comp`` in steps of ``dt`` (s), refused above
    :data:`MAX_HISTORY` (a typo such as 1e6 s would exhaust memory)."""
    steps = getattr(comp, key) / dt
    if not steps + extra <= MAX_HISTORY:
        raise ValueError(f"{key} = {getattr(comp, key)} s is {steps:.3g} steps of {dt} s; "
                         f"at most {MAX_HISTORY} samples of history are kept")
    return steps


@register
class PureDelay(NativeComponent):
    """y(t) = u(t - delay) [same unit as u]; before the start, y = the first input.

    ``delay`` [s] >= 0 need not be a whole number of steps: the output is linearly
    interpolated between the two samples around t - delay (for a fractional delay this
    is also a mild low-pass).  The step size must stay constant.  ``y`` is declared
    feed-through from ``u`` (it is for a delay below one step).
    """

    type_name = "pure_delay"
    variables = [Real("delay", "parameter", 0.0, "s", "transport delay (>= 0)"),
                 Real("u", "input", 0.0, description="input"),
                 Real("y", "output", 0.0, description="delayed input", depends_on=("u",))]

    def check_parameters(self):
        if not (math.isfinite(self.delay) and self.delay >= 0):
            raise ValueError(f"delay must be a time >= 0 s, got {self.delay}")

    def initialize(self):
        self._buf = None  # sized on the first step, when the step is known
        self._first = self.u
        self.y = self.u

    def step(self, t, dt):
        if self._buf is None:
            steps = history_steps(self, "delay", dt)
            self._n = int(math.floor(steps + 1e-9))
            self._frac = max(0.0, steps - self._n)
            self._buf = deque([self._first] * (self._n + 2), maxlen=self._n + 2)
        buf = self._buf
        buf.append(self.u)
        # buf[-1] = u now, buf[-1 - n] = u n steps ago
        a, b = buf[-1 - self._n], buf[-2 - self._n]
        self.y = (1.0 - self._frac) * a + self._frac * b


def lag_step(y: float, u0: float, u1: float, T: float, dt: float) -> float:
    """y after dt of T y' + y = u, u linear from u0 to u1 over the step (exact)."""
    a = math.exp(-dt / T)
    return a * y + (1.0 - a) * u0 + (u1 - u0) / dt * (dt - T * (1.0 - a))


def _positive_time(comp, *keys):
    for key in keys:
        v = getattr(comp, key)
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{key} must be a time > 0 s, got {v}")


@register
class FirstOrderLag(NativeComponent):
    """T dy/dt + y = K u, starting in steady state (y = K u).

    Exact for an input linear between successive samples (``T`` [s] > 0, ``K`` gain).
    Transfer function K / (1 + j w T): amplitude K / sqrt(1 + (w T)^2), phase -atan(w T).
    """

    type_name = "first_order_lag"
    variables = [Real("T", "parameter", 0.1, "s", "time constant (> 0)"),
                 Real("K", "parameter", 1.0, description="static gain"),
                 Real("u", "input", 0.0), Real("y", "output", 0.0)]

    def check_parameters(self):
        _positive_time(self, "T")

    def initialize(self):
        self.y = self.K * self.u
        self._u0 = self.u

    def step(self, t, dt):
        self.y = lag_step(self.y, self.K * self._u0, self.K * self.u, self.T, dt)
        self._u0 = self.u


@register
class LeadLag(NativeComponent):
    """y = (1 + j w T) / (1 + j w T_f) u: the inverse of a first-order lag T, band-limited
    by T_f (a feedforward for identified actuator dynamics; T_f < T gives a lead).

    Computed as y = (T/T_f) u + (1 - T/T_f) z with T_f z' + z = u (exact for u linear
    between samples); starts in steady state (y = u).
    """

    type_name = "lead_lag"
    variables = [Real("T", "parameter", 0.05, "s", "lag to cancel (> 0)"),
                 Real("T_f", "parameter", 0.005, "s", "band limit (> 0)"),
                 Real("u", "input", 0.0),
                 Real("y", "output", 0.0, depends_on=("u",))]

    def check_parameters(self):
        _positive_time(self, "T", "T_f")

    def initialize(self):
        self._z = self._u0 = self.u
        self.y = self.u

    def step(self, t, dt):
        self._z = lag_step(self._z, self._u0, self.u, self.T_f, dt)
        self._u0 = self.u
        r = self.T / self.T_f
        self.y = r * self.u + (1.0 - r) * self._z
