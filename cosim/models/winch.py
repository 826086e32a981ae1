"""``motor_winch``: DC motor, the drive's PI speed loop and target-speed filter, gearhead, pulley.

Equations, signs and parameter sets are in :mod:`cosim.models.drive`.  Summary:
input ``u`` [V] is the drive's analog command (+-10 V, 10 V = 10 000 rpm); the winch
winds line in (``l_w`` grows) for positive ``u``; the line tension ``T`` [N] (>= 0,
from the line/vessel component) loads the drum.

Integration (``integrator``), in the C kernel ``cosim/models/kernels/drive.c`` (the one
source of the drive physics, shared with the ``motor_winch`` FMU): ``exact`` (default)
takes the step exactly - between limit switches the drive is linear, each phase is
advanced with its matrix exponential, and the switching instants (supply and current
limit, anti-windup, target-speed limit) are located inside the step (to 2^-10 of the
grid interval ``max_substep``, then interpolated); ``rk4`` takes classical RK4 with
``ceil(dt / max_substep)`` equal substeps (the closed speed loop of the datasheet motor has a lightly damped mode
near 46 000 rad/s, so ``max_substep`` defaults to 40 us for it and 250 us for the
identified set).  Inputs are held over the step (zero-order hold) either way.  Note: the
datasheet drive's PI passes a command step through with ~3 300 V/V (kp Kp Tz/Tp1), so a
command that moves more than ~1 mV per 1 ms step puts it into its current limit at the
start of the step.  No feed-through:
the outputs are functions of the state, so the winch breaks the algebraic loop
controller -> winch -> line -> sensor -> controller.
"""

from __future__ import annotations

from ..component import NativeComponent, Real
from ..registry import register
from . import kernels
from .drive import (integrator_variable, motor_parameter_variables, motor_params,
                    resolve_motor_parameters)

#: the kernel's outputs (cosim_winch.out), in its order
OUTPUTS = ("l_w", "v_w", "theta", "w", "speed", "w0", "i", "u_a", "xi", "q")
_lib = None


@register
class MotorWinch(kernels.Compiled, NativeComponent):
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
        global _lib
        resolve_motor_parameters(self)
        _, _lib = kernels.load()
        k = self._k = kernels.Kernel("cosim_winch")
        _lib.cosim_winch_setup(k.ptr, motor_params(self), self.integrator == "exact")
        _lib.cosim_winch_init(k.ptr, self.u, self.T, self.l_start)
        self.__dict__.update(zip(OUTPUTS, k.out))
        self._block = kernels.Block("cosim_winch_cstep", k, ("u", "T"), OUTPUTS)

    def prepare_step(self, dt):
        """Build the drive's exact-step tables for steps of dt [s] now, not in do_step."""
        _lib.cosim_drive_prepare(kernels.field(self._k, "d"), dt)

