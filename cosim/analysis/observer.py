"""Gains K1..K4 of the force observer (``force_observer``, MODELS.md section 5).

Linear model of the observer's copy (stiff line; states [xi, theta, w, i] of the
drive integrator [rad], modelled-shaft angle [rad], speed [rad/s] and armature
current [A]; the target filter state is input-side and needs no injection)::

    xi_d    = w0s - w
    theta_d = w
    J w_d   = -K_f w + K_T i - alpha (T0 + kT theta)     J = J_m + alpha m beta
    L_a i_d = -R_a i - K_E w + kp (w0s - w) + ki xi
    f_hat   = T0 + kT theta                               measured output [N]

with beta = r n_s / N (line metres per shaft radian), alpha = beta / eta (drum
torque per newton), kT = k1 beta (N per shaft radian). The observer adds
K (f_meas - f_hat) to the state derivatives, so its error obeys
e_d = (A - K C) e; gains in the component's units: K1, K2 rad/(N.s),
K3 rad/(N.s2), K4 A/(N.s).

Designs: :func:`place` (scipy.signal.place_poles on the dual) and
:func:`kalman` (steady-state Kalman filter: continuous Riccati equation from the
process-noise intensities W on the four states and the force-noise intensity V).
Parameter sets come from :mod:`cosim.models.drive` (the same ones the rig
components use) with the rig defaults of :mod:`cosim.models.vessel`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.signal

from cosim.analysis.data import read_mapping_file
from cosim.errors import UserError

STATES = ("xi", "theta", "w", "i")
CASE_MASS = {"1": 0.0, "2": 0.64}  # kg (MODELS.md section 5)
RIG_KEYS = ("k1", "r", "m", "drive_kp", "drive_ki", "gear_ratio", "gear_efficiency",
            "shaft_ratio")


def _parameter_sets() -> dict:
    try:
        from cosim.models.drive import PARAMETER_SETS, TARGET_DEFAULTS
        sets = {k: {**TARGET_DEFAULTS, **v} for k, v in PARAMETER_SETS.items()}
    except ImportError:  # rig models not installed: the MODELS.md values
        from cosim.analysis.motor_params import DATASHEET, IDENTIFIED
        sets = {"datasheet": {**DATASHEET, "gear_ratio": 43.0, "gear_efficiency": 0.7,
                              "shaft_ratio": 1.0, "drive_kp": 70.6907, "drive_ki": 10.0,
                              "r": 0.04},
                "identified": {**IDENTIFIED, "gear_ratio": 43.0, "gear_efficiency": 1.0,
                               "shaft_ratio": 43.0, "drive_kp": 70.5646, "drive_ki": 10.0,
                               "r": 0.04}}
    return sets


def _rig_defaults() -> dict:
    try:
        from cosim.models.vessel import HeaveVessel
        md = HeaveVessel.model_description()
        return {"k1": float(md.variable("k1").start)}
    except (ImportError, KeyError):
        return {"k1": 50.0}


@dataclass
class RigModel:
    """Linear observer-copy model: A (4x4), B (4x1, input w0s rad/s), C (1x4), parameters."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    params: dict
    states: tuple = STATES

    @property
    def kT(self) -> float:
        return float(self.C[0, 1])


_OPTION = {"r": "--radius", "k1": "--k1", "drive_kp": "--drive-kp", "drive_ki": "--drive-ki"}


def _number(value, key: str, where: str) -> float:
    """``value`` as a float, or a UserError naming ``key`` at ``where``."""
    try:
        if isinstance(value, bool):
            raise TypeError
        return float(value)
    except (TypeError, ValueError):
        raise UserError(f"'{key}' must be a number, got {value!r}", where) from None


