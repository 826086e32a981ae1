"""Mooring lines computed at full scale behind a Froude-scaled interface.

Base of ``moordyn_mooring`` (dynamic) and ``catenary_mooring`` (quasi-static).  The
lines come from a MoorDyn v2 file (:mod:`cosim.models.linefile`) at full scale; its
coupled points (the fairleads) are at the vessel's rest pose.  The vessel's motion comes
in at model scale, ``dofs`` says which:

* ``dofs: 1`` (default, the heave rig): ``heave`` (up positive from the rest pose, m, as
  ``wave_sine.heave``) and ``surge`` (along MoorDyn's +x) translate every fairlead by
  ``scale * (surge, 0, heave)``;
* ``dofs: 3`` (vertical-plane body, e.g. ``barge_3dof``): ``surge``, ``heave`` and
  ``pitch`` [rad] of the body reference point;
* ``dofs: 6``: ``surge``, ``sway``, ``heave``, ``roll``, ``pitch``, ``yaw``.

Body modes: the body reference point is at (``ref_x``, ``ref_y``, ``ref_z``) at rest
(file frame, full scale m; the barge's centre of gravity), fairlead i at a_i = its file
position - ref (body frame = file frame at rest).  At pose (d, angles) it is at::

    p_i = ref + scale * d + R a_i,   R = Rz(yaw) Ry(pitch) Rx(roll)

(intrinsic z-y'-x'' angles, MoorPy's ``rotationMatrix``; right-handed x, y, z up, so a
positive pitch puts the bow (+x) *down*, as ``barge_3dof``'s theta).  Rigid-body
kinematics: over a step the fairlead moves linearly from p_i(pose before) to p_i(pose
now), i.e. MoorDyn gets the chord velocity (p_new - p_old) / dt_full, the mean of the
rigid-body velocity v + omega x R a_i over the step (equal to first order in dt), which
puts every fairlead exactly at the next pose.  A rotation input outside the mode (pitch
with ``dofs: 1``, roll with ``dofs: 3``) is refused, never ignored.

Forces go out at model scale (:class:`cosim.scaling.Froude`, full = model * rho_ratio *
scale^3, moments * rho_ratio * scale^4), in every mode:

* ``fx``, ``fy``, ``fz`` [N]: the lines' resultant pull on the vessel along +x, +y, +z
  (up); ``f_ref`` [N] = -fz, *down* positive (tension positive, like
  ``lookup_mooring.f_ref``, which it can replace);
* ``mx``, ``my``, ``mz`` [N m] (body modes; 0 with ``dofs: 1``, which moves points, not
  a body): their moment about the body reference point where it is now (ref + scale d),
  sum of r_i x F_i, r_i = R a_i; ``my`` is ``barge_3dof``'s pitch moment M (bow down
  positive);
* ``T1`` .. ``T8`` [N]: the line tension at each coupled point of the file, in point-ID
  order (0 for absent or broken lines).

Line break: setting the tunable parameter ``break_line`` to k (a scenario event, at a
time or on a condition such as ``mooring.T3 > 8``) breaks the line at fairlead k at the
start of the next step: its tension is 0 from then on and the run goes on with the
others (the motion is prescribed, so the remaining lines keep their own tensions; the
resultant loses the broken line's share).  Broken lines stay broken; ``lines_broken``
counts them.

Time is scaled too: a model-scale step dt is a full-scale step dt * sqrt(scale).  The
outputs after a step are those at the step's end for the pose read at that step
(no direct feed-through), so with Gauss-Seidel and the vessel stepped first the pose is
the one at t + dt.  ``scale = 1`` runs at full scale.
"""

from __future__ import annotations

import math
import operator

from ..component import ComponentError, Integer, NativeComponent, Real, String
from ..errors import UserError
from ..scaling import Froude
from . import linefile

N_TENSIONS = linefile.MAX_FAIRLEADS
_T = [f"T{i + 1}" for i in range(N_TENSIONS)]
DOFS = {1: ("surge", "heave"), 3: ("surge", "heave", "pitch"),
        6: ("surge", "sway", "heave", "roll", "pitch", "yaw")}
"""The motion inputs each ``dofs`` mode uses."""
_MOTION = DOFS[6]
_MOTION_INPUTS = [
    ("heave", "m", "vessel heave, up positive from the rest pose (model scale)"),
    ("surge", "m", "vessel surge along the file's +x (model scale)"),
    ("sway", "m", "vessel sway along +y (model scale, dofs 6)"),
    ("roll", "rad", "roll about x (dofs 6)"),
    ("pitch", "rad", "pitch about y, bow (+x) down positive (dofs 3, 6)"),
    ("yaw", "rad", "yaw about z (dofs 6)"),
]


