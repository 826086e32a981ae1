"""``tune controller SCENARIO``: optimize the force controller's gains on a scenario.

The scenario is run (shortened with ``stop`` if asked) with trial gains of its
controller component (a ``force_controller``, or any component with ``kp``,
``ki``, ``kd`` parameters); the tracking of ``signal`` (the measured or true
force, N) against ``reference`` (N) is scored in the windows of the scenario's
``expect:`` entries for that signal pair (or ``window``):

* ``itae``: sum over windows of int (t - t0) |r - y| dt  [N.s^2];
* ``settling``: worst settling time over the reference steps in the windows of
  the settling-time expectations, each with its band [s] (plus a small ITAE
  term so that plateaus of equal settling time still have a slope).

Constraints: the worst overshoot in those step windows (percent of the step,
:func:`cosim.metrics.overshoot`) must stay below ``overshoot_max`` (a feasible run always scores better than an
infeasible one, which is ranked by its excess); the
controller's output limit ``u_max`` is never changed (the trial runs saturate
as the rig would, with the controller's anti-windup) and the fraction of time
at the limit is reported; failed or diverging runs score infinity.

Optimizer (``budget`` scenario runs in all): a scan of kp by 1/16 ... 64 (other
gains kept), a structure scan (ki = 0, kd = 0: kept off if better), then
Nelder-Mead on log-gains from the best of those,
or differential evolution (``de``) within a factor 10 of it. The
before/after metrics are computed on full-length runs (the scenario's stop).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim.errors import UserError

GAINS = ("kp", "ki", "kd")
BIG = 1e6


@dataclass
class Setup:
    """What is tuned and how it is scored."""

    path: str
    controller: str
    gains: list[str]
    start: dict
    signal: str
    reference: str
    windows: list[tuple[float, float]]
    u_signal: str
    u_max: float
    stop: float | None
    full_windows: list[tuple[float, float]] = field(default_factory=list)
    step_windows: list[tuple[float, float, float]] = field(default_factory=list)
    full_step_windows: list[tuple[float, float, float]] = field(default_factory=list)


@dataclass
class TuneResult:
    """Tuned gains and before/after metrics (units: kp V/N, ki V/(N s), kd V s/N;
    other tuned controller parameters in their own units, e.g. tu_filter s)."""

    setup: Setup
    objective: str
    overshoot_max: float
    gains_before: dict
    gains_after: dict
    metrics_before: dict
    metrics_after: dict
    runs: int
    wall_time: float
    history: list = field(default_factory=list, repr=False)
    frames: tuple = field(default=(None, None), repr=False)

    def as_json(self) -> dict:
        return {"scenario": self.setup.path, "controller": self.setup.controller,
                "objective": self.objective, "overshoot_max_percent": self.overshoot_max,
                "signal": self.setup.signal, "reference": self.setup.reference,
                "windows": [list(w) for w in self.setup.windows],
                "step_windows": [list(w) for w in self.setup.step_windows],
                "gains_before": self.gains_before, "gains_after": self.gains_after,
                "metrics_before": self.metrics_before, "metrics_after": self.metrics_after,
                "improved": _better(self.metrics_after, self.metrics_before, self.objective),
                "runs": self.runs, "wall_time_s": self.wall_time}


def _better(after: dict, before: dict, objective: str) -> bool:
    key = "itae" if objective == "itae" else "settling_time"
    return bool(after.get(key, math.inf) < before.get(key, math.inf))


# scenario handling ------------------------------------------------------------
def _load(path: str):
    from cosim.scenario import load
    return load(path)


def _find_controller(sc, src, name: str | None) -> str:
    if name:
        if name not in sc.components:
            raise UserError(f"no component '{name}'; components: {', '.join(sc.components)}",
                            src.where("components"))
        return name
    from cosim import registry
    hits = []
    for n, spec in sc.components.items():
        if spec.type == "force_controller":
            hits.append(n)
        elif spec.type:
            try:
                md = registry.lookup(spec.type).model_description()
            except KeyError:
                continue
            if all(g in md.by_name for g in ("kp", "ki")):
                hits.append(n)
    if len(hits) != 1:
        what = "no controller component (kp, ki parameters)" if not hits else \
            f"several controllers ({', '.join(hits)})"
        raise UserError(f"{what}; choose one with --controller", src.where("components"))
    return hits[0]


def _controller_start(sc, name: str, extra=()) -> tuple[dict, float]:
    """Start values of kp, ki, kd (and the ``extra`` parameter names) and u_max."""
    from cosim import registry
    spec = sc.components[name]
    md = registry.lookup(spec.type).model_description() if spec.type else None
    vals = {}
    for g in list(GAINS) + [x for x in extra if x not in GAINS]:
        if g in spec.parameters:
            vals[g] = float(spec.parameters[g])
        elif md is not None and g in md.by_name:
            vals[g] = float(md.variable(g).start)
    u_max = float(spec.parameters.get("u_max", md.variable("u_max").start
                                      if md is not None and "u_max" in md.by_name else math.inf))
    return vals, u_max


def _signals(sc, src, signal, reference, window):
    """(signal, reference, tracking windows, step windows with their band)."""
    exp = [e for e in sc.expect if isinstance(e.reference, str)]
    if signal is None or reference is None:
        if not exp:
            raise UserError("the scenario has no expect: entry with a reference signal; "
                            "give --signal and --reference", src.where("expect"))
        first = next((e for e in exp if e.metric == "settling_time"), exp[0])
        signal = signal or first.signal
        reference = reference or first.reference
    if window:
        w = (float(window[0]), float(window[1]))
        return signal, reference, [w], [(*w, 0.02)]
    mine = [e for e in exp if e.signal == signal and e.reference == reference]
    windows = sorted({tuple(map(float, e.window)) if e.window else (sc.start, sc.stop)
                      for e in mine}) or [(float(sc.start), float(sc.stop))]
    steps = sorted({(*(map(float, e.window or (sc.start, sc.stop))), float(e.band))
                    for e in mine if e.metric in ("settling_time", "overshoot", "rise_time")})
    if not steps:  # no step expectations: steps are looked for in every window
        steps = [(a, b, 0.02) for a, b in windows]
    return signal, reference, windows, steps


def prepare(path: str, controller=None, signal=None, reference=None, window=None,
            stop=None, gains=None, start=None) -> Setup:
    """Inspect the scenario: controller, start gains, scored signals and windows.

    ``start``: gains to start from instead of the scenario's (they are then the
    'before' of the comparison).
    """
    sc, src = _load(path)
    ctrl = _find_controller(sc, src, controller)
    start_given = dict(start or {})
    start, u_max = _controller_start(sc, ctrl, list(gains or ()) + list(start_given))
    unknown = [k for k in start_given if k not in start]
    if unknown:
        raise UserError(f"controller '{ctrl}' has no parameter(s) {', '.join(unknown)}",
                        "--start")
    start.update({k: float(v) for k, v in start_given.items()})
    signal, reference, windows, steps = _signals(sc, src, signal, reference, window)
    if gains is None:  # kp, and ki/kd where the scenario uses them (0 is a design choice)
        gains = [g for g in GAINS if g in start and (g == "kp" or start[g] > 0)]
    missing = [g for g in gains if g not in start]
    if missing:
        raise UserError(f"controller '{ctrl}' has no parameter(s) {', '.join(missing)}",
                        src.where("components", ctrl))
    full_windows, full_steps = list(windows), list(steps)
    if stop is not None:
        if not stop > sc.start:
            raise UserError(f"--stop {stop} s must be after the start ({sc.start} s)", "--stop")
        windows = [(a, min(b, stop)) for a, b in windows if a < stop]
        steps = [(a, min(b, stop), band) for a, b, band in steps if a < stop]
        if not windows:
            raise UserError(f"--stop {stop} s ends before every metric window", "--stop")
    return Setup(path=str(path), controller=ctrl, gains=list(gains), start=start,
                 signal=signal, reference=reference, windows=windows,
                 u_signal=f"{ctrl}.u", u_max=u_max, stop=stop, full_windows=full_windows,
                 step_windows=steps, full_step_windows=full_steps)


def run_with_gains(setup: Setup, gains: dict, stop: float | None = None):
    """Run the scenario with the controller's ``gains``; (DataFrame, status)."""
    from cosim.observers import MemoryRecorder
    from cosim.scenario import build
    sc, src = _load(setup.path)
    spec = sc.components[setup.controller]
    params = {**spec.parameters, **{k: float(v) for k, v in gains.items()}}
    comps = dict(sc.components)
    comps[setup.controller] = spec.model_copy(update={"parameters": params})
    update = {"components": comps}
    if stop is not None:
        update["stop"] = float(stop)
    sc2 = sc.model_copy(update=update)
    ex = build(sc2, src)
    cols = [setup.signal, setup.reference]
    try:
        ex.system.variable(setup.u_signal)
        cols.append(setup.u_signal)
    except Exception:  # noqa: BLE001 - a controller without output 'u'
        pass
    for c in cols[:2]:
        try:
            ex.system.variable(c)
        except Exception as exc:  # noqa: BLE001
            raise UserError(f"signal '{c}' not found: {exc}", setup.path) from None
    rec = MemoryRecorder(list(dict.fromkeys(cols)))
    ex.add_observer(rec)
    result = ex.run()
    return rec.frame(), result.status


