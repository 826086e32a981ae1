"""Small native component types registered only by the FMI tests (for export)."""
from cosim.component import NativeComponent, Real, Integer
from cosim.registry import register


@register
class DemoPI(NativeComponent):
    """PI controller u = kp e + ki int(e) (test type)."""

    type_name = "fmi_test_pi"
    default_step = 0.01
    variables = [Real("kp", "parameter", 2.0, "V/N"), Real("ki", "parameter", 5.0, "V/(N.s)"),
                 Real("e", "input", 0.0, "N", "error"),
                 Real("u", "output", 0.0, "V", "command", depends_on=["e"]),
                 Integer("steps", "output", 0, "steps taken"),
                 Real("xi", "local", 0.0, "N.s", "integral of e")]

    def initialize(self):
        self.u = self.kp * self.e + self.ki * self.xi

    def step(self, t, dt):
        self.xi += self.e * dt
        self.steps += 1
        self.u = self.kp * self.e + self.ki * self.xi


@register
class DemoGain(NativeComponent):
    """y = k u, with a state-free output (test type with same-named variables as DemoPI)."""

    type_name = "fmi_test_gain"
    variables = [Real("kp", "parameter", 3.0), Real("e", "input", 0.0),
                 Real("u", "output", 0.0, depends_on=["e"])]

    def initialize(self):
        self.u = self.kp * self.e

    def step(self, t, dt):
        self.u = self.kp * self.e