def rotation(roll: float, pitch: float, yaw: float):
    """R = Rz(yaw) Ry(pitch) Rx(roll) as nested row tuples (body -> earth frame)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return ((cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
            (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
            (-sp, cp * sr, cp * cr))


def scaled_mooring_variables(kind: str):
    """Variables shared by the line-file mooring components."""
    return [
        String("file", start="", description=f"MoorDyn v2 line file ({kind}, full scale)"),
        Real("scale", "parameter", 70.0, "1", "Froude length scale lambda = L_full / "
             "L_model (1: full scale)"),
        Real("rho_ratio", "parameter", 1.025, "1", "rho_full / rho_model (sea water / "
             "basin water)"),
        Integer("dofs", start=1, description="motion inputs: 1 heave (+ surge), 3 surge/"
                "heave/pitch of a body, 6 all six"),
    ] + [Real(f"ref_{a}", "parameter", 0.0, "m", f"body reference point at rest, file "
              f"{a} (full scale)") for a in "xyz"] + [
        Real(name, "input", 0.0, unit, desc) for name, unit, desc in _MOTION_INPUTS
    ] + [
        Real("break_line", "parameter", 0.0, "1", "set to k (1..8) to break the line at "
             "fairlead k; 0: none", variability="tunable"),
        Real("f_ref", "output", 0.0, "N", "vertical pull of the lines on the vessel, down "
             "positive (model scale)"),
    ] + [Real(f"f{a}", "output", 0.0, "N", f"resultant pull of the lines along +{a} "
              "(model scale; z up)") for a in "xyz"] + [
        Real(f"m{a}", "output", 0.0, "N.m", f"their moment about {a} at the body reference "
             "point (model scale; my: pitch, bow down positive; dofs 3, 6)") for a in "xyz"
    ] + [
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
        self._km = 1.0 / froude.factor("N.m")
        if self.dofs not in DOFS:
            raise ValueError(f"dofs must be 1, 3 or 6, got {self.dofs}")
        unused = [k for k in _MOTION if k not in DOFS[self.dofs]]
        self._unused = unused
        self._unused_get = operator.attrgetter(*unused) if len(unused) > 1 else None
        self._lines = self._pose = None
        if not self.file:   # set later (an exported FMU's start value): initialize() checks
            return
        self._lines = linefile.read(self.file)
        self._base = [c for p in self._lines.fairleads for c in p]
        ref = (self.ref_x, self.ref_y, self.ref_z)
        self._ref = ref
        self._arms = [tuple(c - r for c, r in zip(p, ref)) for p in self._lines.fairleads]
        n = self._n = len(self._arms)
        self._tnames = _T[:n]
        for name in _T[n:]:
            setattr(self, name, 0.0)
        self._rigid = self.dofs == 1          # translation only: the arms stay a_i
        self._r = [list(c) for c in zip(*self._arms)]   # arms now: x, y, z lists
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

    def _refuse_unused(self):
        for k in self._unused:
            if getattr(self, k):
                raise ComponentError(f"input {k} = {getattr(self, k)} needs dofs: "
                                     f"{3 if k == 'pitch' else 6} (dofs is {self.dofs})",
                                     self.name, self.time)

    def _positions(self):
        """Fairlead positions (flat, full scale) for the pose read now; sets
        ``self._shift`` (dofs 1: the translation x, z) or ``self._origin`` (where the
        body reference point is) and ``self._r`` (the arms from it, x, y, z lists)."""
        lam, get = self._lam, self._unused_get
        if get is None or any(get(self)):
            self._refuse_unused()
        if self._rigid:
            dx, dz = self._shift = (self.surge * lam, self.heave * lam)
            return list(map(operator.add, self._base, (dx, 0.0, dz) * self._n))
        dx, dy, dz = self.surge * lam, self.sway * lam, self.heave * lam
        rx, ry, rz = self._ref
        ox, oy, oz = self._origin = (rx + dx, ry + dy, rz + dz)
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = \
            rotation(self.roll, self.pitch, self.yaw)
        x = [r00 * a + r01 * b + r02 * c for a, b, c in self._arms]
        y = [r10 * a + r11 * b + r12 * c for a, b, c in self._arms]
        z = [r20 * a + r21 * b + r22 * c for a, b, c in self._arms]
        self._r = [x, y, z]
        out = []
        for a, b, c in zip(x, y, z):
            out += (ox + a, oy + b, oz + c)
        return out

    def _publish(self, forces):
        """Model-scale resultant, moment sum r_i x F_i about the body reference point
        and tensions from the full-scale fairlead forces (flat) at the pose now."""
        if self._broken:
            forces = list(forces)
            for i in self._broken:
                forces[3 * i:3 * i + 3] = (0.0, 0.0, 0.0)
        fx, fy, fz = forces[0::3], forces[1::3], forces[2::3]
        k, km, mul = self._kf, self._km, operator.mul
        self.__dict__.update(zip(self._tnames, map(k.__mul__, map(math.hypot, fx, fy, fz))))
        if not self._rigid:   # a body: its moments (dofs 1 has none, they stay 0)
            rx, ry, rz = self._r
            self.mx = km * (sum(map(mul, ry, fz)) - sum(map(mul, rz, fy)))
            self.my = km * (sum(map(mul, rz, fx)) - sum(map(mul, rx, fz)))
            self.mz = km * (sum(map(mul, rx, fy)) - sum(map(mul, ry, fx)))
        self.fx, self.fy, self.fz = k * sum(fx), k * sum(fy), k * sum(fz)
        self.f_ref = -self.fz

    def initialize(self):
        if self._lines is None:   # bad input, found only now: a located UserError
            raise UserError("a MoorDyn v2 line file is required (e.g. "
                            "scenarios/mooring/fpso_line.txt)", f"{self.name}.file")
        pose = self._positions()
        if self._pose != pose:
            self._pose = pose
            self._publish(self._start(pose))

    def step(self, t, dt):
        if self.break_line:
            try:
                i = self._check_break()
            except ValueError as e:
                raise ComponentError(str(e), self.name, t) from None
            if i >= 0:
                self._break(i)
                self._broken.add(i)
                self.lines_broken = float(len(self._broken))
        dt_full = dt * self._tfac
        inv = 1.0 / dt_full
        if self._rigid:     # every fairlead moves as the translation
            x0, z0 = self._shift
            new = self._positions()
            x1, z1 = self._shift
            vel = [(x1 - x0) * inv, 0.0, (z1 - z0) * inv] * self._n
        else:
            new = self._positions()
            vel = [(b - a) * inv for a, b in zip(self._pose, new)]
        forces = self._advance(self._pose, vel, t * self._tfac, dt_full)
        self._pose = new
        self._publish(forces)