def evaluate(setup: Setup, df, status: str = "completed") -> dict:
    """Metrics of a run: itae [N s^2], settling_time [s], overshoot [%], rms/max error [N],
    saturation fraction [1] (time share with |u| at the limit) and u_step_rms [V]
    (RMS of the command's sample-to-sample change: noise passed to the winch)."""
    from cosim import metrics
    if status != "completed" or df is None or len(df) < 2:
        return {"status": status, "itae": math.inf, "settling_time": math.inf,
                "overshoot": math.inf, "rms_error": math.inf, "max_error": math.inf,
                "saturation_fraction": math.nan}
    t = df["time"].to_numpy()
    y = df[setup.signal].to_numpy()
    r = df[setup.reference].to_numpy()
    if not np.all(np.isfinite(y)):
        return evaluate(setup, None, "diverged")
    itae = ts = os_ = 0.0
    sq, n, mx = 0.0, 0, 0.0
    for a, b in setup.windows:
        m = (t >= a - 1e-12) & (t <= b + 1e-12)
        if m.sum() < 2:
            continue
        tw, yw, rw = t[m], y[m], r[m]
        e = np.abs(rw - yw)
        itae += float(np.trapezoid((tw - tw[0]) * e, tw))
        sq += float(np.sum(e ** 2))
        n += e.size
        mx = max(mx, float(e.max()))
    per = []
    for a, b, band in setup.step_windows:
        m = (t >= a - 1e-12) & (t <= b + 1e-12)
        if m.sum() < 2:
            continue
        tw, yw, rw = _drop_edge_jump(t[m], y[m], r[m])
        per.append(float(metrics.settling_time(tw, yw, rw, band)))
        ts = max(ts, per[-1])
        os_ = max(os_, metrics.overshoot(tw, yw, rw))
    out = {"status": status, "itae": itae, "settling_time": ts,
           "settling_per_window": per, "overshoot": os_,
           "rms_error": math.sqrt(sq / n) if n else math.nan, "max_error": mx}
    if setup.u_signal in df.columns and math.isfinite(setup.u_max):
        u = df[setup.u_signal].to_numpy()
        m = np.zeros(t.shape, bool)
        for a, b in setup.windows:
            m |= (t >= a - 1e-12) & (t <= b + 1e-12)
        out["saturation_fraction"] = float(np.mean(np.abs(u[m]) >= setup.u_max * (1 - 1e-9)))
        du = np.diff(u[m])
        out["u_step_rms"] = float(np.sqrt(np.mean(du ** 2))) if du.size else 0.0
    return out


