"""``force_controller``: discrete PID from force error to the winch's analog voltage.

    e = f_ref - f_fb                     [N]   (f_fb: usually the observer's f_hat)
    u = clamp(kp e + I + D + u_ff, -u_max, u_max)   [V]  positive u winds line in
                                         (more tension); u_ff: feedforward input, e.g.
                                         the heave velocity through a gain block
    I <- I + ki e dt                     backward Euler; skipped (conditional
                                         integration anti-windup) when u is saturated
                                         and e would drive it further
    D = kd d(-f_fb)/dt through a first-order filter of time constant td_filter
        (derivative on the feedback, not the error: no kick on reference steps)
    u_out = first-order low-pass of u, time constant tu_filter (0: off) - a roll-off
        that keeps command steps from ringing the stiff line against the mass (case 2)

Sampling: one PID update per step at t + dt with the inputs present when the step is
taken (a sample-compute-hold controller; give the component ``step: 0.01`` for the
rig's 100 Hz).  ``u`` and ``e`` therefore have direct feed-through from the inputs.

Bumpless start: at initialization I = u_start - kp e(0) so that u(0) = u_start (only
with ki != 0: without an integrator that offset would never decay), and the derivative
filter starts on the current f_fb.  Manual mode: while ``enable`` < 0.5 the
output is ``u_manual`` and I tracks u_manual - kp e, so re-enabling does not bump.

Units: kp V/N, ki V/(N s), kd V s/N.  Gains of the scenarios are documented there.

The update is the C kernel ``cosim/models/kernels/force_controller.c`` (the component's
compiled step); the gains are read from the attributes at every step (tunable).
"""

from __future__ import annotations

import math

from ..component import NativeComponent, Real
from ..registry import register
from . import kernels

_FT = ("f_ref", "f_fb", "enable", "u_manual", "u_ff")
#: the kernel's block (force_controller.h): read, read and written, written
_READS = _FT + ("kp", "ki", "kd", "integral", "d_term", "u")
_WRITES = ("integral", "d_term", "u", "e", "u_pid")


@register
class ForceController(kernels.Compiled, NativeComponent):
    """PID force controller with output limits, anti-windup and bumpless start."""

    type_name = "force_controller"
    variables = [
        Real("kp", "parameter", 8.0, "V/N", "proportional gain", variability="tunable"),
        Real("ki", "parameter", 60.0, "V/(N.s)", "integral gain", variability="tunable"),
        Real("kd", "parameter", 0.0, "V.s/N", "derivative gain (on -f_fb)", variability="tunable"),
        Real("td_filter", "parameter", 0.005, "s", "derivative filter time constant"),
        Real("tu_filter", "parameter", 0.0, "s", "output low-pass time constant (0: off)"),
        Real("u_max", "parameter", 10.0, "V", "output limit (+-)"),
        Real("u_start", "parameter", 0.0, "V", "output at the start (bumpless)"),
        Real("f_ref", "input", 0.0, "N", "force reference"),
        Real("f_fb", "input", 0.0, "N", "force feedback (estimate or measurement)"),
        Real("enable", "input", 1.0, "1", "1: closed loop, 0: u = u_manual"),
        Real("u_manual", "input", 0.0, "V", "output in manual mode"),
        Real("u_ff", "input", 0.0, "V", "feedforward added to the PID output"),
        Real("u", "output", 0.0, "V", "analog command to the winch drive", depends_on=_FT),
        Real("e", "output", 0.0, "N", "force error f_ref - f_fb", depends_on=_FT),
        Real("integral", "local", 0.0, "V", "integrator state"),
        Real("d_term", "local", 0.0, "V", "filtered derivative term"),
        Real("u_pid", "local", 0.0, "V", "PID output before the output filter"),
    ]

    def check_parameters(self):
        if not self.u_max > 0:
            raise ValueError(f"u_max must be > 0 V, got {self.u_max}")
        for k in ("td_filter", "tu_filter"):
            v = getattr(self, k)
            if not v >= 0 or v == math.inf:
                raise ValueError(f"{k} must be >= 0 s, got {v}")
        for k in ("kp", "ki", "kd", "u_start"):
            if not math.isfinite(getattr(self, k)):
                raise ValueError(f"{k} must be a finite number, got {getattr(self, k)}")

    def initialize(self):
        k = kernels.Kernel("cosim_force_controller")
        for name in ("td_filter", "tu_filter", "u_max", "u_start"):
            setattr(k.ptr, name, getattr(self, name))
        self._block = kernels.Block("cosim_force_controller_cstep", k, _READS, _WRITES)
        self._block.call("cosim_force_controller_init", self.__dict__)

    def enter_safe_state(self):
        """Command 0 V (the winch holds still) and clear the integrator."""
        self.u = self.u_pid = 0.0
        self.integral = 0.0
