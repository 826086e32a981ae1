"""``motor_winch``: DC motor, the drive's PI speed loop and target-speed filter, gearhead, pulley.

Equations, signs and parameter sets are in :mod:`cosim.models.drive`.  Summary:
input ``u`` [V] is the drive's analog command (+-10 V, 10 V = 10 000 rpm); the winch
winds line in (``l_w`` grows) for positive ``u``; the line tension ``T`` [N] (>= 0,
from the line/vessel component) loads the drum.

Integration (``integrator``): ``exact`` (default) takes the step with the exact
(matrix-exponential) solution of the linear drive equations whenever no limit is or may
become active over it, and falls back to the RK4 substeps otherwise
(:func:`cosim.models.drive.drive_exact`, its table computed once per step size);
``rk4`` always takes classical RK4 with a fixed number of equal substeps per
``do_step``, ``ceil(dt / max_substep)`` (the closed speed loop of the datasheet motor has
a lightly damped mode near 46 000 rad/s, so ``max_substep`` defaults to 40 us for it and
250 us for the identified set).  Inputs are held over the step (zero-order hold) either
way.  Note: the datasheet drive's PI passes a command step through with ~3 300 V/V
(kp Kp Tz/Tp1), so a command that moves more than ~1 mV per 1 ms step puts it into its
current limit at the start of the step, and that step is an RK4 step.  No feed-through:
the outputs are functions of the state, so the winch breaks the algebraic loop
controller -> winch -> line -> sensor -> controller.
"""

from __future__ import annotations

from ..component import NativeComponent, Real
from ..registry import register
from .drive import (RPM, clamp_input, drive_exact, drive_rk4, exact_tables,
                    integrator_variable, motor_constants, motor_parameter_variables, motor_rhs,
                    resolve_motor_parameters, substeps_for, target_speed)


@register
class MotorWinch(NativeComponent):
    """DC motor-winch with the drive's speed loop (MODELS.md section 4)."""

    type_name = "motor_winch"
    variables = motor_parameter_variables() + [
        Real("l_start", "parameter", 0.0, "m", "line wound in at the start (initial drum angle)"),
        Real("u", "input", 0.0, "V", "analog speed command (clamped to +-u_max)"),
        Real("T", "input", 0.0, "N", "line tension on the drum (>= 0 pulls line off)"),
        Real("l_w", "output", 0.0, "m", "line wound in on the drum (positive: vessel pulled down)"),
        Real("v_w", "output", 0.0, "m/s", "winding speed d l_w/dt"),
        Real("theta", "output", 0.0, "rad", "modelled shaft angle"),
        Real("w", "output", 0.0, "rad/s", "modelled shaft speed"),
        Real("speed", "output", 0.0, "rpm", "motor speed"),
        Real("w0", "output", 0.0, "rpm", "drive's target motor speed"),
        Real("i", "output", 0.0, "A", "armature current"),
        Real("u_a", "output", 0.0, "V", "armature voltage"),
        Real("xi", "local", 0.0, "rad", "drive PI integrator state"),
        Real("q", "local", 0.0, "V", "target-speed filter state"),
        integrator_variable(),
    ]

    def check_parameters(self):
        resolve_motor_parameters(self)

    def initialize(self):
        resolve_motor_parameters(self)
        self._c = motor_constants(self)
        self._n = {}
        self._tab = {}
        self._exact = self.integrator == "exact"
        # at rest: filter settled on the initial command, drive at standstill
        u_in = clamp_input(self._c, self.u)
        self.q = u_in
        self.theta = self.l_start / self._c[16]
        self.w = 0.0
        # holding current for the initial tension, and the PI integrator that supplies it
        self.i = self._c[15] * self.T / self.K_T
        self.xi = self.R_a * self.i / self.drive_ki if self.drive_ki > 0 else 0.0
        self.u_a = self.R_a * self.i
        self._outputs(u_in)

    def _outputs(self, u_in):
        c = self._c
        self.l_w = c[16] * self.theta
        self.v_w = c[16] * self.w
        self.speed = self.w * self.shaft_ratio / RPM
        self.w0 = target_speed(c, self.q, u_in)

    def step(self, t, dt):
        c = self._c
        u_in = clamp_input(c, self.u)
        T, J = self.T, self.J_m
        x = None
        if self._exact:
            tab = self._tab.get(dt)
            if tab is None:
                tab = self._tab[dt] = exact_tables(c, J, 0.0, dt, self._substeps(dt))
            x = drive_exact(c, tab, self.q, self.xi, self.theta, self.w, self.i, u_in, J, T)
        if x is None:
            n = self._n.get(dt) or self._substeps(dt)
            q, xi, th, w, i = drive_rk4(c, self.q, self.xi, self.theta, self.w, self.i,
                                        u_in, n, dt / n, J, T)
            self.u_a = motor_rhs(c, q, xi, w, i, u_in, T, J)[5]
        else:
            q, xi, th, w, i, self.u_a = x
        self.q, self.xi, self.theta, self.w, self.i = q, xi, th, w, i
        beta = c[16]
        self.l_w = beta * th
        self.v_w = beta * w
        self.speed = w * self.shaft_ratio / RPM
        self.w0 = target_speed(c, q, u_in)

    def _substeps(self, dt):
        n = self._n.get(dt)
        if n is None:
            n = self._n[dt] = substeps_for(dt, self.max_substep)
        return n
