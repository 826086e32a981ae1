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
"""

from __future__ import annotations

import math

from ..component import NativeComponent, Real
from ..registry import register

_FT = ("f_ref", "f_fb", "enable", "u_manual", "u_ff")


@register
class ForceController(NativeComponent):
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

    def _clamp(self, u):
        lim = self.u_max
        return lim if u > lim else -lim if u < -lim else u

    def initialize(self):
        self.e = self.f_ref - self.f_fb
        self._y_prev = self.f_fb
        self.d_term = 0.0
        # bumpless only with an integrator; a P(D) controller starts at kp e(0)
        self.integral = (self.u_start - self.kp * self.e - self.u_ff) if self.ki != 0.0 else 0.0
        self.u = self.u_pid = self._clamp(self.u_start if self.enable >= 0.5 else self.u_manual)

    def step(self, t, dt):
        e = self.f_ref - self.f_fb
        y = self.f_fb
        tf = self.td_filter
        self.d_term = (tf * self.d_term - self.kd * (y - self._y_prev)) / (tf + dt)
        self._y_prev = y
        self.e = e
        if self.enable < 0.5:
            u = self._clamp(self.u_manual)
            self.integral = u - self.kp * e - self.d_term - self.u_ff if self.ki != 0.0 else 0.0
            self._output(u, dt)
            return
        i_new = self.integral + self.ki * e * dt
        ff = self.u_ff
        u_raw = self.kp * e + i_new + self.d_term + ff
        u = self._clamp(u_raw)
        if u != u_raw and (u_raw - u) * e > 0.0:
            i_new = self.integral              # saturated and winding up: hold I
            u = self._clamp(self.kp * e + i_new + self.d_term + ff)
        self.integral = i_new
        self._output(u, dt)

    def _output(self, u, dt):
        self.u_pid = u
        tf = self.tu_filter
        self.u = u if tf <= 0.0 else (tf * self.u + dt * u) / (tf + dt)

    def enter_safe_state(self):
        """Command 0 V (the winch holds still) and clear the integrator."""
        self.u = self.u_pid = 0.0
        self.integral = 0.0
