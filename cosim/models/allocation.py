"""Control allocation: a desired resultant tau = [X, Z, M] (vertical plane; any n-row
wrench in general) -> line tensions T with T_min <= T_i <= T_max (a line only pulls and
must stay taut).

The configuration matrix B (n x N) has one column per line, the wrench of a unit
tension: [u_x, u_z, r_z u_x - r_x u_z] for a line pulling along the unit vector u from
the arm r (earth frame, from the centre of gravity; pitch positive bow down, as in
:mod:`cosim.models.barge`).  :func:`allocate`:

0. If the weighted minimum-norm solution W^-1 B^T (B W^-1 B^T)^-1 tau of B T = tau lies
   within the bounds, it is the answer (closed form; the usual case).
1. Otherwise ``scipy.optimize.lsq_linear`` with the bounds gives the best achievable resultant,
   min ||B T - tau||; if that residual is zero (to round-off) the demand is feasible.
2. Feasible: the weighted minimum-norm tensions, min T^T W T subject to B T = tau and the
   bounds (a convex QP, solved by SLSQP from the step-1 point, then polished onto
   B T = tau on the lines off their bounds).
3. Infeasible: the step-1 tensions, ``feasible`` False and the achieved resultant - the
   caller sees the shortfall instead of a silent error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import lsq_linear, minimize

from ..component import Boolean, NativeComponent, Real
from ..registry import register
from .barge import EARTH_POINT, N_LINES, line_wrench, per_line_variables


@dataclass(frozen=True)
class Allocation:
    tensions: np.ndarray       # [N] per line
    achieved: np.ndarray       # B T, the resultant the tensions give
    feasible: bool
    residual: float            # ||B T - tau||


def allocate(b, tau, t_min, t_max, weights=None) -> Allocation:
    """Tensions for resultant ``tau`` (see the module docstring).  ``t_min``/``t_max``
    scalars or per-line arrays, 0 <= t_min <= t_max; ``weights`` > 0 per line (default 1)."""
    b = np.asarray(b, dtype=float)
    tau = np.asarray(tau, dtype=float)
    n = b.shape[1]
    lo, hi = _bounds(t_min, n), _bounds(t_max, n)
    if (lo < 0).any() or (hi < lo).any():
        raise ValueError("need 0 <= t_min <= t_max")
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != (n,) or (w <= 0).any():
        raise ValueError(f"weights: {n} numbers > 0")
    tol = 1e-9 * (math.sqrt(tau @ tau) + math.sqrt((b * b).sum()) * max(hi.max(), 1.0))
    bw = b / w                                         # B W^-1
    gram = bw @ b.T
    if _full_rank(gram):
        t = bw.T @ np.linalg.solve(gram, tau)         # min T^T W T s.t. B T = tau
        if (t >= lo).all() and (t <= hi).all():       # no bound active: the QP's answer
            achieved = b @ t
            e = achieved - tau
            return Allocation(t, achieved, True, math.sqrt(e @ e))
    if np.all(hi == lo):
        t = lo
    else:
        t = lsq_linear(b, tau, bounds=(lo, hi), method="bvls", tol=1e-14).x
    t = np.clip(t, lo, hi)
    res = float(np.linalg.norm(b @ t - tau))
    if res > tol:
        return Allocation(t, b @ t, False, res)
    sol = minimize(lambda x: float(x @ (w * x)), t, jac=lambda x: 2 * w * x,
                   bounds=list(zip(lo, hi)), method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda x: b @ x - tau,
                                 "jac": lambda x: b}],
                   options={"ftol": 1e-15, "maxiter": 500})
    cand = _polish(b, tau, np.clip(sol.x, lo, hi), lo, hi)
    if float(np.linalg.norm(b @ cand - tau)) <= tol:
        t = cand
    return Allocation(t, b @ t, True, float(np.linalg.norm(b @ t - tau)))


def _bounds(v, n: int) -> np.ndarray:
    """A scalar or per-line bound as an array of n."""
    if np.ndim(v) == 0:
        return np.full(n, float(v))
    return np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()


def _full_rank(gram: np.ndarray) -> bool:
    """B W^-1 B^T (symmetric, >= 0) is invertible: its Cholesky factor exists and no
    pivot is below 1e-12 of the largest diagonal entry (a cheap stand-in for the rank by
    SVD; a nearly singular layout goes to the bounded solver, which handles it)."""
    try:
        d = np.linalg.cholesky(gram).diagonal()
    except np.linalg.LinAlgError:
        return False
    return bool(d.min() ** 2 > 1e-12 * gram.diagonal().max())


def _polish(b, tau, t, lo, hi):
    """Remove the equality residual with the lines that are off their bounds."""
    free = (t > lo + 1e-12 * (hi - lo)) & (t < hi - 1e-12 * (hi - lo))
    if not free.any():
        return t
    out = t.copy()
    out[free] += np.linalg.lstsq(b[:, free], tau - b @ t, rcond=None)[0]
    return np.clip(out, lo, hi)


def configuration(arms, directions) -> np.ndarray:
    """B (3 x N) from per-line arms r = (r_x, r_z) and unit directions u (vertical plane)."""
    return np.array([line_wrench(r, u) for r, u in zip(arms, directions)]).T


def configuration_6dof(arms, directions) -> np.ndarray:
    """B (6 x N) for [X, Y, Z, K, M, N] from 3-D arms r and unit directions u: each
    column [u, r x u].  (Its y row and pitch sign follow the right-handed x-y-z axes:
    the vertical-plane pitch of :func:`configuration` is the 6-DOF M with y to port.)"""
    return np.array([np.concatenate([u, np.cross(r, u)])
                     for r, u in zip(np.asarray(arms, float), np.asarray(directions, float))]).T


LINE_VARIABLES = [
    ("p{i}_x", "input", 0.0, "m", "line {i} attachment point x (from the vessel)"),
    ("p{i}_z", "input", 0.0, "m", "line {i} attachment point z (up)"),
] + EARTH_POINT + [
    ("weight{i}", "parameter", 1.0, "1", "line {i} weight in T^T W T"),
    ("T{i}", "output", 0.0, "N", "line {i} tension reference"),
]
FEED_THROUGH = ["X_d", "Z_d", "M_d", "x", "z"] + [f"p{i}_{c}" for i in range(1, N_LINES + 1)
                                                 for c in "xz"]


@register
class LineAllocation(NativeComponent):
    """Desired resultant [X_d, Z_d, M_d] -> line tension references within bounds."""

    type_name = "line_allocation"
    variables = [
        Real("n_lines", "parameter", 4.0, "1", f"lines used, 1..{N_LINES}"),
        Real("T_min", "parameter", 0.0, "N", "minimum tension (pretension), >= 0"),
        Real("T_max", "parameter", 1e300, "N", "maximum tension"),
        Real("X_d", "input", 0.0, "N", "desired surge force"),
        Real("Z_d", "input", 0.0, "N", "desired heave force (up)"),
        Real("M_d", "input", 0.0, "N.m", "desired pitch moment (bow down)"),
        Real("x", "input", 0.0, "m", "vessel centre of gravity x"),
        Real("z", "input", 0.0, "m", "vessel centre of gravity z"),
        Real("X_a", "output", 0.0, "N", "achieved surge force", depends_on=FEED_THROUGH),
        Real("Z_a", "output", 0.0, "N", "achieved heave force", depends_on=FEED_THROUGH),
        Real("M_a", "output", 0.0, "N.m", "achieved pitch moment", depends_on=FEED_THROUGH),
        Real("residual", "output", 0.0, "1", "||achieved - desired|| (N and N m mixed)",
             depends_on=FEED_THROUGH),
        Boolean("feasible", "output", True, "the desired resultant is reproduced"),
        Real("infeasible_steps", "output", 0.0, "1", "steps with an infeasible demand"),
    ] + per_line_variables(LINE_VARIABLES, outputs_depend_on=FEED_THROUGH)

    def check_parameters(self):
        n = self.n_lines
        if not (n == int(n) and 1 <= n <= N_LINES):
            raise ValueError(f"n_lines must be an integer 1..{N_LINES}, got {n}")
        if not 0 <= self.T_min <= self.T_max:
            raise ValueError(f"need 0 <= T_min <= T_max, got {self.T_min}, {self.T_max}")
        lines = range(1, int(n) + 1)
        self._p_keys = [f"p{i}_{c}" for i in lines for c in "xz"]
        self._w = np.array([[getattr(self, f"w{i}_x"), getattr(self, f"w{i}_z")] for i in lines])
        self._weights = np.array([getattr(self, f"weight{i}") for i in lines])

    def configuration(self) -> np.ndarray:
        """B (3 x n_lines) now, from the attachment points read and the earth points."""
        v = self.__dict__
        p = np.array([v[k] for k in self._p_keys]).reshape(-1, 2)
        d = self._w - p
        length = np.hypot(d[:, 0], d[:, 1])
        if not (length > 0).all():
            i = int(np.argmin(length > 0)) + 1
            raise ValueError(f"line {i}: attachment point at its earth point")
        u = d / length[:, None]
        r = p - (self.x, self.z)
        return np.array([u[:, 0], u[:, 1], r[:, 1] * u[:, 0] - r[:, 0] * u[:, 1]])

    def _allocate(self):
        n = int(self.n_lines)
        a = allocate(self.configuration(), [self.X_d, self.Z_d, self.M_d], self.T_min,
                     self.T_max, self._weights)
        for i, t in enumerate(a.tensions, start=1):
            setattr(self, f"T{i}", float(t))
        self.X_a, self.Z_a, self.M_a = (float(v) for v in a.achieved)
        self.residual, self.feasible = a.residual, a.feasible
        return a

    def initialize(self):
        self._allocate()

    def step(self, t, dt):
        # the references for the coming step, from the inputs now (feed-through)
        if not self._allocate().feasible:
            self.infeasible_steps += 1
