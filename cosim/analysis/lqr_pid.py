"""LQR-PID design of the drive's speed loop (Yu & Hwang 2004; MODELS.md section 4).

Motor from armature voltage u_a (V) to shaft speed w (rad/s):
w/u_a = c / (s^2 + a s + b) with a = R/L + K_f/J, b = (R K_f + K_E K_T)/(L J),
c = K_T/(L J). With e = w0 - w and constant w0, z = [int e, e, e_d] obeys
z_d = A_bar z + B_bar u_a_d, A_bar = [[0,1,0],[0,0,1],[0,-b,-a]],
B_bar = [0,0,-c]^T (so z holds [int e, e, e_d] and its derivative [e, e_d, e_dd]).
Minimising int(z'Qz + R u_a_d^2) gives u_a_d = -K z, i.e. the PID
u_a = k_i int e + k_p e + k_d e_d with [k_i, k_p, k_d] = -K. Gain units:
k_i V/rad, k_p V.s/rad, k_d V.s^2/rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from cosim.errors import UserError


def motor_coefficients(p: dict, load_inertia: float = 0.0) -> tuple[float, float, float]:
    """(a [1/s], b [1/s^2], c [rad/(V s^3)]) of w/u_a = c/(s^2 + a s + b).

    ``load_inertia`` (kg.m2, at the motor shaft) is added to J_m.
    """
    R, KE, Kf, L, KT = p["R_a"], p["K_E"], p["K_f"], p["L_a"], p["K_T"]
    J = p["J_m"] + load_inertia
    return R / L + Kf / J, (R * Kf + KE * KT) / (L * J), KT / (L * J)


def augmented_system(a: float, b: float, c: float) -> tuple[np.ndarray, np.ndarray]:
    """(A_bar, B_bar) of the error dynamics z = [int e, e, e_d]."""
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -b, -a]])
    B = np.array([[0.0], [0.0], [-c]])
    return A, B


@dataclass
class LqrPid:
    """PID gains, closed-loop poles (1/s), Riccati solution and residual."""

    ki: float
    kp: float
    kd: float
    poles: np.ndarray
    K: np.ndarray
    P: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    abc: tuple[float, float, float]
    riccati_residual: float

    def as_json(self) -> dict:
        order = np.argsort(self.poles.real)[::-1]
        return {"ki": self.ki, "kp": self.kp, "kd": self.kd,
                "poles": [[float(self.poles[i].real), float(self.poles[i].imag)]
                          for i in order]}


def riccati_residual(A, B, Q, R, P) -> float:
    """||A'P + PA - P B R^-1 B' P + Q||_F / max(||Q||_F, ||A'P||_F) (dimensionless)."""
    Rinv = np.linalg.inv(np.atleast_2d(R))
    res = A.T @ P + P @ A - P @ B @ Rinv @ B.T @ P + Q
    scale = max(np.linalg.norm(Q), np.linalg.norm(A.T @ P), 1e-300)
    return float(np.linalg.norm(res) / scale)


def design(params: dict, q=(100.0, 5000.0, 0.0), r: float = 1.0,
           load_inertia: float = 0.0) -> LqrPid:
    """LQR-PID gains for motor ``params`` (see :mod:`cosim.analysis.motor_params`)."""
    q = np.asarray(q, float).ravel()
    if q.size != 3:
        raise UserError(f"Q needs 3 diagonal entries (int e, e, e_d), got {q.size}", "--q")
    if np.any(q < 0) or not np.all(np.isfinite(q)):
        raise UserError(f"Q entries must be finite and >= 0, got {', '.join(map(str, q))}",
                        "--q")
    if not q[0] > 0:    # else the integrator pole sits at 0, stable only by rounding
        raise UserError(f"the integral state needs a weight > 0 (first entry of Q), got {q[0]}",
                        "--q")
    if not r > 0 or not np.isfinite(r):
        raise UserError(f"R must be > 0, got {r}", "--r")
    a, b, c = motor_coefficients(params, load_inertia)
    A, B = augmented_system(a, b, c)
    Q = np.diag(q)
    Rm = np.array([[float(r)]])
    try:
        P = scipy.linalg.solve_continuous_are(A, B, Q, Rm)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise UserError(f"Riccati equation has no stabilizing solution ({exc}); "
                        "keep Q and R within a few decades of each other", "--q") from None
    K = np.linalg.solve(Rm, B.T @ P)  # 1x3
    ki, kp, kd = (-K).ravel()
    poles = np.linalg.eigvals(A - B @ K)
    if not np.all(poles.real < 0):
        raise UserError("Riccati equation has no stabilizing solution (closed-loop poles "
                        f"{', '.join(f'{p:.3g}' for p in poles)}); keep Q and R within a "
                        "few decades of each other", "--q")
    return LqrPid(ki=float(ki), kp=float(kp), kd=float(kd), poles=poles, K=K, P=P,
                  A=A, B=B, Q=Q, R=Rm, abc=(a, b, c),
                  riccati_residual=riccati_residual(A, B, Q, Rm, P))


def closed_loop_poles(params: dict, ki: float, kp: float, kd: float,
                      load_inertia: float = 0.0) -> np.ndarray:
    """Roots of s^3 + (a + c kd) s^2 + (b + c kp) s + c ki: the PID + motor loop (1/s)."""
    a, b, c = motor_coefficients(params, load_inertia)
    return np.roots([1.0, a + c * kd, b + c * kp, c * ki])


def closed_loop_step(params: dict, ki: float, kp: float, kd: float, t_end: float | None = None,
                     load_inertia: float = 0.0, n: int = 2000):
    """(t [s], w [per unit of w0], u_a [V per unit of w0]) for a unit step of w0.

    PID on e = w0 - w with the derivative on e (as in the LQR-PID design).
    """
    import scipy.signal
    a, b, c = motor_coefficients(params, load_inertia)
    den = [1.0, a + c * kd, b + c * kp, c * ki]
    if t_end is None:
        rates = np.abs(np.roots(den).real)
        t_end = 10.0 / max(float(np.median(rates)), 1e-6)
    t = np.linspace(0.0, t_end, n)
    _, w = scipy.signal.step(([c * kd, c * kp, c * ki], den), T=t)
    # u_a = ki int e + kp e + kd e_d for t > 0 (the derivative kick at t = 0 is left out)
    _, wd = scipy.signal.step((np.polymul([c * kd, c * kp, c * ki], [1.0, 0.0]), den), T=t)
    e = 1.0 - w
    ie = np.concatenate([[0.0], np.cumsum(0.5 * (e[1:] + e[:-1]) * np.diff(t))])
    u = ki * ie + kp * e - kd * wd
    return t, w, u


def plot_step(path: str, params: dict, res: LqrPid, load_inertia: float = 0.0) -> str:
    """Closed-loop unit step response of the LQR-PID speed loop (PNG)."""
    from cosim.analysis.plot import _pyplot, _save
    t, w, u = closed_loop_step(params, res.ki, res.kp, res.kd, load_inertia=load_inertia)
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    a1.plot(t, np.ones_like(t), "k--", lw=0.8, label="w0 (step)")
    a1.plot(t, w, label="w (model)")
    a1.set_ylabel("speed [per unit]")
    a1.legend()
    a1.grid(True, alpha=0.3)
    a2.plot(t, u)
    a2.set_ylabel("u_a [V per rad/s]\n(kick at t=0 not shown)")
    a2.set_xlabel("time [s]")
    a2.grid(True, alpha=0.3)
    fig.suptitle(f"LQR-PID: ki={res.ki:.4g}, kp={res.kp:.4g}, kd={res.kd:.4g}")
    fig.tight_layout()
    return _save(fig, path)
