"""``winch_line``: the elastic, tension-only line from a body's attachment point to a
winch drum (one line of the 3-DOF barge's winches).

The line runs from the attachment point on the body over a fixed pulley (the earth
point of ``barge_3dof``: ``l`` is the distance between them, ``l_rate`` its rate) onto
the drum, which has wound in ``l_w`` (``motor_winch.l_w``, rate ``v_w``).  With ``l0``
the unstretched length from attachment to drum at ``l_w = 0``, the stretch and the
tension are [m, N, m/s]::

    s = l + l_w - l0,    T = max(0, k_line s + c_line (l_rate + v_w))  if s > 0, else 0

(slack: T = 0; a line cannot push).  ``k_line`` is the series stiffness of everything
between body and drum - on the heave rig the soft spring k1 (50 N/m) in series with
the stiff line, which is what sets the force loop's gain (T' = k_line v_w for a still
body), so the case-1 controller gains carry over.  ``l0`` NaN (default): chosen at
initialization so that the line starts at tension ``T0`` (``l0 = l + l_w - T0 /
k_line``).  Tension and slack have direct feed-through from all four inputs; the
drum's kinematics come from the winch's states and the body's from its states, so
there is no algebraic loop.
"""

from __future__ import annotations

import math

from ..component import NativeComponent, Real
from ..registry import register

_INPUTS = [("l", "m", "attachment point -> pulley distance"), ("l_rate", "m/s", "its rate"),
           ("l_w", "m", "line wound in on the drum"), ("v_w", "m/s", "winding speed")]
_FT = tuple(name for name, _, _ in _INPUTS)


@register
class WinchLine(NativeComponent):
    """Spring-damper line, tension only, between a body point and a winch drum."""

    type_name = "winch_line"
    variables = [
        Real("k_line", "parameter", 50.0, "N/m", "series stiffness body -> drum"),
        Real("c_line", "parameter", 0.0, "N.s/m", "line damping"),
        Real("l0", "parameter", math.nan, "m", "unstretched length at l_w = 0 (NaN: from "
             "T0 at the start)"),
        Real("T0", "parameter", 0.0, "N", "tension at the start when l0 is NaN"),
    ] + [Real(name, "input", 0.0, unit, desc) for name, unit, desc in _INPUTS] + [
        Real("T", "output", 0.0, "N", "line tension (>= 0)", depends_on=_FT),
        Real("slack", "output", 0.0, "1", "1 while the line is slack", depends_on=_FT),
    ]

    def check_parameters(self):
        if not (self.k_line > 0 and math.isfinite(self.k_line)):
            raise ValueError(f"k_line must be a finite number > 0 N/m, got {self.k_line}")
        if not (self.c_line >= 0 and math.isfinite(self.c_line)):
            raise ValueError(f"c_line must be >= 0 N.s/m and finite, got {self.c_line}")
        if not (self.T0 >= 0 and math.isfinite(self.T0)):
            raise ValueError(f"T0 must be >= 0 N, got {self.T0}")
        if math.isinf(self.l0):
            raise ValueError(f"l0 must be finite (or NaN: from T0), got {self.l0}")

    def initialize(self):
        self._l0 = (self.l + self.l_w - self.T0 / self.k_line) if math.isnan(self.l0) \
            else self.l0
        self._tension()

    def step(self, t, dt):
        self._tension()

    def _tension(self):
        s = self.l + self.l_w - self._l0
        t = self.k_line * s + self.c_line * (self.l_rate + self.v_w) if s > 0 else 0.0
        self.T = t if t > 0 else 0.0
        self.slack = 0.0 if t > 0 else 1.0
