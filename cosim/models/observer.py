"""``force_observer``: Luenberger observer of the line force (MODELS.md section 5).

A copy of the rig model - drive target filter, PI speed loop, motor, and the
*stiff-line* vessel (x = x0 + l, l = r theta n_s / N: the line neither stretches nor
goes slack in the copy) - driven by the same analog command ``u`` [V] the winch gets,
with output injection on the force residual f_tilde = f_meas - f_hat::

    d/dt [xi, theta, w, i]_hat = model(...) + [K1, K2, K3, K4] f_tilde(t_k)
    T_s   = k1 (x0 + l_hat - z_meas - y0) - m g           spring/gravity part [N]
    f_hat = T_s                                             estimate [N]
    f_pred = T_s + m (r n_s / N) dw_hat/dt                  predicted measurement [N]
    f_tilde = f_meas - f_pred                               residual [N]
    (J + m r^2 n_s^2 / (N^2 eta)) dw_hat/dt = -K_f w_hat + K_T i_hat - r n_s/(N eta) T_s

so f_hat = K theta_hat + C eta3 + F0 as in the study, with K = k1 r n_s / N, C = -k1
(z_meas is the measured oscillator position, down positive, i.e. C = +k1 on the upward
heave eta3), F0 = k1 (x0 - y0) - m g.

Case 2 (m > 0): the measured line force also carries the mass's inertia force m x''.
The copy predicts it (``f_pred``) so that the residual is not polluted by every
acceleration the controller commands; but ``f_hat`` - what the controller feeds back -
is the quasi-static part only.  With the inertia term in the fed-back estimate, the
loop gain controller -> f_hat would rise with frequency and a PID on it is unstable at
any useful gain (case 2, kp = 0.3 V/N diverged); with it in neither, the residual
drags the estimate by ~0.5 N after each step and it recovers only at omega_o.  In case
1 (m = 0) f_pred = f_hat.

Integration: the winch's drive kernel (``cosim/models/kernels/drive.c``, ``integrator``
exact | rk4, :mod:`cosim.models.winch`), with the reflected mass in the inertia; the
stiff-line spring law T = T0 + kT theta and the injection are part of each phase's
linear system, the residual and z_meas held over the step.

Sampling: the residual is formed once per step, at its start, from the measurement and
the copy's prediction at that instant, and held over the step (a ZOH-sampled correction).
Integrating the injection against a measurement held for the step instead would pull the
copy back towards a stale value and make it lag - harmless at 1 kHz, but at the rig's
100 Hz it made the case 1 loop ring.  Multi-rate caution: the master makes a slower
component's outputs visible to faster ones only at the end of its interval, so a
controller with ``step: 0.01`` acts with one sample (10 ms) of computational delay, and
the observer must be propagated with the command the winch really applies.  The
scenarios run controller and observer at 1 kHz; at 100 Hz the case 1 gains would need
retuning (checked: the 2 s-hold steps then no longer settle within 0.15 s).

Sign slip fixed: the study prints the observer's speed equation with +K_f w_hat; the
copy uses the plant's -K_f w_hat (the same C drive kernel as the winch), otherwise the copy's friction would feed energy in and the estimate drift.

Gains.  The rig's K1..K4 (7000, 4300, 3300, 7000 / 1500, 1900, 1800, 1500) are in the
rig's own units and do not transfer.  Here the default (K1..K4 = NaN) is
K2 = omega_o / K, K1 = K3 = K4 = 0: the force-estimate error then decays at ``omega_o``
[rad/s] (default 60).  Injection into w and i is pointless with this copy: its drive
loop (46 000 rad/s) cancels any speed/current correction within a fraction of a
millisecond, and the speed follows the target anyway.  Larger omega_o follows
unmodelled effects faster but passes more sensor noise (error std ~ sqrt(omega_o h / 2)
of the raw noise for sample time h).

``init_from_measurement`` (default 1): at initialization the angle is set so that
f_hat = f_meas (bumpless start); otherwise it starts from ``l_start``.
Outputs ``f_hat`` and ``f_tilde`` have feed-through from ``z_meas`` (and f_tilde from
``f_meas``).  Parameters are the winch's (same names, same ``parameter_set``) and the
vessel's ``m, k1, y0, x0, g``.
"""

