"""``barge_3dof``: the vertical-plane barge of MODELS.md section 3 (surge x, heave z,
pitch theta), linear, at full scale or at model scale 1:``scale``.

Axes: x forward [m], z up [m], pitch theta [rad] about the y axis (to port), positive
bow *down*; a body point at (a_x, a_z) from the centre of gravity is at::

    p = [x + a_x cos(theta) + a_z sin(theta),  z - a_x sin(theta) + a_z cos(theta)]
    v_p = [v_x + omega r_z,  v_z - omega r_x]          (r = p - [x, z], omega = theta')

and a force F = (F_x, F_z) there gives the pitch moment M = r_z F_x - r_x F_z [N m].

Dynamics: (M_rb + M_a) eta'' + D eta' + G eta = f, eta = [x, z, theta],
f = [X, Z, M] = the external inputs (waves, any resultant) plus the line forces.
State s = [eta, eta'], s' = A s + B f, A = [[0, I], [-M^-1 G, -M^-1 D]],
B = [[0], [M^-1]].  Each step holds f (zero-order hold) and advances s *exactly*:
s(t + h) = Ad s(t) + Bd f, [[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] h) (cached per
step size).  So with the resultant inputs alone the component is exact for inputs that
are constant over the step.

Lines: up to :data:`N_LINES` lines, line i pulls with tension ``T<i>`` >= 0 [N] (a
negative input is taken as 0: a line cannot push) from the body point
(``a<i>_x``, ``a<i>_z``) towards its fixed earth point (``w<i>_x``, ``w<i>_z``) - the
fairlead or winch; the direction is recomputed from the geometry at the start of every
step (the only non-linear part, held over the step).  A line whose four coordinates
a<i>_x, a<i>_z, w<i>_x, w<i>_z are all 0 is unused; a tension on it stops the run
(ComponentError) instead of being dropped silently.  Outputs per line: the attachment
point's position and velocity (what a mooring simulator and a winch need), its length
and the length's rate (what a winch's line stretches by: ``winch_line``).

Matrices: the section-3 panel-code values at full scale, converted entry by entry by
:meth:`cosim.scaling.Froude.matrix_to_model` (rotational DOFs add a power of length per
index); all variables are then in model-scale SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from ..component import ComponentError, NativeComponent, Real
from ..registry import register
from ..scaling import DOF_3, SEA_OVER_BASIN, Froude

N_LINES = 4

# MODELS.md section 3, full scale, order surge, heave, pitch
M_A = [[7.7760e5, 1.7430, 7.9350e6], [-2.0790e1, 2.2190e7, 3.1740e3],
       [8.2720e6, 2.1710e3, 1.3910e10]]
D_FULL = [[3.3870e5, 5.8920, 3.0510e7], [1.2520e1, 1.1510e7, 1.8990e3],
          [3.0270e7, 1.7850e3, 5.8990e9]]
G_FULL = [[0.0, 0.0, 0.0], [0.0, 2.4700e7, -3.0010e2], [0.0, -3.0010e2, 1.6930e10]]
M_RB = [[7.5550e6, 0.0, 4.0260e-8], [0.0, 7.5550e6, 9.4160e-8],
        [4.0260e-8, 9.4160e-8, 7.5550e6]]
WAVE_PERIOD_FULL = 7.0
"""[s] the period the section-3 matrices were computed at (2 m amplitude)."""


@dataclass(frozen=True)
class VesselMatrices:
    """Mass (rigid body + added), damping and restoring matrices of a linear vessel,
    SI units per entry (translational kg, N s/m, N/m; rotational rows/columns with one
    more power of m each)."""

    M: np.ndarray
    D: np.ndarray
    G: np.ndarray
    rotational: tuple = DOF_3
    wave_period: float | None = None       # [s] at this scale, if known
    names: tuple = ("x", "z", "theta")

    @classmethod
    def barge(cls) -> "VesselMatrices":
        """MODELS.md section 3 at full scale."""
        return cls(np.add(M_RB, M_A), np.array(D_FULL, float), np.array(G_FULL, float),
                   DOF_3, WAVE_PERIOD_FULL)

    def to_model(self, froude: Froude) -> "VesselMatrices":
        """These full-scale matrices at model scale 1:froude.scale."""
        r = self.rotational
        return VesselMatrices(froude.matrix_to_model(self.M, "mass", r),
                              froude.matrix_to_model(self.D, "damping", r),
                              froude.matrix_to_model(self.G, "stiffness", r), r,
                              None if self.wave_period is None
                              else self.wave_period / froude.time, self.names)

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of s = [eta, eta'] driven by the generalised force f."""
        n = len(self.rotational)
        minv = np.linalg.inv(self.M)
        a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ self.G, -minv @ self.D]])
        b = np.vstack([np.zeros((n, n)), minv])
        return a, b


