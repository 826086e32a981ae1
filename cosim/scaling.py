"""Froude scaling between a model-scale test and the full-scale structure.

Froude similitude keeps gravity-to-inertia forces equal (Fr = U / sqrt(g L) the same at
both scales, g the same), with a length scale ``scale`` = lambda = L_full / L_model and
a density ratio ``rho_ratio`` = rho_full / rho_model (sea water over basin water, e.g.
1025 / 1000 = 1.025; 1 for the same fluid).  A quantity of SI dimension
m^a kg^b s^c scales as::

    full = model * lambda^a * (rho_ratio lambda^3)^b * lambda^(c/2)

so length lambda, time and velocity sqrt(lambda), acceleration 1, mass and force
rho_ratio lambda^3, moment rho_ratio lambda^4, power rho_ratio lambda^3.5, stiffness
(N/m) rho_ratio lambda^2, frequency 1/sqrt(lambda); angles are not scaled.  Units are
read by :mod:`cosim.units` (prefixes convert, e.g. ``kN``), so any declared unit of a
component variable can be scaled.  This module is the one place for these relations.

Matrices (mass, damping, stiffness of a multi-DOF body) are scaled entry by entry from
each entry's own unit: entry (i, j) is the translational unit (kg, N s/m, N/m) times
m^(r_i + r_j), r = 1 for a rotational DOF (pitch-pitch inertia kg m^2, surge-pitch
coupling kg m) - :meth:`Froude.matrix_factors`.  Scaling whole columns only (as the
source study did) is wrong for the rotational rows (MODELS.md section 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import units

_M, _KG, _S, _A, _K, _RAD = range(6)

SEA_OVER_BASIN = 1.026
"""rho_full / rho_model, sea water over basin fresh water (MODELS.md section 2)."""

QUANTITIES = {
    "length": "m", "time": "s", "velocity": "m/s", "acceleration": "m/s2",
    "angle": "rad", "angular_velocity": "rad/s", "angular_acceleration": "rad/s2",
    "mass": "kg", "force": "N", "moment": "N.m", "stiffness": "N/m",
    "damping": "N.s/m", "frequency": "Hz", "power": "W", "inertia": "kg.m2",
}
"""Named quantities (MODELS.md section 2 and a few more) -> their SI unit."""

MATRIX_UNITS = {"mass": "kg", "damping": "N.s/m", "stiffness": "N/m"}
"""Matrix kind -> the unit of a translational-translational entry."""

DOF_3 = (False, False, True)
"""Which DOFs are rotational for the vertical-plane [surge, heave, pitch] order."""
DOF_6 = (False, False, False, True, True, True)
"""... and for [surge, sway, heave, roll, pitch, yaw]."""


@dataclass(frozen=True)
class Froude:
    """Froude map for length scale ``scale`` (lambda) and ``rho_ratio``, each in
    [1e-6, 1e6] (:data:`LIMITS`: beyond, a moment factor lambda^4 leaves the floats)."""

    scale: float
    rho_ratio: float = 1.0
    LIMITS = (1e-6, 1e6)

    def __post_init__(self):
        lo, hi = self.LIMITS
        for key in ("scale", "rho_ratio"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and lo <= v <= hi):
                raise ValueError(f"{key} must be a number in [{lo:g}, {hi:g}], got {v!r}")

    def factor(self, unit: str) -> float:
        """full-scale value / model-scale value for a quantity in ``unit`` (SI-based
        dimension; the unit's own prefix cancels).  ValueError for units with electric
        current or temperature, which Froude similitude does not scale."""
        try:
            dims = units.parse(unit)[0]
        except units.UnitError as e:
            raise ValueError(str(e)) from None
        if dims[_A] or dims[_K]:
            raise ValueError(f"unit '{unit}': Froude scaling covers length, mass, time "
                             "and angle only")
        lam = float(self.scale)
        return (lam ** dims[_M] * (self.rho_ratio * lam ** 3) ** dims[_KG]
                * lam ** (dims[_S] / 2.0))

    def to_full(self, value: float, unit: str) -> float:
        """Model-scale ``value`` in ``unit`` -> full-scale value in the same unit."""
        return value * self.factor(unit)

    def to_model(self, value: float, unit: str) -> float:
        """Full-scale ``value`` in ``unit`` -> model-scale value in the same unit."""
        return value / self.factor(unit)

    def quantity_factor(self, quantity: str) -> float:
        """full / model for a named quantity of :data:`QUANTITIES` (ValueError if unknown)."""
        if quantity not in QUANTITIES:
            raise ValueError(f"unknown quantity '{quantity}' (known: "
                             f"{', '.join(sorted(QUANTITIES))})")
        return self.factor(QUANTITIES[quantity])

    def matrix_factors(self, kind: str, rotational) -> np.ndarray:
        """full / model per entry of an n x n ``kind`` matrix ('mass', 'damping',
        'stiffness' or a translational unit such as 'kg'); ``rotational[i]`` True for a
        rotational DOF i: entry (i, j) picks up lambda^(r_i + r_j) over the
        translational factor (its unit has m^(r_i + r_j) more)."""
        base = self.factor(MATRIX_UNITS.get(kind, kind))
        r = np.array([1.0 if x else 0.0 for x in rotational])
        return base * float(self.scale) ** (r[:, None] + r[None, :])

    def matrix_to_full(self, matrix, kind: str, rotational) -> np.ndarray:
        """Model-scale matrix -> full scale, entry by entry (:meth:`matrix_factors`)."""
        m = self._square(matrix, rotational)
        return m * self.matrix_factors(kind, rotational)

    def matrix_to_model(self, matrix, kind: str, rotational) -> np.ndarray:
        """Full-scale matrix -> model scale, entry by entry."""
        m = self._square(matrix, rotational)
        return m / self.matrix_factors(kind, rotational)

    @staticmethod
    def _square(matrix, rotational) -> np.ndarray:
        m = np.asarray(matrix, dtype=float)
        n = len(rotational)
        if m.shape != (n, n):
            raise ValueError(f"expected a {n}x{n} matrix, got shape {m.shape}")
        return m

    @property
    def length(self) -> float:
        return self.factor("m")

    @property
    def time(self) -> float:
        return self.factor("s")

    @property
    def velocity(self) -> float:
        return self.factor("m/s")

    @property
    def force(self) -> float:
        return self.factor("N")

    def full_step_ns(self, dt_ns: int) -> int:
        """A model-scale step [integer ns] as a full-scale step [integer ns, rounded]."""
        return int(round(dt_ns * self.time))