from __future__ import annotations

import math

from ..component import Integer, NativeComponent, Real
from ..registry import register
from . import kernels
from .drive import (integrator_variable, motor_parameter_variables, motor_params,
                    resolve_motor_parameters)
from .vessel import check_rig_parameters, rig_parameter_variables

#: the kernel's outputs (cosim_observer.out), in its order
OUTPUTS = ("f_hat", "f_pred", "f_tilde", "l_hat", "w_hat", "i_hat", "theta_hat", "xi_hat",
           "q_hat")
_lib = None
_NAN = float("nan")


@register
class ForceObserver(kernels.Compiled, NativeComponent):
    """Luenberger observer of the line force on a copy of the stiff-line rig model."""

    type_name = "force_observer"
    variables = motor_parameter_variables() + rig_parameter_variables() + [
        Real("K1", "parameter", _NAN, "rad/(N.s)", "injection into xi (NaN: 0)"),
        Real("K2", "parameter", _NAN, "rad/(N.s)", "injection into theta (NaN: omega_o/K)"),
        Real("K3", "parameter", _NAN, "rad/(N.s2)", "injection into w (NaN: 0)"),
        Real("K4", "parameter", _NAN, "A/(N.s)", "injection into i (NaN: 0)"),
        Real("omega_o", "parameter", 60.0, "rad/s", "estimate-error decay rate for default K2"),
        Real("l_start", "parameter", 0.0, "m", "initial line wound in (if not from measurement)"),
        Integer("init_from_measurement", start=1, description="1: start with f_hat = f_meas"),
        Real("u", "input", 0.0, "V", "analog command sent to the winch"),
        Real("f_meas", "input", 0.0, "N", "measured line force"),
        Real("z_meas", "input", 0.5, "m", "measured oscillator position (down from roof)"),
        Real("f_hat", "output", 0.0, "N", "estimated line force", depends_on=("z_meas",)),
        Real("f_pred", "output", 0.0, "N", "predicted measurement (f_hat + inertia)",
             depends_on=("z_meas",)),
        Real("f_tilde", "output", 0.0, "N", "residual f_meas - f_pred",
             depends_on=("z_meas", "f_meas")),
        Real("l_hat", "output", 0.0, "m", "estimated line wound in"),
        Real("w_hat", "output", 0.0, "rad/s", "estimated shaft speed"),
        Real("i_hat", "output", 0.0, "A", "estimated armature current"),
        Real("theta_hat", "local", 0.0, "rad"),
        Real("xi_hat", "local", 0.0, "rad"),
        Real("q_hat", "local", 0.0, "V"),
        integrator_variable(),
    ]

    def check_parameters(self):
        resolve_motor_parameters(self)
        check_rig_parameters(self)
        if not self.omega_o >= 0 or not math.isfinite(self.omega_o):
            raise ValueError(f"omega_o must be >= 0 rad/s, got {self.omega_o}")

    def initialize(self):
        global _lib
        resolve_motor_parameters(self)
        _, _lib = kernels.load()
        k = self._k = kernels.Kernel("cosim_observer")
        _lib.cosim_observer_setup(k.ptr, motor_params(self), self.integrator == "exact",
                                  self.m, self.k1, self.y0, self.x0, self.g,
                                  [self.K1, self.K2, self.K3, self.K4], self.omega_o)
        _lib.cosim_observer_init(k.ptr, self.u, self.f_meas, self.z_meas,
                                 int(self.init_from_measurement), self.l_start)
        self.__dict__.update(zip(OUTPUTS, k.out))
        self._block = kernels.Block("cosim_observer_cstep", k, ("u", "f_meas", "z_meas"),
                                    OUTPUTS)

    def prepare_step(self, dt):
        """Build the drive's exact-step tables for steps of dt [s] now, not in do_step."""
        _lib.cosim_drive_prepare(kernels.field(self._k, "d"), dt)