def froude_krylov_box(length: float, beam: float, draught: float, amplitude: float,
                      period: float, rho: float = 1025.0, g: float = 9.81,
                      z_g: float = 0.0) -> tuple[complex, complex, complex]:
    """Froude-Krylov wave excitation [X, Z, M] of a box barge, complex amplitudes.

    Regular deep-water wave along +x, elevation ``amplitude`` cos(w t - k x) [m] at the
    CoG (x = 0), k = w^2 / g; the undisturbed dynamic pressure rho g a e^(k z)
    cos(w t - k x) (z up from the still water level) integrated over the wetted bottom
    (z = -draught) and the two end walls of a box of ``length`` x ``beam`` x
    ``draught`` [m] - no diffraction, no radiation, so a first estimate where no panel
    code is at hand.  Pitch moment about the CoG at height ``z_g`` [m], bow down
    positive (M = r_z F_x - r_x F_z, as :class:`Barge3dof`).  Each force is
    Re(C e^(i w t)) [N, N m] = |C| sin(w t + arg C + pi/2)."""
    k = (2.0 * math.pi / period) ** 2 / g
    q = rho * g * amplitude * beam
    half = 0.5 * length * k
    bottom = math.exp(-k * draught)
    wall = (1.0 - bottom) / k                           # int e^(kz) dz over the wall
    # int (z - z_g) e^(kz) dz over [-draught, 0]
    wall_arm = -1.0 / k**2 + bottom * (draught / k + 1.0 / k**2) - z_g * wall
    x_sin = 2.0 * (math.sin(half) / k**2 - 0.5 * length * math.cos(half) / k)  # int x sin(kx)
    ends = 2j * math.sin(half)                          # e^(ikL/2) - e^(-ikL/2)
    X = q * wall * ends
    Z = q * bottom * 2.0 * math.sin(half) / k + 0j
    M = 1j * q * bottom * x_sin + q * wall_arm * ends
    return X, Z, M