def rig_model(case: str = "1", motor: str = "identified", params_file: str | None = None,
              **overrides) -> RigModel:
    """The observer's linear model for ``case`` ('1': no mass, '2': 0.64 kg) and ``motor``.

    ``motor``: ``datasheet``, ``identified`` or a JSON/YAML file of motor
    parameters; ``params_file`` and keyword ``overrides`` (None ignored) set any of
    R_a, K_E, K_f, L_a, K_T, J_m, k1, r, m, drive_kp, drive_ki, gear_ratio,
    gear_efficiency, shaft_ratio.
    """
    sets = _parameter_sets()
    if case not in CASE_MASS:
        raise UserError(f"case must be 1 or 2, got {case!r}", "--case")
    if motor in sets:
        p = dict(sets[motor])
    else:
        from cosim.analysis.motor_params import load_motor
        p = {**sets["identified"], **load_motor(motor)}
        extra = read_mapping_file(motor)
        p.update({k: _number(v, k, motor) for k, v in extra.items() if k in RIG_KEYS})
    p.setdefault("r", 0.04)
    p.update(_rig_defaults())
    p["m"] = CASE_MASS[case]
    if params_file:
        extra = read_mapping_file(params_file)
        known = set(RIG_KEYS) | {"R_a", "K_E", "K_f", "L_a", "K_T", "J_m"}
        bad = [k for k in extra if k not in known]
        if bad:
            raise UserError(f"unknown parameter(s) {', '.join(bad)}; known: "
                            f"{', '.join(sorted(known))}", params_file)
        p.update({k: _number(v, k, params_file) for k, v in extra.items()})
    p.update({k: float(v) for k, v in overrides.items() if v is not None})

    def source(k):  # where a value came from: option, parameter file or motor file
        if overrides.get(k) is not None:
            return _OPTION.get(k, f"--{k}")
        return params_file or (motor if motor not in sets else f"motor set '{motor}'")

    for k in ("R_a", "L_a", "K_T", "J_m", "k1", "r", "gear_ratio", "gear_efficiency",
              "shaft_ratio"):
        if not p[k] > 0 or not np.isfinite(p[k]):
            raise UserError(f"{k} must be > 0, got {p[k]}", source(k))
    for k in ("K_E", "K_f", "drive_kp", "drive_ki"):
        if not p[k] >= 0 or not np.isfinite(p[k]):
            raise UserError(f"{k} must be >= 0, got {p[k]}", source(k))
    beta = p["r"] * p["shaft_ratio"] / p["gear_ratio"]
    alpha = beta / p["gear_efficiency"]
    kT = p["k1"] * beta
    J = p["J_m"] + alpha * p["m"] * beta
    R, KE, Kf, L, KT = p["R_a"], p["K_E"], p["K_f"], p["L_a"], p["K_T"]
    kp, ki = p["drive_kp"], p["drive_ki"]
    A = np.array([[0.0, 0.0, -1.0, 0.0],
                  [0.0, 0.0, 1.0, 0.0],
                  [0.0, -alpha * kT / J, -Kf / J, KT / J],
                  [ki / L, 0.0, -(kp + KE) / L, -R / L]])
    B = np.array([[1.0], [0.0], [0.0], [kp / L]])
    C = np.array([[0.0, kT, 0.0, 0.0]])
    p.update(beta=beta, alpha=alpha, kT=kT, J=J)
    return RigModel(A=A, B=B, C=C, params=p)


@dataclass
class ObserverDesign:
    """Gains K1..K4, observer poles (1/s), plant poles, method, and design data."""

    gains: np.ndarray
    poles: np.ndarray
    plant_poles: np.ndarray
    method: str
    P: np.ndarray | None = field(default=None, repr=False)
    riccati_residual: float | None = None

    def as_json(self) -> dict:
        def pairs(z):
            z = np.sort_complex(z)
            return [[float(v.real), float(v.imag)] for v in z]
        out = {f"K{j + 1}": float(g) for j, g in enumerate(self.gains)}
        out.update(method=self.method, poles=pairs(self.poles),
                   plant_poles=pairs(self.plant_poles))
        if self.riccati_residual is not None:
            out["riccati_residual"] = self.riccati_residual
        return out


def default_poles(model: RigModel, omega: float = 60.0, move: str = "integrator"
                  ) -> np.ndarray:
    """Observer poles (1/s) from the plant's: ``move='integrator'`` moves the pole
    nearest 0 (the line-angle integrator: with no injection a force-estimate error
    never decays) to -omega and keeps the rest, which gives the one-gain design
    K = [0, omega/kT, 0, 0] of ``force_observer``'s default; ``move='slow'`` moves every
    pole with |Re| < omega to -omega (1 + 0.05 k), k = 0, 1, ... (this also moves the
    drive's slow PI-zero mode and needs a large K1). Fast poles (the drive loop) stay:
    moving them would only take large gains.
    """
    plant = sorted(np.linalg.eigvals(model.A), key=lambda z: (abs(z), z.imag))
    if move not in ("integrator", "slow"):
        raise UserError(f"move must be integrator or slow, got {move!r}", "--move")
    out = []
    k = 0
    for j, p in enumerate(plant):
        if (move == "integrator" and j == 0) or (move == "slow" and abs(p.real) < omega):
            out.append(complex(-omega * (1.0 + 0.05 * k), p.imag))
            k += 1
        else:
            out.append(p)
    return np.array(out)


def place(model: RigModel, poles=None, omega: float = 60.0, move: str = "integrator"
          ) -> ObserverDesign:
    """Observer gains placing eig(A - K C) at ``poles`` (1/s; default :func:`default_poles`)."""
    A, C = model.A, model.C
    if poles is None:
        poles = default_poles(model, omega, move)
    poles = np.asarray(poles, complex)
    if poles.size != 4:
        raise UserError(f"need 4 observer poles, got {poles.size}", "--poles")
    if np.any(poles.real >= 0):
        raise UserError("observer poles must have negative real parts", "--poles")
    for p in poles[np.abs(poles.imag) > 0]:
        if not np.any(np.isclose(poles, np.conj(p))):
            raise UserError(f"complex pole {p} needs its conjugate", "--poles")
    # single output: a pole can be placed only once
    if len(np.unique(np.round(poles, 9))) < 4:
        raise UserError("with one measured output the observer poles must be distinct",
                        "--poles")
    try:
        res = scipy.signal.place_poles(A.T, C.T, poles)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise UserError(f"pole placement failed: {exc}", "--poles") from None
    K = res.gain_matrix.T  # 4x1
    return ObserverDesign(gains=K[:, 0], poles=np.linalg.eigvals(A - K @ C),
                          plant_poles=np.linalg.eigvals(A), method="poles")


