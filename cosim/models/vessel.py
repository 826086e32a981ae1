"""``heave_vessel``: the heave rig's spring, mass and line (MODELS.md section 4).

Geometry (all positions positive *downward* from the fixed roof, metres)::

    roof
     |  z      oscillator (wave generator) point the spring hangs from  -> input z_osc
     |  spring k1, natural length y0:  f_spring = k1 (x - z - y0)   (tension > 0)
     |  x      the mass m (case 2) or the massless spring/line junction (case 1)
     |  line, elastic, tension only:  stretch s = x0 + l_w - x
     |         T = max(0, k_line s + c_line ds/dt) if s > 0, else 0 (slack)
     v  winch drum below; l_w = line wound in (input from the winch), v_w = dl_w/dt

Mass (m > 0):  m x'' = m g + T - k1 (x - z - y0)   (T pulls down, the spring pulls up).
Case 1 (m = 0): the junction is massless, so f_spring = T at all times; while taut this
is the first-order law c_line x' = k_line (x0 + l_w - x) + c_line v_w - k1 (x - z - y0)
(time constant c_line / (k1 + k_line), 5 ms with the defaults; the junction still moves
with the drum at once through the damper term, so the tension does not lag).  When that balance
would need the line to push (f_spring < 0) or the line is geometrically slack
(x0 + l_w <= z + y0), the line is slack: T = 0 and the spring sits at its natural length,
x = z + y0 (the massless junction snaps there; no impact, no blow-up).

Why the line lives here and not in its own component or in the winch
--------------------------------------------------------------------
* Case 1 has no mass between spring and line: spring force and line tension are one
  algebraic balance.  Splitting spring and line into two components would make an
  algebraic loop (x needs T, T needs x) through the master.
* The line is the stiffest element of the rig (k_line = 2e4 N/m against k1 = 50 N/m; with
  the 0.64 kg mass it rings at 177 rad/s; c_line = 100 N s/m gives that mode a damping
  ratio of 0.44 - a choice, not a measured value: with 20 N s/m, 0.09, case 2 rings for
  a long time after every command step).  Inside this component it is integrated with
  the mass by RK4 substeps (case 2) or exactly (case 1) - in the C kernel
  ``cosim/models/kernels/vessel.c``, the one source shared with the ``heave_vessel``
  FMU - so no stiff spring is coupled
  explicitly through the master.  What crosses the master is the drum's *kinematics*
  (l_w, v_w, from the winch's states, no feed-through) and the tension T back.  The drum
  side is a stiff speed servo (the drive's PI loop), so the tension held over one step
  barely changes its motion: the explicit coupling is weak and a 1 kHz Gauss-Seidel run
  is stable (tests/models/test_models_fidelity.py).
* Putting the line in the winch instead would hand the mass a tension held for a step
  from a spring whose other end is the mass itself - an explicit stiff coupling
  (omega h = 0.18 at 1 ms) and, in case 1, again an algebraic loop.

Inputs within a step: z_osc, l_w and v_w are interpolated linearly between their values
at the previous step and now.  With Gauss-Seidel and the winch (and wave) stepped before
the vessel - the rig's order - these are the values at t and t + h, so the drum's motion
over the step is reproduced to second order instead of being held (holding l_w makes a
line-stretch error of v_w h, 0.2 mm = 4 N at 1 ms in case 2).  With Jacobi the
interpolation lags one step, like holding.

Outputs ``T`` and ``f_spring`` have direct feed-through from ``l_w``, ``v_w`` and
``z_osc`` (declared), ``x`` and ``v`` too in case 1.  The force ring measures ``f_spring``
in case 1 (it hangs on the oscillator) and ``T`` in case 2 (between mass and line); in
case 1 both are equal.
"""

from __future__ import annotations

import math

from ..component import NativeComponent, Real
from ..registry import register
from . import kernels

_lib = None

_FT = ("z_osc", "l_w", "v_w")
#: the kernel's outputs (cosim_vessel.out), in its order
OUTPUTS = ("x", "v", "T", "f_spring", "slack")


