"""A mass on a linear spring and damper, heaving (a template component type).

Sign convention: z, w and f_ext positive upwards; z = 0 is the spring's rest
position. m z'' = f_ext - k z - c w. SI units throughout (kg, N/m, N s/m, m, m/s, N).
"""

from __future__ import annotations

from cosim.component import NativeComponent, Real


class SpringMass(NativeComponent):
    """Mass-spring-damper in heave: input force f_ext [N], outputs z [m], w [m/s], f_spring [N]."""

    type_name = "spring_mass"
    variables = [
        Real("m", "parameter", 1.0, unit="kg", description="mass", min=0.0),
        Real("k", "parameter", 100.0, unit="N/m", description="spring stiffness", min=0.0),
        Real("c", "parameter", 0.0, unit="N.s/m", description="linear damping", min=0.0),
        Real("z0", "parameter", 0.0, unit="m", description="initial heave"),
        Real("f_ext", "input", 0.0, unit="N", description="external force, positive up"),
        Real("z", "output", 0.0, unit="m", description="heave, positive up"),
        Real("w", "output", 0.0, unit="m/s", description="heave velocity, positive up"),
        Real("f_spring", "output", 0.0, unit="N",
             description="force of the spring and damper on the mass, -k z - c w"),
    ]
    default_step = 0.001

    def check_parameters(self):
        if not self.m > 0.0:
            raise ValueError(f"m must be > 0 kg, got {self.m}")
        if self.k < 0.0 or self.c < 0.0:
            raise ValueError("k and c must be >= 0")

    def initialize(self):
        self.z, self.w = self.z0, 0.0
        self._outputs()

    def _accel(self, z, w):
        return (self.f_ext - self.k * z - self.c * w) / self.m

    def step(self, t, dt):
        """Classic RK4 over [t, t + dt] with f_ext held (zero-order hold)."""
        z, w, a = self.z, self.w, self._accel
        k1z, k1w = w, a(z, w)
        k2z, k2w = w + 0.5 * dt * k1w, a(z + 0.5 * dt * k1z, w + 0.5 * dt * k1w)
        k3z, k3w = w + 0.5 * dt * k2w, a(z + 0.5 * dt * k2z, w + 0.5 * dt * k2w)
        k4z, k4w = w + dt * k3w, a(z + dt * k3z, w + dt * k3w)
        self.z = z + dt / 6.0 * (k1z + 2 * k2z + 2 * k3z + k4z)
        self.w = w + dt / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w)
        self._outputs()

    def _outputs(self):
        self.f_spring = -self.k * self.z - self.c * self.w

    def enter_safe_state(self):
        """Nothing to make safe: this model drives no hardware. A component that
        commands an actuator sets its command outputs to their safe values here."""
