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
* ``T1`` .. ``T8`` [N]: each fairlead's line tension (0 for absent lines).

Time is scaled too: a model-scale step dt is a full-scale step dt * sqrt(scale).  The
outputs after a step are those at the step's end for the pose read at that step
(no direct feed-through), so with Gauss-Seidel and the wave stepped first the pose is the
one at t + dt.  ``scale = 1`` runs at full scale.
"""

from __future__ import annotations

import math

from ..component import NativeComponent, Real, String
from ..scaling import Froude
from . import linefile

N_TENSIONS = linefile.MAX_FAIRLEADS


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
        Real("f_ref", "output", 0.0, "N", "vertical pull of the lines on the vessel, down "
             "positive (model scale)"),
        Real("fx", "output", 0.0, "N", "horizontal pull along +x (model scale)"),
    ] + [Real(f"T{i + 1}", "output", 0.0, "N", f"fairlead tension of line {i + 1} "
              "(model scale)") for i in range(N_TENSIONS)]


class ScaledMooring(NativeComponent):
    """Full-scale line model behind model-scale motion in / force out.

    Subclasses implement ``_start(positions)`` (equilibrium at the start pose) and
    ``_advance(start, velocity, t_full, dt_full)``; both return the full-scale force
    [N] of the lines on each fairlead as (fx, fy, fz), MoorDyn axes (z up)."""

    def check_parameters(self):
        if not self.file:
            raise ValueError("file: a MoorDyn v2 line file is required "
                             "(e.g. scenarios/mooring/fpso_line.txt)")
        try:
            self._froude = Froude(self.scale, self.rho_ratio)
        except ValueError as e:
            raise ValueError(str(e)) from None
        self._lines = linefile.read(self.file)
        self._open()

    def _open(self):
        """Load the line file into the line code (errors: ValueError naming the file)."""

    def _positions(self):
        lam = self._froude.length
        dx, dz = self.surge * lam, self.heave * lam
        return [(x + dx, y, z + dz) for x, y, z in self._lines.fairleads]

    def _publish(self, forces):
        k = 1.0 / self._froude.force
        self.fx = k * sum(f[0] for f in forces)
        self.f_ref = -k * sum(f[2] for f in forces)
        for i in range(N_TENSIONS):
            setattr(self, f"T{i + 1}",
                    k * math.sqrt(sum(c * c for c in forces[i])) if i < len(forces) else 0.0)

    def initialize(self):
        pose = self._positions()
        if getattr(self, "_pose", None) != pose:
            self._pose = pose
            self._publish(self._start(pose))

    def step(self, t, dt):
        new = self._positions()
        dt_full = dt * self._froude.time
        vel = [tuple((b - a) / dt_full for a, b in zip(p0, p1))
               for p0, p1 in zip(self._pose, new)]
        forces = self._advance(self._pose, vel, t * self._froude.time, dt_full)
        self._pose = new
        self._publish(forces)
