"""Actuator qualification: frequency response of measured versus reference force.

For a multisine reference (:mod:`cosim.delay.multisine`: whole harmonics of a period)
:func:`frequency_response` fits, at each excited frequency f_k, a sine and a cosine
(least squares, with an offset) to the reference r and to the measurement m over a
whole number of periods, and gives

    H_k = M_k / R_k        (complex; amplitude ratio |H_k|, phase angle(H_k) in degrees,
                            negative = the measurement lags),

the magnitude-squared coherence at f_k (Welch, one period per segment, Hann window;
1 for a noise-free linear plant), the delay by cross-correlation
(:func:`cosim.delay.estimator.xcorr_delay`, the online estimator's method, with the
known disturbance frequencies projected out) and a fit
of a first-order lag plus delay, K e^{-j w tau} / (1 + j w T), to the H_k
(:func:`fit_lag_delay`).  :func:`bode_figure` draws amplitude and phase.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import UserError


def harmonic_fit(t: np.ndarray, y: np.ndarray, freqs: np.ndarray) -> np.ndarray:
    """Complex amplitudes Y_k with y ~ c + sum_k Im(Y_k e^{j w_k t}) (least squares)."""
    w = 2 * math.pi * np.asarray(freqs)
    cols = [np.ones_like(t)]
    for wk in w:
        cols += [np.sin(wk * t), np.cos(wk * t)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)
    return coef[1::2] + 1j * coef[2::2]   # a sin + b cos = Im((a + j b) e^{j w t})


def lag_delay(freqs, K: float, T: float, tau: float) -> np.ndarray:
    """K e^{-j w tau} / (1 + j w T) at ``freqs`` [Hz]."""
    w = 2 * math.pi * np.asarray(freqs, float)
    return K * np.exp(-1j * w * tau) / (1 + 1j * w * T)


def fit_lag_delay(freqs, H) -> dict:
    """Least-squares K, T [s], tau [s] of a first-order lag plus delay through H."""
    from scipy.optimize import least_squares
    freqs, H = np.asarray(freqs, float), np.asarray(H, complex)

    def resid(p):
        d = (lag_delay(freqs, *p) - H) / np.maximum(np.abs(H), 1e-12)
        return np.concatenate([d.real, d.imag])

    w = 2 * math.pi * freqs
    phase = np.unwrap(np.angle(H))
    tau0 = max(0.0, -float(np.polyfit(w, phase, 1)[0]) / 2)
    best = None
    for T0 in (1e-3, 1e-2, 1e-1, 1.0):
        r = least_squares(resid, [float(np.abs(H[0])), T0, tau0],
                          bounds=([0, 0, 0], [np.inf, np.inf, np.inf]))
        if best is None or r.cost < best.cost:
            best = r
    K, T, tau = best.x
    return {"K": float(K), "T": float(T), "tau": float(tau),
            "rms_rel_error": float(math.sqrt(2 * best.cost / len(freqs)))}


def frequency_response(time, ref, meas, freqs, period: float, settle: float = 0.0,
                       disturbance_hz=()) -> dict:
    """Amplitude ratio, phase [deg], coherence per frequency, delay and a lag-delay fit.

    Uses the whole periods of ``period`` [s] after ``settle`` [s] (at least one).
    ``disturbance_hz``: frequencies of a known disturbance (the heave motion), fitted
    along with the excited ones so that they do not leak into them; reported as
    ``disturbance``: the measurement's amplitude there (its unit), the disturbance
    left after rejection.
    """
    t, r, m = (np.asarray(a, float) for a in (time, ref, meas))
    if not (len(t) == len(r) == len(m)) or len(t) < 4:
        raise UserError("time, reference and measurement need the same length (>= 4)")
    dt = float(np.median(np.diff(t)))
    n_per = int(round(period / dt))
    start = int(np.searchsorted(t, t[0] + settle - dt / 2))
    n_periods = (len(t) - start) // n_per
    if n_periods < 1:
        raise UserError(f"need at least one whole period ({period} s) after {settle} s of "
                        f"settling; the run has {t[-1] - t[0]:.6g} s")
    sl = slice(len(t) - n_periods * n_per, len(t))
    ts, rs, ms = t[sl], r[sl], m[sl]
    freqs = np.asarray(freqs, float)
    dist = np.asarray(disturbance_hz, float)
    if np.any(np.abs(dist[:, None] - freqs[None, :]) < 0.5 / (n_periods * period)):
        raise UserError(f"a disturbance frequency {dist.tolist()} Hz is within half a bin "
                        f"of an excited one; move the multisine or the motion")
    both = np.concatenate([freqs, dist])
    R, M = harmonic_fit(ts, rs, both), harmonic_fit(ts, ms, both)
    D = M[len(freqs):]
    R, M = R[:len(freqs)], M[:len(freqs)]
    H = M / R
    coh = np.full(len(freqs), np.nan)
    if n_periods >= 2:
        from scipy.signal import coherence
        f_w, c_w = coherence(rs, ms, fs=1.0 / dt, window="hann", nperseg=n_per)
        coh = np.interp(freqs, f_w, c_w)
    from ..delay.estimator import xcorr_delay
    max_lag = min(n_per // 4, len(ms) // 4)
    wd = 2 * math.pi * dist[None, :] * ts[max_lag:, None]      # the disturbance out
    lag, rho = xcorr_delay(rs, ms[max_lag:], max_lag,
                           np.hstack([np.sin(wd), np.cos(wd)]) if len(dist) else None)
    fit = fit_lag_delay(freqs, H)
    return {"freqs_hz": freqs.tolist(), "amplitude_ratio": np.abs(H).tolist(),
            "phase_deg": np.degrees(np.unwrap(np.angle(H))).tolist(),
            "coherence": coh.tolist(), "delay_xcorr_s": lag * dt, "xcorr_rho": rho,
            "lag_delay_fit": fit, "periods_used": n_periods, "step_s": dt,
            "disturbance": [{"freq_hz": float(f), "meas_amplitude": float(abs(d))}
                            for f, d in zip(dist, D)]}


def bode_figure(path: str, response: dict, title: str = "",
                model: dict | None = None) -> str:
    """Amplitude ratio and phase versus frequency (log axis), optionally a model curve."""
    from .plot import _pyplot, _save
    plt = _pyplot()
    f = np.asarray(response["freqs_hz"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.semilogx(f, response["amplitude_ratio"], "o", label="measured / reference")
    a2.semilogx(f, response["phase_deg"], "o")
    if model:
        ff = np.geomspace(f.min(), f.max(), 200)
        Hm = lag_delay(ff, model["K"], model["T"], model["tau"])
        lab = f"lag {model['T'] * 1e3:.1f} ms + delay {model['tau'] * 1e3:.1f} ms"
        a1.semilogx(ff, np.abs(Hm), "-", label=lab)
        a2.semilogx(ff, np.degrees(np.unwrap(np.angle(Hm))), "-")
    a1.set_ylabel("amplitude ratio [-]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    a1.legend()
    for a in (a1, a2):
        a.grid(True, which="both", lw=0.3)
    if title:
        a1.set_title(title)
    return _save(fig, path)


def benchmark(path, ref: str = "ref.y", meas: str = "ring.f_meas", out_dir=None,
              settle: float = 2.0, plot: bool = True, disturbance_hz=()) -> dict:
    """Run the scenario at ``path`` and analyse ``meas`` against ``ref`` (``comp.var``).

    The component of ``ref`` must be a ``multisine``; its frequencies and period are the
    analysis's.  Writes ``actuator.json`` (and ``actuator.png``, a Bode figure) into the
    run's output directory and returns the result (with the run's ``exit_code``); a run
    that stopped early (exit 3, 4, 5, 130) is not analysed: the result then only has
    ``exit_code``, ``status``, ``error`` and ``output``.
    """
    import json
    from pathlib import Path

    from .. import registry
    from ..observers import read_recording
    from ..scenario import run_scenario
    from ..scenario.loader import load
    from ..scenario.runner import default_output
    from .data import jsonable
    sc, src = load(path)
    comp = ref.split(".", 1)[0]
    spec = sc.components.get(comp)
    if spec is None or spec.type != "multisine":
        raise UserError(f"the reference '{ref}' must be the output of a multisine component "
                        f"(its frequencies are the benchmark's); "
                        f"'{comp}' is {'missing' if spec is None else spec.type}", "--ref")
    try:
        source = registry.create("multisine", comp, spec.parameters)
    except (ValueError, KeyError) as e:
        raise UserError(str(e), src.where("components", comp, "parameters")) from None
    out = Path(out_dir) if out_dir else default_output(path, sc.name)
    summary = run_scenario(path, out, plot=False)
    if summary["exit_code"] not in (0, 1):      # stopped early: nothing to analyse
        return {"scenario": summary.get("scenario"), "exit_code": summary["exit_code"],
                "status": summary.get("status"), "error": summary.get("error"),
                "output": str(out)}
    frame = read_recording(out)
    for name, opt in ((ref, "--ref"), (meas, "--meas")):
        if name not in frame.columns:
            raise UserError(f"'{name}' is not in the recording (columns: "
                            f"{', '.join(c for c in frame.columns if c != 'time')})", opt)
    resp = frequency_response(frame["time"].to_numpy(), frame[ref].to_numpy(),
                              frame[meas].to_numpy(), source._f, source.period, settle,
                              disturbance_hz)
    resp = {"scenario": summary.get("scenario"), "ref": ref, "meas": meas,
            "exit_code": summary["exit_code"], **resp,
            "max_phase_lag_deg": float(-min(resp["phase_deg"]))}
    (out / "actuator.json").write_text(json.dumps(jsonable(resp), indent=2))
    if plot:
        resp["figure"] = bode_figure(str(out / "actuator.png"), resp,
                                     f"{resp['scenario']}: {meas} / {ref}",
                                     resp["lag_delay_fit"])
    return resp