def _drop_edge_jump(t, y, r):
    """Cut a window before a reference jump in its last 1 % (or last 3 samples): a
    step at the window's edge cannot settle inside it and would read as 'never'."""
    if t.size < 10:
        return t, y, r
    span = max(float(np.ptp(r)), 1e-12)
    jumps = np.nonzero(np.abs(np.diff(r)) > 1e-6 * span)[0]
    if jumps.size:
        k = int(jumps[-1]) + 1
        if t.size - k <= 3 or t[-1] - t[k] < 0.01 * (t[-1] - t[0]):
            return t[:k], y[:k], r[:k]
    return t, y, r


def _cost(m: dict, objective: str, overshoot_max: float, scale: dict,
          max_saturation: float | None = None) -> float:
    if m["status"] != "completed" or not math.isfinite(m["itae"]):
        return BIG
    sat = m.get("saturation_fraction", 0.0)
    sat_excess = (max(0.0, sat - max_saturation) / max(max_saturation, 0.01)
                  if max_saturation is not None and math.isfinite(sat) else 0.0)
    itae = m["itae"] / scale["itae"]
    if objective == "itae":
        j = itae
    else:
        ts = m["settling_time"]
        # never settled: twice the longest step window (worse than any settled run)
        j = (ts if math.isfinite(ts) else 2.0 * scale["step_span"]) / scale["ts"] + 0.05 * itae
    excess = max(0.0, m["overshoot"] - overshoot_max)
    violation = excess / max(overshoot_max, 1.0) + sat_excess
    # constraints first: any feasible run beats every infeasible one; among the
    # infeasible ones the smaller violation wins
    return j if violation <= 0.0 else 1e3 * (1.0 + violation) + j


