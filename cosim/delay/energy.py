"""``energy_monitor``: the energy a delayed force loop injects, and an alarm.

The force delivered to the numerical body, ``f_meas`` [N], and the force the reference
(the numerical mooring model, undelayed) asks for, ``f_ref`` [N], both act along the
body velocity ``v`` [m/s] (positive: same direction).  The excess power

    p = (f_meas - f_ref) v   [W]        (> 0: the loop pushes energy into the body)

is summed over a sliding ``window`` [s] (rectangle rule): ``energy_excess`` [J].  A
delay on a stiffness force acts like negative damping (F = -k x(t - tau) ~ -k x + k tau v),
so a destabilising delay shows as a growing positive ``energy_excess`` long before the
motion diverges.  ``alarm`` becomes 1 (and stays 1) when ``energy_excess`` exceeds
``threshold`` [J] or is not finite; put a safety limit (``safety.limits``, max) on ``energy_excess`` or
``alarm`` to go to the safe state.
"""

from __future__ import annotations

import math
from collections import deque

from ..component import NativeComponent, Real
from ..registry import register
from .transport import history_steps


@register
class EnergyMonitor(NativeComponent):
    """Sliding-window energy injected by the force loop beyond the reference [J]."""

    type_name = "energy_monitor"
    variables = [
        Real("window", "parameter", 5.0, "s", "sliding window"),
        Real("threshold", "parameter", math.inf, "J", "alarm above this energy_excess"),
        Real("f_meas", "input", 0.0, "N", "force delivered to the body"),
        Real("f_ref", "input", 0.0, "N", "force asked for (undelayed reference)"),
        Real("v", "input", 0.0, "m/s", "body velocity (positive along the forces)"),
        Real("power_excess", "output", 0.0, "W", "(f_meas - f_ref) v"),
        Real("energy_excess", "output", 0.0, "J", "power_excess summed over the window"),
        Real("alarm", "output", 0.0, description="1 once energy_excess > threshold"),
    ]

    def check_parameters(self):
        if not (math.isfinite(self.window) and self.window > 0):
            raise ValueError(f"window must be a time > 0 s, got {self.window}")
        if math.isnan(self.threshold):
            raise ValueError("threshold must be a number of J (inf: no alarm)")

    def initialize(self):
        self._buf = None
        self.power_excess = (self.f_meas - self.f_ref) * self.v
        self.energy_excess, self.alarm = 0.0, 0.0

    def step(self, t, dt):
        if self._buf is None:
            self._buf = deque(maxlen=max(1, int(round(history_steps(self, "window", dt)))))
            self._sum = 0.0
        p = (self.f_meas - self.f_ref) * self.v
        e = p * dt
        if len(self._buf) == self._buf.maxlen:
            self._sum -= self._buf[0]
        self._buf.append(e)
        self._sum += e
        self.power_excess, self.energy_excess = p, self._sum
        if not self._sum <= self.threshold:       # also a non-finite energy
            self.alarm = 1.0