def rig_parameter_variables():
    """Rig geometry/spring/mass parameters shared by ``heave_vessel`` and ``force_observer``."""
    return [
        Real("m", "parameter", 0.0, "kg", "vessel mass; 0 = case 1 (massless junction)"),
        Real("k1", "parameter", 50.0, "N/m", "spring stiffness (stands in for rho g A_wp)"),
        Real("y0", "parameter", 0.3, "m", "spring natural length"),
        Real("x0", "parameter", 0.8, "m", "junction/mass position where the line is just "
             "taut with l_w = 0"),
        Real("g", "parameter", 9.81, "m/s2", "gravity"),
    ]


def check_rig_parameters(comp) -> None:
    """ValueError naming the key for a bad ``m`` (>= 0 kg), ``k1`` (> 0 N/m) or a
    non-finite ``y0``, ``x0``, ``g``."""
    if not comp.m >= 0 or not math.isfinite(comp.m):
        raise ValueError(f"m must be >= 0 kg (0: case 1, massless junction), got {comp.m}")
    if not comp.k1 > 0 or not math.isfinite(comp.k1):
        raise ValueError(f"k1 must be > 0 N/m, got {comp.k1}")
    for k in ("y0", "x0", "g"):
        if not math.isfinite(getattr(comp, k)):
            raise ValueError(f"{k} must be a finite number, got {getattr(comp, k)}")


@register
class HeaveVessel(kernels.Compiled, NativeComponent):
    """Mass-spring heave rig with an elastic tension-only line to the winch."""

    type_name = "heave_vessel"
    variables = rig_parameter_variables() + [
        Real("k_line", "parameter", 2.0e4, "N/m", "line stiffness"),
        Real("c_line", "parameter", 100.0, "N.s/m", "line damping"),
        Real("max_substep", "parameter", 2.5e-4, "s", "largest RK4 substep (m > 0)"),
        Real("z_osc", "input", 0.5, "m", "oscillator position (down from roof)"),
        Real("l_w", "input", 0.0, "m", "line wound in on the winch drum"),
        Real("v_w", "input", 0.0, "m/s", "winding speed"),
        Real("x", "output", 0.8, "m", "mass / junction position (down from roof)",
             depends_on=_FT),
        Real("v", "output", 0.0, "m/s", "mass / junction velocity (down positive)",
             depends_on=_FT),
        Real("T", "output", 0.0, "N", "line tension (>= 0)", depends_on=_FT),
        Real("f_spring", "output", 0.0, "N", "spring force = force on the oscillator "
             "(tension positive)", depends_on=_FT),
        Real("slack", "output", 0.0, "1", "1 while the line is slack", depends_on=_FT),
    ]

    def check_parameters(self):
        check_rig_parameters(self)
        for k in ("k_line", "max_substep"):
            if not getattr(self, k) > 0:
                raise ValueError(f"{k} must be > 0, got {getattr(self, k)}")
        if not self.c_line >= 0 or self.c_line == math.inf:
            raise ValueError(f"c_line must be >= 0 N.s/m and finite, got {self.c_line}")

    def _kernel(self):
        global _lib
        _, _lib = kernels.load()
        k = kernels.Kernel("cosim_vessel")
        for name in ("m", "k1", "y0", "x0", "g", "k_line", "c_line", "max_substep"):
            setattr(k.ptr, name, getattr(self, name))
        return k

    def tension(self, x, v, l_w, v_w):
        """Line tension [N] for mass state (x, v) and drum (l_w, v_w); tension only."""
        k = self._kernel()
        return _lib.cosim_vessel_tension(k.ptr, x, v, l_w, v_w)

    def static_position(self, z, l_w):
        """Equilibrium x at rest (v = v_w = 0) for oscillator z and drum l_w."""
        k = self._kernel()
        return _lib.cosim_vessel_static_position(k.ptr, z, l_w)

    def initialize(self):
        k = self._k = self._kernel()
        _lib.cosim_vessel_init(k.ptr, self.z_osc, self.l_w, self.v_w)
        self.__dict__.update(zip(OUTPUTS, k.out))
        self._block = kernels.Block("cosim_vessel_cstep", k, _FT, OUTPUTS)
