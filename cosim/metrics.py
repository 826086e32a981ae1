"""Performance metrics of a recorded signal against a reference, per time window.

All functions take numpy arrays ``t`` (s), ``y`` (signal) and ``r`` (reference,
same length) restricted to a window. Steps of the reference are found where it
jumps; the settling time of a step is the time from the jump until ``y`` enters
and stays within ``band`` (fraction of the step size, default 2 %) of the new
reference (for a moving reference: of the reference itself, so tracking after
a bias step counts). With several steps in a window the worst one counts; a
jump on the window's last two samples is ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import UserError

METRICS = ("settling_time", "rise_time", "overshoot", "steady_state_error",
           "rms_error", "max_error", "mean", "max", "min")


def _steps(t, r, min_jump):
    """Indices i where r jumps between samples i-1 and i."""
    d = np.abs(np.diff(r))
    return [int(i) + 1 for i in np.nonzero(d > min_jump)[0]]


def _segments(t, y, r):
    """(start, end, step size) of each segment of the reference after a jump.

    A jump is a sample-to-sample change well above the reference's ordinary
    motion (10x the median change), so a sine with a bias step has one jump.
    """
    span = float(np.max(r) - np.min(r)) if len(r) else 0.0
    d = np.abs(np.diff(r))
    typical = float(np.median(d)) if len(d) else 0.0
    jumps = _steps(t, r, max(1e-9, 1e-6 * span, 10.0 * typical))
    # a jump on the window's last samples starts a step the window cannot show
    end = len(t)
    while jumps and jumps[-1] >= end - 2:
        end = jumps.pop()
    if not jumps:
        size = abs(r[end - 1] - y[0])
        return [(0, end, size)]
    bounds = jumps + [end]
    return [(a, b, abs(r[a] - r[a - 1])) for a, b in zip(bounds[:-1], bounds[1:])]


def settling_time(t, y, r, band=0.02):
    """Worst settling time (s) over the reference steps in the window; inf if never settled."""
    worst = 0.0
    for a, b, size in _segments(t, y, r):
        if size <= 0:
            continue
        outside = np.nonzero(np.abs(y[a:b] - r[a:b]) > band * size)[0]
        if len(outside) == 0:
            ts = 0.0
        elif outside[-1] == b - a - 1:
            return math.inf
        else:
            ts = t[a + outside[-1] + 1] - t[a - 1 if a > 0 else a]
        worst = max(worst, ts)
    return worst


def rise_time(t, y, r, low=0.1, high=0.9):
    """Worst 10-90 % rise time (s) over the reference steps in the window."""
    worst = 0.0
    for a, b, size in _segments(t, y, r):
        if size <= 0:
            continue
        y0, target = (r[a - 1] if a > 0 else y[0]), r[b - 1]
        frac = (y[a:b] - y0) / (target - y0)
        lo, hi = np.nonzero(frac >= low)[0], np.nonzero(frac >= high)[0]
        if len(hi) == 0:
            return math.inf
        worst = max(worst, t[a + hi[0]] - t[a + lo[0]])
    return worst


def overshoot(t, y, r):
    """Worst overshoot in % of the step size over the reference steps in the window."""
    worst = 0.0
    for a, b, size in _segments(t, y, r):
        if size <= 0:
            continue
        target = r[b - 1]
        sign = np.sign(target - (r[a - 1] if a > 0 else y[0])) or 1.0
        worst = max(worst, float(np.max(sign * (y[a:b] - target))) / size * 100.0)
    return max(worst, 0.0)


def steady_state_error(t, y, r, tail=0.1):
    """|mean(r - y)| over the last ``tail`` fraction of the window."""
    n = max(1, int(len(t) * tail))
    return float(abs(np.mean(r[-n:] - y[-n:])))


def rms_error(t, y, r):
    return float(np.sqrt(np.mean((y - r) ** 2)))


def max_error(t, y, r):
    return float(np.max(np.abs(y - r)))


@dataclass
class Outcome:
    metric: str
    signal: str
    value: float
    limit: str
    passed: bool
    window: tuple[float, float]

    def as_dict(self):
        return {"metric": self.metric, "signal": self.signal, "value": self.value,
                "limit": self.limit, "passed": self.passed, "window": list(self.window)}


def compute(df, metric: str, signal: str, reference=None, window=None, band: float = 0.02):
    """Value of ``metric`` for column ``signal`` of recording ``df``."""
    if metric not in METRICS:
        raise UserError(f"unknown metric '{metric}', expected one of: {', '.join(METRICS)}")
    for col in [signal] + ([reference] if isinstance(reference, str) else []):
        if col not in df.columns:
            raise UserError(f"signal '{col}' is not recorded (recorded: "
                            f"{', '.join(c for c in df.columns if c != 'time')})")
    t = df["time"].to_numpy()
    t0, t1 = window if window else (t[0], t[-1])
    mask = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    if mask.sum() < 2:
        raise UserError(f"window [{t0}, {t1}] s holds fewer than 2 samples")
    y = df[signal].to_numpy()[mask]
    tw = t[mask]
    if metric in ("mean", "max", "min"):
        return float(getattr(np, metric)(y))
    if reference is None:
        raise UserError(f"metric '{metric}' needs a reference (a signal name or a number)")
    r = (df[reference].to_numpy()[mask] if isinstance(reference, str)
         else np.full_like(y, float(reference)))
    fn = {"settling_time": lambda: settling_time(tw, y, r, band),
          "rise_time": lambda: rise_time(tw, y, r),
          "overshoot": lambda: overshoot(tw, y, r),
          "steady_state_error": lambda: steady_state_error(tw, y, r),
          "rms_error": lambda: rms_error(tw, y, r),
          "max_error": lambda: max_error(tw, y, r)}[metric]
    return float(fn())


def check(df, metric, signal, reference=None, window=None, band=0.02, max=None, min=None) -> Outcome:
    """Evaluate one expectation: ``min <= value <= max``."""
    value = compute(df, metric, signal, reference, window, band)
    ok = (max is None or value <= max) and (min is None or value >= min) and not math.isnan(value)
    limit = " and ".join(s for s in ([f"<= {max:g}"] if max is not None else []) +
                         ([f">= {min:g}"] if min is not None else []))
    t = df["time"]
    return Outcome(metric, signal, value, limit, ok,
                   tuple(window) if window else (float(t.iloc[0]), float(t.iloc[-1])))
