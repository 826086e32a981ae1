"""Two masses coupled by a spring, split into two components (test fixture).

Mass i (kg) has a spring k_i (N/m) to the wall and a damper c_i (N.s/m); the
coupling spring kc sits between them. Each component integrates its own mass
with RK4 and fine internal substeps, holding the other mass's position
(input) constant over the macro step, so the error left is the coupling error.
"""

from cosim.component import NativeComponent, Real


class Mass(NativeComponent):
    type_name = "test_mass"
    variables = [
        Real("m", "parameter", 1.0, "kg"),
        Real("k", "parameter", 1.0, "N/m"),
        Real("c", "parameter", 0.0, "N.s/m"),
        Real("kc", "parameter", 1.0, "N/m"),
        Real("x0", "parameter", 0.0, "m"),
        Real("substeps", "parameter", 20.0),
        Real("x_other", "input", 0.0, "m"),
        Real("x", "output", 0.0, "m"),
        Real("v", "output", 0.0, "m/s"),
    ]

    def initialize(self):
        self.x = self.x0
        self.v = 0.0

    def _acc(self, x, v):
        return (-self.k * x - self.c * v + self.kc * (self.x_other - x)) / self.m

    def step(self, t, dt):
        n = int(self.substeps)
        h = dt / n
        x, v = self.x, self.v
        for _ in range(n):
            k1x, k1v = v, self._acc(x, v)
            k2x, k2v = v + 0.5 * h * k1v, self._acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
            k3x, k3v = v + 0.5 * h * k2v, self._acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
            k4x, k4v = v + h * k3v, self._acc(x + h * k3x, v + h * k3v)
            x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
            v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        self.x, self.v = x, v


def build(algorithm="gauss-seidel", h=0.01, stop=10.0, steps=(None, None), extrapolation="none"):
    from cosim.master import Execution, System
    from cosim.observers import MemoryRecorder
    s = System()
    s.add("a", Mass("a", {"m": 1.0, "k": 10.0, "c": 0.1, "kc": 5.0, "x0": 0.1}), step=steps[0])
    s.add("b", Mass("b", {"m": 2.0, "k": 20.0, "c": 0.2, "kc": 5.0, "x0": -0.05}), step=steps[1])
    s.connect("a.x", "b.x_other")
    s.connect("b.x", "a.x_other")
    ex = Execution(s, algorithm, base_step=h, stop=stop, extrapolation=extrapolation)
    rec = MemoryRecorder(["a.x", "b.x"])
    ex.add_observer(rec)
    return ex, rec


def monolithic(t_eval):
    import numpy as np
    from scipy.integrate import solve_ivp

    def f(t, y):
        x1, v1, x2, v2 = y
        a1 = (-10.0 * x1 - 0.1 * v1 + 5.0 * (x2 - x1)) / 1.0
        a2 = (-20.0 * x2 - 0.2 * v2 + 5.0 * (x1 - x2)) / 2.0
        return [v1, a1, v2, a2]
    sol = solve_ivp(f, (t_eval[0], t_eval[-1]), [0.1, 0.0, -0.05, 0.0], t_eval=t_eval,
                    rtol=1e-11, atol=1e-13, method="DOP853")
    return np.vstack([sol.y[0], sol.y[2]]).T
