"""Mooring lines computed at full scale behind a Froude-scaled interface.

Base of ``moordyn_mooring`` (dynamic) and ``catenary_mooring`` (quasi-static).  The
lines come from a MoorDyn v2 file (:mod:`cosim.models.linefile`) at full scale.  The
vessel's motion comes in at model scale (``surge`` along MoorDyn's +x, ``heave`` up
positive from the rest pose, metres, as ``wave_sine.heave``); each fairlead of the file
is moved rigidly by ``scale * (surge, 0, heave)``.  Forces go out at model scale
(:class:`cosim.scaling.Froude`, full = model * rho_ratio * scale^3):

* ``f_ref`` [N]: the lines' vertical pull on the vessel, *down* positive (tension
  positive, like ``lookup_mooring.f_ref``, which it can replace);
* ``fx`` [N]: their horizontal pull along +x;
* ``T1`` .. ``T8`` [N]: the line tension at each coupled point of the file, in point-ID
  order (0 for absent or broken lines).

Line break: setting the tunable parameter ``break_line`` to k (a scenario event, at a
time or on a condition such as ``mooring.T3 > 8``) breaks the line at fairlead k at the
start of the next step: its tension is 0 from then on and the run goes on with the
others (the motion is prescribed, so the remaining lines keep their own tensions; the
resultant ``fx``/``f_ref`` loses the broken line's share).  Broken lines stay broken;
``lines_broken`` counts them.

Time is scaled too: a model-scale step dt is a full-scale step dt * sqrt(scale).  The
outputs after a step are those at the step's end for the pose read at that step
(no direct feed-through), so with Gauss-Seidel and the wave stepped first the pose is the
one at t + dt.  ``scale = 1`` runs at full scale.
"""

from __future__ import annotations

import math

from ..component import ComponentError, NativeComponent, Real, String
from ..errors import UserError
from ..scaling import Froude
from . import linefile

N_TENSIONS = linefile.MAX_FAIRLEADS
_T = [f"T{i + 1}" for i in range(N_TENSIONS)]


def scaled_mooring_variables(kind: str):
    """Variables shared by the line-file mooring components."""
    return [
        String("file", start="", description=f"MoorDyn v2 line file ({kind}, full scale)"),
        Real("scale", "parameter", 70.0, "1", "Froude length scale lambda = L_full / "
             "L_model (1: full scale)"),
        Real("rho_ratio", "parameter", 1.025, "1", "rho_full / rho_model (sea water / "
             "basin water)"),
        Real("heave", "input", 0.0, "m", "vessel heave, up positive from the rest pose "
             "(model scale)"),
        Real("surge", "input", 0.0, "m", "vessel surge along the file's +x (model scale)"),
        Real("break_line", "parameter", 0.0, "1", "set to k (1..8) to break the line at "
             "fairlead k; 0: none", variability="tunable"),
        Real("f_ref", "output", 0.0, "N", "vertical pull of the lines on the vessel, down "
             "positive (model scale)"),
        Real("fx", "output", 0.0, "N", "horizontal pull along +x (model scale)"),
        Real("lines_broken", "output", 0.0, "1", "number of broken lines"),
    ] + [Real(f"T{i + 1}", "output", 0.0, "N", f"tension of the line at fairlead {i + 1} "
              "(model scale)") for i in range(N_TENSIONS)]


class ScaledMooring(NativeComponent):
    """Full-scale line model behind model-scale motion in / force out.

    Subclasses implement ``_start(positions)`` (equilibrium at the start pose) and
    ``_advance(start, velocity, t_full, dt_full)``.  Positions [m], velocities [m/s]
    and the returned full-scale forces [N] of the lines on the fairleads are flat
    sequences (x1, y1, z1, x2, ...) in MoorDyn axes (z up), as MoorDyn takes them."""

    def check_parameters(self):
        froude = Froude(self.scale, self.rho_ratio)
        self._lam, self._tfac, self._kf = froude.length, froude.time, 1.0 / froude.force
        self._lines = self._pose = None
        if not self.file:   # set later (an exported FMU's start value): initialize() checks
            return
        self._lines = linefile.read(self.file)
        self._base = [c for p in self._lines.fairleads for c in p]
        self._broken: set[int] = set()
        self._check_break()
        self._open()

    def _check_break(self) -> int:
        """The fairlead index (0-based) ``break_line`` asks to break now, or -1."""
        k = self.break_line
        n = len(self._lines.fairleads)
        if k == 0:
            return -1
        if k != int(k) or not 1 <= k <= n:
            raise ValueError(f"break_line must be 0 or a fairlead number 1..{n}, got {k}")
        return -1 if int(k) - 1 in self._broken else int(k) - 1

    def _break(self, i: int) -> None:
        """Detach the line at fairlead i (0-based) in the line code."""

    def _open(self):
        """Load the line file into the line code (errors: ValueError naming the file)."""

    def _positions(self):
        d = (self.surge * self._lam, 0.0, self.heave * self._lam) * len(self._lines.fairleads)
        return [b + e for b, e in zip(self._base, d)]

    def _publish(self, forces):
        if self._broken:
            forces = list(forces)
            for i in self._broken:
                forces[3 * i:3 * i + 3] = (0.0, 0.0, 0.0)
        k = self._kf
        self.fx = k * sum(forces[0::3])
        self.f_ref = -k * sum(forces[2::3])
        n = len(forces) // 3
        for i in range(N_TENSIONS):
            setattr(self, _T[i], k * math.hypot(*forces[3 * i:3 * i + 3]) if i < n else 0.0)

    def initialize(self):
        if self._lines is None:   # bad input, found only now: a located UserError
            raise UserError("a MoorDyn v2 line file is required (e.g. "
                            "scenarios/mooring/fpso_line.txt)", f"{self.name}.file")
        pose = self._positions()
        if self._pose != pose:
            self._pose = pose
            self._publish(self._start(pose))

    def step(self, t, dt):
        try:
            i = self._check_break()
        except ValueError as e:
            raise ComponentError(str(e), self.name, t) from None
        if i >= 0:
            self._break(i)
            self._broken.add(i)
            self.lines_broken = float(len(self._broken))
        new = self._positions()
        dt_full = dt * self._tfac
        inv = 1.0 / dt_full
        vel = [(b - a) * inv for a, b in zip(self._pose, new)]
        forces = self._advance(self._pose, vel, t * self._tfac, dt_full)
        self._pose = new
        self._publish(forces)
