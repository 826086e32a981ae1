"""Frequency response and sampling-rate analysis of a linear vessel
(M eta'' + D eta' + G eta = f), for every force input to every velocity output.

Channel j -> i is H_ij(s) = [s (M s^2 + D s + G)^-1]_ij (force [N or N m] to velocity
[m/s or rad/s]).  Reported per channel:

* ``dc_gain``: H_ij(0), the limit s -> 0.  Where G is singular (surge has no restoring)
  the limit is finite: N_r (N_l^T D N_r)^-1 N_l^T with N_r, N_l the right and left null
  spaces of G (free DOFs move at force / damping); elsewhere it is 0.
* ``bandwidth_rad_s``: the -3 dB bandwidth, the highest frequency where |H_ij| is still
  at least peak / sqrt(2), peak = max over omega of |H_ij| (for a low-pass channel
  without resonance that is the usual bandwidth relative to the DC gain; for the
  band-pass heave and pitch channels, whose DC gain is 0, the upper half-power point).
* ``peak_gain`` and ``peak_rad_s``.

``modes``: eigenvalues of A; complex pairs as omega_n = |lambda| [rad/s],
zeta = -Re(lambda) / |lambda|; real poles as ``kind`` 'real' (zeta 1), zero poles as
'rigid'.  ``sampling_hz``: ``safety_factor`` x the Nyquist rate (2 f_max) of the highest
frequency that must be resolved, f_max [Hz] = max(channel bandwidths / 2 pi,
oscillatory omega_n / 2 pi, the wave frequency 1 / T) - all at the analysed scale, in Hz
(the source study multiplied rad/s by 2 pi instead of dividing).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import null_space
from scipy.optimize import brentq, minimize_scalar

from ..errors import UserError
from ..scaling import DOF_3, Froude
from .barge import VesselMatrices

FORCE_NAMES = ("X", "Z", "M")
VELOCITY_NAMES = ("vx", "vz", "omega")


def load_spec(spec: str) -> VesselMatrices:
    """'barge_3dof' (MODELS.md section 3) or a YAML file: ``M`` (or ``M_rb`` and
    ``M_a``), ``D``, ``G`` (n x n, full scale), optional ``rotational`` (n booleans,
    default surge/heave/pitch), optional ``wave_period`` [s, full scale]."""
    if spec == "barge_3dof":
        return VesselMatrices.barge()
    doc = read_yaml(spec)
    if not isinstance(doc, dict):
        raise UserError("expected a mapping with M, D, G", spec)
    return _matrices(doc, spec)


def scenario_vessel(path: str, component: str | None) -> tuple[VesselMatrices, dict]:
    """The full-scale matrices and the parameters of a ``barge_3dof`` component of
    scenario ``path`` (``component`` names it; needed if there are several)."""
    doc = read_yaml(path)
    comps = doc.get("components") if isinstance(doc, dict) else None
    if not isinstance(comps, dict):
        raise UserError("expected a scenario with components:", path)
    barges = {k: v for k, v in comps.items()
              if isinstance(v, dict) and v.get("type") == "barge_3dof"}
    if component is None:
        if not barges:
            raise UserError("no barge_3dof component", path)
        if len(barges) > 1:
            raise UserError(f"{len(barges)} barge_3dof components ({', '.join(barges)}); "
                            "name one with --component", path)
        component = next(iter(barges))
    if component not in barges:
        raise UserError(f"no barge_3dof component '{component}' (have: "
                        f"{', '.join(barges) or 'none'})", path)
    params = barges[component].get("parameters") or {}
    return VesselMatrices.barge(), params


def read_yaml(spec: str):
    import yaml
    try:
        with open(spec, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
    except OSError as e:
        raise UserError(f"cannot read: {e.strerror}", spec) from None
    except yaml.YAMLError as e:
        raise UserError(f"not valid YAML: {e}", spec) from None
    return doc


def _matrices(doc: dict, spec: str) -> VesselMatrices:
    def matrix(key):
        if key not in doc:
            raise UserError(f"missing matrix '{key}'", spec)
        try:
            m = np.array(doc[key], dtype=float)
        except (TypeError, ValueError):
            raise UserError("expected a square matrix of numbers", f"{spec}: {key}") from None
        if m.ndim != 2 or m.shape[0] != m.shape[1] or not np.all(np.isfinite(m)):
            raise UserError("expected a square matrix of finite numbers", f"{spec}: {key}")
        return m
    mass = matrix("M") if "M" in doc else matrix("M_rb") + matrix("M_a")
    d, g = matrix("D"), matrix("G")
    n = mass.shape[0]
    rot = doc.get("rotational", list(DOF_3) if n == 3 else None)
    if not (isinstance(rot, list) and len(rot) == n and all(isinstance(r, bool) for r in rot)):
        raise UserError(f"expected a list of {n} booleans (which DOFs rotate)",
                        f"{spec}: rotational")
    if d.shape != (n, n) or g.shape != (n, n):
        raise UserError(f"M, D and G must all be {n}x{n}", spec)
    if abs(np.linalg.det(mass)) == 0:
        raise UserError("the mass matrix is singular", f"{spec}: M")
    wp = doc.get("wave_period")
    if wp is not None and not (isinstance(wp, (int, float)) and wp > 0):
        raise UserError(f"expected a period > 0 s, got {wp!r}", f"{spec}: wave_period")
    names = tuple(f"dof{i}" for i in range(n)) if n != 3 else ("x", "z", "theta")
    return VesselMatrices(mass, d, g, tuple(rot), wp, names)


def velocity_response(mats: VesselMatrices, omega: float) -> np.ndarray:
    """H(j omega), n x n: force input j -> velocity output i."""
    s = 1j * omega
    return s * np.linalg.inv(mats.M * s * s + mats.D * s + mats.G)


def dc_gain(mats: VesselMatrices) -> np.ndarray:
    """H(0) (see the module docstring)."""
    nr, nl = null_space(mats.G), null_space(mats.G.T)
    n = len(mats.G)
    if nr.shape[1] == 0:
        return np.zeros((n, n))
    return nr @ np.linalg.solve(nl.T @ mats.D @ nr, nl.T)


def modes(mats: VesselMatrices) -> list[dict]:
    a, _ = mats.state_space()
    lam = np.linalg.eigvals(a)
    scale = max(1.0, float(np.max(np.abs(lam))))
    out = []
    for v in lam:
        if v.imag < 0:
            continue                                   # one of each conjugate pair
        w = abs(v)
        if w < 1e-9 * scale:
            out.append({"omega_n_rad_s": 0.0, "zeta": None, "kind": "rigid"})
        elif abs(v.imag) < 1e-12 * scale:
            out.append({"omega_n_rad_s": w, "zeta": 1.0, "kind": "real"})
        else:
            out.append({"omega_n_rad_s": w, "zeta": -v.real / w, "kind": "oscillatory"})
    return sorted(out, key=lambda m: m["omega_n_rad_s"])


def _channel(mats, i, j, w_lo, w_hi, dc):
    grid = np.logspace(math.log10(w_lo), math.log10(w_hi), 3000)
    mag = np.array([abs(velocity_response(mats, w)[i, j]) for w in grid])
    k = int(np.argmax(mag))
    peak, w_peak = mag[k], grid[k]
    if 0 < k < len(grid) - 1:
        r = minimize_scalar(lambda lw: -abs(velocity_response(mats, 10 ** lw)[i, j]),
                            bounds=(math.log10(grid[k - 1]), math.log10(grid[k + 1])),
                            method="bounded", options={"xatol": 1e-10})
        if -r.fun > peak:
            peak, w_peak = -r.fun, 10 ** r.x
    if abs(dc) >= peak:                                # low-pass: the peak is at DC
        peak, w_peak = abs(dc), 0.0
    if peak == 0:
        return 0.0, 0.0, None
    half = peak / math.sqrt(2)
    above = np.nonzero(mag >= half)[0]
    last = int(above[-1])
    if last == len(grid) - 1:
        return peak, w_peak, math.inf
    f = lambda w: abs(velocity_response(mats, w)[i, j]) - half  # noqa: E731
    return peak, w_peak, brentq(f, grid[last], grid[last + 1], xtol=1e-12, rtol=1e-12)


def analyze(spec_full: VesselMatrices, froude: Froude, safety_factor: float = 10.0,
            wave_period_full: float | None = None) -> dict:
    """The analysis of the module docstring at scale 1:froude.scale (1 = full)."""
    mats = spec_full if froude.scale == 1.0 else spec_full.to_model(froude)
    wp = wave_period_full if wave_period_full is not None else spec_full.wave_period
    wave_period = None if wp is None else wp / froude.time
    md = modes(mats)
    ws = [m["omega_n_rad_s"] for m in md if m["omega_n_rad_s"] > 0]
    w_lo, w_hi = min(ws) * 1e-4, max(ws) * 1e4
    dc = dc_gain(mats)
    n = len(mats.M)
    fin = list(FORCE_NAMES) if n == 3 else [f"f{j}" for j in range(n)]
    fout = list(VELOCITY_NAMES) if n == 3 else [f"v{j}" for j in range(n)]
    channels = []
    for j in range(n):
        for i in range(n):
            peak, w_peak, bw = _channel(mats, i, j, w_lo, w_hi, dc[i, j])
            channels.append({"input": fin[j], "output": fout[i], "dc_gain": float(dc[i, j]),
                             "peak_gain": peak, "peak_rad_s": w_peak,
                             "bandwidth_rad_s": bw})
    main = [c for c in channels if c["input"] == fin[fout.index(c["output"])]] \
        if n == 3 else [c for c in channels if fin.index(c["input"]) == fout.index(c["output"])]
    resolve = [{"what": f"bandwidth {c['input']} -> {c['output']}",
                "hz": c["bandwidth_rad_s"] / (2 * math.pi)} for c in main
               if c["bandwidth_rad_s"] is not None and math.isfinite(c["bandwidth_rad_s"])]
    resolve += [{"what": f"natural frequency {m['omega_n_rad_s']:.4g} rad/s",
                 "hz": m["omega_n_rad_s"] / (2 * math.pi)} for m in md
                if m["kind"] == "oscillatory"]
    if wave_period is not None:
        resolve.append({"what": f"wave period {wave_period:.4g} s", "hz": 1.0 / wave_period})
    top = max(resolve, key=lambda r: r["hz"])
    sampling = safety_factor * 2.0 * top["hz"]
    reasoning = (f"highest frequency to resolve: {top['what']} = {top['hz']:.4g} Hz "
                 f"(rad/s divided by 2 pi); Nyquist rate {2 * top['hz']:.4g} Hz times "
                 f"safety factor {safety_factor:g} = {sampling:.4g} Hz")
    return {"scale": froude.scale, "rho_ratio": froude.rho_ratio, "channels": channels,
            "modes": md, "resolve": resolve, "safety_factor": safety_factor,
            "nyquist_hz": 2.0 * top["hz"], "sampling_hz": sampling, "reasoning": reasoning}


def bode_figure(spec_full: VesselMatrices, froude: Froude, path: str) -> str:
    """Bode magnitude and phase of the direct channels (X->vx, Z->vz, M->omega)."""
    from cosim.analysis.plot import _pyplot, _save
    mats = spec_full if froude.scale == 1.0 else spec_full.to_model(froude)
    ws = [m["omega_n_rad_s"] for m in modes(mats) if m["omega_n_rad_s"] > 0]
    grid = np.logspace(math.log10(min(ws) / 100), math.log10(max(ws) * 100), 800)
    h = np.array([velocity_response(mats, w) for w in grid])
    plt = _pyplot()
    fig, (am, ap) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    n = len(mats.M)
    for i in range(n):
        label = (f"{FORCE_NAMES[i]} -> {VELOCITY_NAMES[i]}" if n == 3 else f"f{i} -> v{i}")
        am.loglog(grid, np.abs(h[:, i, i]), label=label)
        ap.semilogx(grid, np.degrees(np.angle(h[:, i, i])))
    am.set_ylabel("|H| [(m/s)/N, (rad/s)/(N m)]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("omega [rad/s]")
    am.legend()
    am.set_title(f"vessel force -> velocity, scale 1:{froude.scale:g}")
    return _save(fig, path)
