"""Small signal blocks with direct feed-through (gain, sum)."""

from __future__ import annotations

from .component import NativeComponent, Real
from .registry import register


@register
class Gain(NativeComponent):
    """y = k u + offset (direct feed-through)."""
    type_name = "gain"
    variables = [Real("k", "parameter", 1.0, variability="tunable"),
                 Real("offset", "parameter", 0.0, variability="tunable"),
                 Real("u", "input", 0.0), Real("y", "output", 0.0, depends_on=["u"])]

    def initialize(self):
        self.y = self.k * self.u + self.offset

    def step(self, t, dt):
        self.y = self.k * self.u + self.offset


@register
class Sum(NativeComponent):
    """y = a u1 + b u2 (direct feed-through)."""
    type_name = "sum"
    variables = [Real("a", "parameter", 1.0), Real("b", "parameter", 1.0),
                 Real("u1", "input", 0.0), Real("u2", "input", 0.0),
                 Real("y", "output", 0.0, depends_on=["u1", "u2"])]

    def initialize(self):
        self.y = self.a * self.u1 + self.b * self.u2

    def step(self, t, dt):
        self.initialize()