def kalman(model: RigModel, process_noise, measurement_noise: float) -> ObserverDesign:
    """Steady-state Kalman gains: K = P C' / V with A P + P A' - P C' C P / V + W = 0.

    ``process_noise``: intensities on [xi, theta, w, i] (their units^2 per s),
    ``measurement_noise``: force-noise intensity V (N^2 s; white noise of std s
    sampled every h has V = s^2 h).
    """
    W = np.asarray(process_noise, float).ravel()
    if W.size != 4 or np.any(W < 0):
        raise UserError("process noise needs 4 intensities >= 0 (xi, theta, w, i)",
                        "--process-noise")
    V = float(measurement_noise)
    if not V > 0:
        raise UserError(f"measurement noise must be > 0, got {V}", "--measurement-noise")
    A, C = model.A, model.C
    Wm, Vm = np.diag(W), np.array([[V]])
    try:
        P = scipy.linalg.solve_continuous_are(A.T, C.T, Wm, Vm)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise UserError(f"no steady-state Kalman filter ({exc})", "--process-noise") from None
    K = P @ C.T / V
    poles = np.linalg.eigvals(A - K @ C)
    if not np.all(poles.real < 0):
        raise UserError("the Kalman filter is not stable for these noise levels (give "
                        "process noise on theta)", "--process-noise")
    R = A @ P + P @ A.T - P @ C.T @ C @ P / V + Wm
    scale = max(np.linalg.norm(Wm), np.linalg.norm(A @ P), 1e-300)
    return ObserverDesign(gains=K[:, 0], poles=poles, plant_poles=np.linalg.eigvals(A),
                          method="kalman", P=P, riccati_residual=float(np.linalg.norm(R) / scale))


def simulate_estimate(model: RigModel, design: ObserverDesign, t_end: float = 0.5,
                      dt: float = 1e-3, noise: float = 0.05, f_error: float = 1.0, seed: int = 0):
    """(t, f_true, f_meas, f_hat) [N, relative to T0]: plant and observer from different
    initial forces (``f_error`` N apart), a target-speed step at t_end/3 (the force
    then ramps by about ``f_error``), white force
    noise of std ``noise`` N. Exact discretization (ZOH) of the linear model."""
    A, B, C = model.A, model.B, model.C
    K = design.gains[:, None]
    n = int(round(t_end / dt))
    rng = np.random.default_rng(seed)
    Ad, Bd = _zoh(A, B, dt)
    Ao, Bo = _zoh(A - K @ C, np.hstack([B, K]), dt)
    x = np.zeros(4)
    xh = np.zeros(4)
    x[1] = f_error / model.kT
    # target-speed step sized for a force ramp of about f_error over the rest of the run
    w0 = np.where(np.arange(n) * dt >= t_end / 3, f_error / (model.kT * 2 * t_end / 3), 0.0)
    out = np.empty((n, 3))
    for k in range(n):
        f = float((C @ x)[0])
        fm = f + rng.normal(0.0, noise)
        out[k] = [f, fm, float((C @ xh)[0])]
        x = Ad @ x + Bd[:, 0] * w0[k]
        xh = Ao @ xh + Bo @ np.array([w0[k], fm])
    return np.arange(n) * dt, out[:, 0], out[:, 1], out[:, 2]


def _zoh(A, B, dt):
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * dt, B * dt
    E = scipy.linalg.expm(M)
    return E[:n, :n], E[:n, n:]


def plot_estimate(path: str, model: RigModel, design: ObserverDesign) -> str:
    """Figure: simulated true, measured and estimated force with these gains."""
    from cosim.analysis.plot import measured_vs_model
    t, f, fm, fh = simulate_estimate(model, design)
    return measured_vs_model(path, t, [
        {"ylabel": "force - T0 [N]", "measured": fm, "model": fh, "label": "observer f_hat"},
        {"ylabel": "estimate error [N]", "measured": fm - f, "model": fh - f,
         "label": "f_hat - f (measured: noise)"}],
        title=f"force observer ({design.method}): K = "
              + ", ".join(f"{g:.3g}" for g in design.gains))


def write_gains(path: str, design: ObserverDesign) -> None:
    """JSON file with K1..K4 (for the scenario's force_observer parameters)."""
    from cosim.analysis.data import jsonable
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(jsonable(design.as_json()), fh, indent=2)
