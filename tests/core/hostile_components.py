"""Component types for the hardening tests.

Not registered on import (other modules parametrize over every registered type
at collection): :func:`registered` does it for a test module, ``register_all``
for a subprocess.
"""

import time

from cosim.component import Integer, NativeComponent, Real, String
from cosim.registry import _types, register


TYPES: list = []


def _register(cls):
    TYPES.append(cls)
    return cls


def register_all() -> None:
    for cls in TYPES:
        if cls.type_name not in _types:
            register(cls)


def unregister_all() -> None:
    for cls in TYPES:
        if _types.get(cls.type_name) is cls:
            del _types[cls.type_name]


@_register
class Labelled(NativeComponent):
    """A Real output and a String output (like an FMU that reports a mode name)."""
    type_name = "test_labelled"
    variables = [Real("x", "output", 0.0), String("mode", "output", "idle")]

    def step(self, t, dt):
        self.x = t + dt


@_register
class FailsInInit(NativeComponent):
    """Its initialize() fails as a table lookup on a bad value does (ValueError)."""
    type_name = "test_fails_in_init"
    variables = [Real("y", "output", 0.0)]

    def initialize(self):
        raise ValueError("x must be finite for the table lookup")


@_register
class InterruptedAt(NativeComponent):
    """Raises KeyboardInterrupt inside do_step at t >= at (SIGINT during a component call)."""
    type_name = "test_interrupted_at"
    variables = [Real("at", "parameter", 0.5), Real("y", "output", 0.0)]

    def step(self, t, dt):
        if t >= self.at - 1e-12:
            raise KeyboardInterrupt
        self.y = t + dt


@_register
class Slow(NativeComponent):
    """y = u, taking 2 ms of wall time per step (so SIGINT arrives inside do_step)."""
    type_name = "test_slow"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0, depends_on=["u"])]

    def initialize(self):
        self.y = self.u

    def step(self, t, dt):
        time.sleep(0.002)
        self.y = self.u


@_register
class Counter(NativeComponent):
    """n = number of steps done (Integer output), limit an Integer parameter."""
    type_name = "test_counter"
    variables = [Integer("limit", "parameter", 10), Integer("n", "output", 0),
                 Real("x", "output", 0.0)]

    def step(self, t, dt):
        self.n += 1
        self.x = float(self.n)