def measure(setup: Setup, gains: dict, stop: float | None = None) -> dict:
    """Run with ``gains`` and evaluate it (a numeric blow-up is a failed run); a
    module-level function, so that it can be a Dask task."""
    try:
        df, st = run_with_gains(setup, gains, stop)
        return evaluate(setup, df, st)
    except (FloatingPointError, OverflowError, ValueError):
        return evaluate(setup, None, "failed")


def tune(setup: Setup, objective: str = "itae", overshoot_max: float = 20.0,
         budget: int = 40, method: str = "nelder-mead", seed: int = 0,
         progress=None, max_saturation: float | None = None, pool=None) -> TuneResult:
    """Optimize ``setup.gains``; before/after metrics on full-length runs.

    ``overshoot_max`` in % of the step; ``max_saturation``: optional bound on the
    time share (0..1) the command spends at its limit in the windows. ``pool``:
    ``pool(list of gains) -> list of metrics`` (:func:`measure` of each, e.g. on
    Dask workers); the runs that do not depend on each other (the kp scan, the
    Nelder-Mead start simplex, a differential-evolution generation, which is then
    updated a generation at a time) go to it at once. Nelder-Mead gives the same
    result with or without a pool.
    """
    import scipy.optimize

    if objective not in ("itae", "settling"):
        raise UserError(f"objective must be itae or settling, got {objective!r}", "--objective")
    if budget < 3:
        raise UserError(f"budget must be >= 3 runs, got {budget}", "--budget")
    t0 = time.perf_counter()
    start = {g: setup.start[g] for g in setup.gains}
    # log parameters; a gain that starts at 0 is searched on a log scale around
    # kp / (1 s) for ki and kp * 5 ms for kd (a weak integral, a derivative at the
    # controller's filter time scale)
    x0, ref = [], {}
    kp0 = max(setup.start.get("kp", 1.0), 1e-9)
    for g in setup.gains:
        v = start[g]
        ref[g] = v if v > 0 else {"kp": 1.0, "ki": kp0 / 1.0, "kd": kp0 * 5e-3}.get(g, 1e-2)
        x0.append(0.0)
    x0 = np.array(x0)

    active = list(setup.gains)   # gains the optimizer moves (log scale)
    fixed: dict = {}             # gains switched off by the structure scan

    def gains_of(x):
        g = {k: float(ref[k] * math.exp(v)) for k, v in zip(active, x)}
        g.update(fixed)
        return g

    df0, st0 = run_with_gains(setup, start, setup.stop)
    m0 = evaluate(setup, df0, st0)
    if not math.isfinite(m0["itae"]) or m0["itae"] <= 0:
        raise UserError(f"the scenario does not run with its own gains ({m0['status']}); "
                        "cannot tune from there", setup.path)
    step_span = max([b - a for a, b, _ in setup.step_windows] or [1.0])
    scale = {"itae": m0["itae"], "ts": max(m0["settling_time"], 1e-3)
             if math.isfinite(m0["settling_time"]) else step_span, "step_span": step_span}
    history = [(dict(start), m0, _cost(m0, objective, overshoot_max, scale, max_saturation))]
    cache0 = {tuple(sorted((k, round(v, 12)) for k, v in start.items())): history[0][2]}
    runs = [1]

    cache: dict = dict(cache0)
    pre: dict = {}   # runs done ahead, in parallel, by ``pool``

    def prefetch(xs) -> None:
        """Run the not yet known points of ``xs`` at once on ``pool`` (within the
        budget); ``f`` then takes their metrics instead of running them."""
        if pool is None:
            return
        todo: dict = {}
        for x in xs:
            g = gains_of(x)
            key = tuple(sorted((k, round(v, 12)) for k, v in g.items()))
            if key not in cache and key not in pre:
                todo.setdefault(key, g)
        keys = list(todo)[:max(0, budget - runs[0])]
        pre.update(zip(keys, pool([(todo[k], setup.stop) for k in keys])))

    def f(x):
        g = gains_of(x)
        key = tuple(sorted((k, round(v, 12)) for k, v in g.items()))
        if key in cache:  # Nelder-Mead re-evaluates its start: no second run
            return cache[key]
        if runs[0] >= budget:
            return BIG  # budget spent (DE may overshoot its own count)
        m = pre.pop(key) if key in pre else measure(setup, g, setup.stop)
        runs[0] += 1
        c = _cost(m, objective, overshoot_max, scale, max_saturation)
        history.append((g, m, c))
        cache[key] = c
        if progress:
            progress(runs[0], g, m, c)
        return c

    # phase 1: scan kp by 1/16 ... 64 with the other gains kept (a poor start is often
    # off by orders of magnitude in loop bandwidth); phase 2 starts from the best
    n_scan = min(5, max(0, budget // 4))
    j = setup.gains.index("kp") if "kp" in setup.gains else 0
    scan = []
    for k in [2, -1, 1, 3, -2][:n_scan]:
        x = x0.copy()
        x[j] += k * math.log(4.0)
        scan.append(x)
    prefetch(scan)
    for x in scan:
        f(x)
    # structure scan: switch ki / kd off (a log scale never reaches 0); keep a gain
    # off if that is better
    for g in ("ki", "kd"):
        if g in active and len(active) > 1 and runs[0] < budget - 2:
            best0 = history_best(history)
            trial = {k: best0[k] for k in active}
            trial[g] = 0.0
            fixed_before = dict(fixed)
            fixed[g] = 0.0
            active.remove(g)
            c = f(np.array([math.log(trial[k] / ref[k]) if trial[k] > 0 else 0.0
                            for k in active]))
            best_other = min(h[2] for h in history[:-1])
            if c >= best_other:  # not better: back on
                active.insert(setup.gains.index(g), g)
                fixed = fixed_before
    best0 = history_best(history)
    x0 = np.array([math.log(best0[g] / ref[g]) if best0[g] > 0 else 0.0
                   for g in active])
    if method == "nelder-mead":
        n = len(x0)
        simplex = np.vstack([x0] + [x0 + 0.7 * np.eye(n)[k] for k in range(n)])
        prefetch(simplex)
        scipy.optimize.minimize(f, x0, method="Nelder-Mead",
                                options={"maxfev": max(1, budget - runs[0]),
                                         "initial_simplex": simplex,
                                         "xatol": 0.02, "fatol": 1e-4})
    elif method == "de":
        # a decade either side of the best start (the kp scan may have left x0 beyond
        # a decade of the scenario's gains, where fixed bounds would exclude it)
        bounds = [(v - math.log(10), v + math.log(10)) for v in x0]
        pop = 5
        maxiter = max(1, (budget - runs[0]) // (pop * len(x0)) - 1)
        parallel = {} if pool is None else {  # a generation at a time on the pool
            "updating": "deferred",
            "workers": lambda func, xs: (prefetch(list(xs)), [func(x) for x in xs])[1]}
        scipy.optimize.differential_evolution(f, bounds, popsize=pop, maxiter=maxiter,
                                              seed=seed, polish=False, init="sobol", x0=x0,
                                              tol=1e-3, **parallel)
    else:
        raise UserError(f"method must be nelder-mead or de, got {method!r}", "--method")
    best = min(history, key=lambda h: h[2])
    tuned = {**setup.start, **best[0]}
    # before/after on full-length runs
    full = Setup(**{**setup.__dict__, "stop": None, "windows": setup.full_windows,
                    "step_windows": setup.full_step_windows})
    dfb, stb = run_with_gains(full, setup.start)
    dfa, sta = run_with_gains(full, tuned)
    mb, ma = evaluate(full, dfb, stb), evaluate(full, dfa, sta)
    return TuneResult(setup=full, objective=objective, overshoot_max=overshoot_max,
                      gains_before=dict(setup.start), gains_after=tuned,
                      metrics_before=mb, metrics_after=ma, runs=runs[0] + 2,
                      wall_time=time.perf_counter() - t0, history=history,
                      frames=(dfb, dfa))


def history_best(history) -> dict:
    """Gains of the lowest-cost run so far."""
    return min(history, key=lambda h: h[2])[0]


def format_report(res: TuneResult) -> str:
    """Human-readable before/after table."""
    s = res.setup
    lines = [f"tuned '{s.controller}' in {s.path} ({res.objective}, overshoot <= "
             f"{res.overshoot_max:g} %, {res.runs} runs, {res.wall_time:.1f} s)",
             f"  signal {s.signal} vs {s.reference}, windows "
             + ", ".join(f"[{a:g}, {b:g}]" for a, b in s.windows),
             "  steps (settling, overshoot) in "
             + ", ".join(f"[{a:g}, {b:g}] band {100 * c:g} %" for a, b, c in s.step_windows),
             "  gains     before -> after"]
    for g in res.gains_before:
        if g in res.gains_before:
            lines.append(f"    {g:3s}  {res.gains_before[g]:10.5g} -> {res.gains_after[g]:.5g}")
    lines.append("  metrics   before -> after")
    units = {"itae": "N.s2", "settling_time": "s", "overshoot": "%", "rms_error": "N",
             "max_error": "N", "saturation_fraction": "", "u_step_rms": "V"}
    if res.metrics_before.get("settling_per_window"):
        f = lambda v: ", ".join(f"{x:.3g}" for x in v)  # noqa: E731
        lines.append(f"    settling per step window  [{f(res.metrics_before['settling_per_window'])}]"
                     f" -> [{f(res.metrics_after.get('settling_per_window', []))}] s")
    for k, u in units.items():
        if k in res.metrics_before:
            lines.append(f"    {k:20s} {res.metrics_before[k]:10.4g} -> "
                         f"{res.metrics_after.get(k, math.nan):.4g} {u}")
    return "\n".join(lines)


def write_out(path: str, res: TuneResult) -> None:
    """Tuned gains, metrics and the run history (gains, cost, metrics per trial
    run on the shortened scenario) as YAML (.yaml/.yml) or JSON."""
    from cosim.analysis.data import jsonable
    data = res.as_json()
    data["history"] = [{"gains": g, "cost": c, **{k: m.get(k) for k in
                        ("status", "itae", "settling_time", "overshoot")}}
                       for g, m, c in res.history]
    data = jsonable(data)  # inf (never settled) -> null
    p = Path(path)
    if p.suffix in (".yaml", ".yml"):
        import yaml
        p.write_text(yaml.safe_dump(data, sort_keys=False))
    else:
        p.write_text(json.dumps(data, indent=2))


def plot_before_after(path: str, res: TuneResult) -> str:
    """Reference, before and after force traces (PNG)."""
    from cosim.analysis.plot import _pyplot, _save
    dfb, dfa = res.frames
    s = res.setup
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    a1.plot(dfb["time"], dfb[s.reference], "k--", lw=0.9, label=s.reference)
    a1.plot(dfb["time"], dfb[s.signal], lw=1.0, label=f"before ({_g(res.gains_before)})")
    a1.plot(dfa["time"], dfa[s.signal], lw=1.0, label=f"after ({_g(res.gains_after)})")
    a1.set_ylabel(f"{s.signal} [N]")
    a1.legend(fontsize=8)
    a1.grid(True, alpha=0.3)
    if s.u_signal in dfb.columns:
        a2.plot(dfb["time"], dfb[s.u_signal], lw=0.9, label="before")
        a2.plot(dfa["time"], dfa[s.u_signal], lw=0.9, label="after")
        a2.set_ylabel(f"{s.u_signal} [V]")
        a2.legend(fontsize=8)
    a2.grid(True, alpha=0.3)
    a2.set_xlabel("time [s]")
    for a, b in s.windows:
        for ax in (a1, a2):
            ax.axvspan(a, b, color="0.9", zorder=-1)
    fig.suptitle(f"tune controller: {Path(s.path).name} ({res.objective})")
    fig.tight_layout()
    return _save(fig, path)


def _g(g: dict) -> str:
    return ", ".join(f"{k}={v:.3g}" for k, v in g.items())


def tune_file(path: str, objective="itae", overshoot_max=20.0, budget=40,
              method="nelder-mead", controller=None, signal=None, reference=None,
              window=None, stop=None, out=None, plot=None, seed=0, gains=None,
              max_saturation=None, start=None, workers=None, scheduler=None) -> TuneResult:
    """CLI entry: prepare, tune, write ``out`` and ``plot``. ``workers`` (local
    processes) or ``scheduler`` (a Dask address): run candidates on Dask."""
    setup = prepare(path, controller, signal, reference, window, stop, gains, start)
    if workers or scheduler:
        from cosim.sweep.engine import dask_pool
        with dask_pool(measure, setup, workers=workers, scheduler=scheduler) as pool:
            res = tune(setup, objective, overshoot_max, budget, method, seed,
                       max_saturation=max_saturation, pool=pool)
    else:
        res = tune(setup, objective, overshoot_max, budget, method, seed,
                   max_saturation=max_saturation)
    if out:
        write_out(out, res)
    if plot:
        plot_before_after(plot, res)
    return res