def zero_order_hold(a: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation over h [s] with the input held: (Ad, Bd)."""
    n, m = b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = a, b
    e = expm(big * h)
    return e[:n, :n], e[:n, n:]


def line_wrench(r, u) -> tuple[float, float, float]:
    """[X, Z, M] of a unit pull along u = (u_x, u_z) at arm r = (r_x, r_z) from the CoG."""
    return (u[0], u[1], r[1] * u[0] - r[0] * u[1])


def per_line_variables(specs, outputs_depend_on=()) -> list:
    """Real variables repeated for lines 1..N_LINES: ``specs`` rows (name, causality,
    start, unit, description) with ``{i}`` in name and description for the line number;
    outputs get direct feed-through from ``outputs_depend_on``."""
    return [Real(name.format(i=i), caus, start, unit, desc.format(i=i),
                 depends_on=outputs_depend_on if caus == "output" else ())
            for i in range(1, N_LINES + 1) for name, caus, start, unit, desc in specs]


EARTH_POINT = [
    ("w{i}_x", "parameter", 0.0, "m", "line {i} fixed earth point x"),
    ("w{i}_z", "parameter", 0.0, "m", "line {i} fixed earth point z"),
]
"""Where line i ends in the earth frame (fairlead or winch), shared with the allocation."""

LINE_VARIABLES = [
    ("T{i}", "input", 0.0, "N", "line {i} tension (>= 0, pulls towards w{i})"),
    ("a{i}_x", "parameter", 0.0, "m", "line {i} attachment, body x from CoG"),
    ("a{i}_z", "parameter", 0.0, "m", "line {i} attachment, body z from CoG"),
] + EARTH_POINT + [
    ("p{i}_x", "output", 0.0, "m", "line {i} attachment point x (earth)"),
    ("p{i}_z", "output", 0.0, "m", "line {i} attachment point z (earth, up)"),
    ("p{i}_vx", "output", 0.0, "m/s", "line {i} attachment point velocity x"),
    ("p{i}_vz", "output", 0.0, "m/s", "line {i} attachment point velocity z"),
    ("l{i}", "output", 0.0, "m", "line {i} length, attachment to earth point"),
    ("l{i}_rate", "output", 0.0, "m/s", "line {i} length rate d l{i}/dt = -u . v_p"),
]


@register
class Barge3dof(NativeComponent):
    """Linear 3-DOF (surge, heave, pitch) barge, exact ZOH steps, per-line forces."""

    type_name = "barge_3dof"
    variables = [
        Real("scale", "parameter", 1.0, "1", "model scale 1:scale (1 = full scale)"),
        Real("rho_ratio", "parameter", SEA_OVER_BASIN, "1", "rho_full / rho_model"),
        Real("x0", "parameter", 0.0, "m", "initial surge"),
        Real("z0", "parameter", 0.0, "m", "initial heave (up)"),
        Real("theta0", "parameter", 0.0, "rad", "initial pitch (bow down)"),
        Real("X", "input", 0.0, "N", "external surge force (waves, ...)"),
        Real("Z", "input", 0.0, "N", "external heave force (up)"),
        Real("M", "input", 0.0, "N.m", "external pitch moment (bow down)"),
        Real("x", "output", 0.0, "m", "surge"),
        Real("z", "output", 0.0, "m", "heave (up)"),
        Real("theta", "output", 0.0, "rad", "pitch (bow down)"),
        Real("vx", "output", 0.0, "m/s", "surge velocity"),
        Real("vz", "output", 0.0, "m/s", "heave velocity"),
        Real("omega", "output", 0.0, "rad/s", "pitch rate"),
        Real("F_X", "output", 0.0, "N", "total surge force applied over the last step"),
        Real("F_Z", "output", 0.0, "N", "total heave force applied over the last step"),
        Real("F_M", "output", 0.0, "N.m", "total pitch moment applied over the last step"),
    ] + per_line_variables(LINE_VARIABLES)

    def check_parameters(self):
        for key in ("scale", "rho_ratio"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{key} must be a finite number > 0, got {v}")
        mats = VesselMatrices.barge()
        if self.scale != 1.0:
            mats = mats.to_model(Froude(self.scale, self.rho_ratio))
        self.matrices = mats
        self._a, self._b = mats.state_space()
        self._zoh = {}
        self._lines = [i for i in range(1, N_LINES + 1)
                       if any(getattr(self, f"{k}{i}_{c}") for k in "aw" for c in "xz")]

    def initialize(self):
        self._s = np.array([self.x0, self.z0, self.theta0, 0.0, 0.0, 0.0])
        self._outputs()

    def line_geometry(self, i: int):
        """(p, v, r, u, length) of line i now: attachment point, its velocity, arm from
        the CoG, unit vector towards the earth point, length (all earth frame)."""
        x, z, th, vx, vz, om = self._s
        ax, az = getattr(self, f"a{i}_x"), getattr(self, f"a{i}_z")
        c, s = math.cos(th), math.sin(th)
        r = (ax * c + az * s, -ax * s + az * c)
        p = (x + r[0], z + r[1])
        v = (vx + om * r[1], vz - om * r[0])
        d = (getattr(self, f"w{i}_x") - p[0], getattr(self, f"w{i}_z") - p[1])
        length = math.hypot(*d)
        u = (d[0] / length, d[1] / length) if length > 0 else (0.0, 0.0)
        return p, v, r, u, length

    def generalised_force(self) -> np.ndarray:
        """[X, Z, M] now: external inputs plus every line's pull at its attachment."""
        f = np.array([self.X, self.Z, self.M], dtype=float)
        for i in range(1, N_LINES + 1):
            if i not in self._lines and getattr(self, f"T{i}") > 0:
                raise ComponentError(f"line {i} has tension {getattr(self, f'T{i}')} N but "
                                     f"no geometry (set a{i}_x/a{i}_z and w{i}_x/w{i}_z)",
                                     self.name, self.time)
        fx, fz, fm = f
        for i, (wx, wz, wm) in self._wrenches:    # geometry at the start of the step
            t = max(0.0, getattr(self, f"T{i}"))
            fx, fz, fm = fx + t * wx, fz + t * wz, fm + t * wm
        return np.array([fx, fz, fm])

    def step(self, t, dt):
        f = self.generalised_force()
        ad_bd = self._zoh.get(dt)
        if ad_bd is None:
            ad_bd = self._zoh[dt] = zero_order_hold(self._a, self._b, dt)
        self._s = ad_bd[0] @ self._s + ad_bd[1] @ f
        self.F_X, self.F_Z, self.F_M = (float(v) for v in f)
        self._outputs()

    def _outputs(self):
        (self.x, self.z, self.theta, self.vx, self.vz, self.omega) = (float(v) for v in self._s)
        self._wrenches = []
        for i in range(1, N_LINES + 1):
            p, v, r, u, length = self.line_geometry(i)
            if i in self._lines:
                self._wrenches.append((i, line_wrench(r, u)))
            setattr(self, f"p{i}_x", p[0]); setattr(self, f"p{i}_z", p[1])    # noqa: E702
            setattr(self, f"p{i}_vx", v[0]); setattr(self, f"p{i}_vz", v[1])  # noqa: E702
            setattr(self, f"l{i}", length)
            setattr(self, f"l{i}_rate", -(u[0] * v[0] + u[1] * v[1]))
