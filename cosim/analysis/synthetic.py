"""Synthetic identification data from cosim's own ``motor_winch`` component.

``python -m cosim.analysis.synthetic OUT.csv [--set identified] [--levels 0.15]
[--T 3] [--dt 0.001] [--noise 0.02] [--seed 0] [--drive-kp X --drive-ki Y]``
writes columns ``time`` [s], ``u_ai`` [V] (random steps, held over the step
ending at that row: use ``--hold zoh-prior``), ``w0`` [motor rpm], ``w``
[rad/s, modelled shaft], ``i`` [A], with white noise of ``noise`` x the signal
std on w0, w and i. For trying ``cosim identify p1z|motor`` end to end.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def winch_experiment(params: dict | None = None, levels: float = 0.15, T: float = 3.0,
                     dt: float = 1e-3, noise: float = 0.02, seed: int = 0,
                     n_levels: int = 15):
    """(DataFrame, component): step the winch with random analog-voltage levels."""
    import pandas as pd
    from cosim.models.winch import MotorWinch

    rng = np.random.default_rng(seed)
    c = MotorWinch("winch", {"parameter_set": "identified", **(params or {})})
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    n = int(round(T / dt))
    u = np.repeat(rng.uniform(-levels, levels, n_levels), int(np.ceil(n / n_levels)))[:n]
    u[: max(1, n // 100)] = 0.0
    rows = np.empty((n, 5))
    for k in range(n):
        c.set({"u": float(u[k])})
        c.do_step(k * dt, dt)
        rows[k] = [(k + 1) * dt, u[k], c.w0, c.w, c.i]
    df = pd.DataFrame(rows, columns=["time", "u_ai", "w0", "w", "i"])
    for col in ("w0", "w", "i"):
        df[col] += rng.normal(0.0, noise * df[col].std(), n)
    return df, c


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cosim.analysis.synthetic")
    ap.add_argument("out")
    ap.add_argument("--set", default="identified", help="winch parameter_set")
    ap.add_argument("--levels", type=float, default=0.15, help="max |u_ai| [V]")
    ap.add_argument("--T", type=float, default=3.0, help="duration [s]")
    ap.add_argument("--dt", type=float, default=1e-3, help="sample time [s]")
    ap.add_argument("--noise", type=float, default=0.02, help="noise / signal std")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--drive-kp", type=float)
    ap.add_argument("--drive-ki", type=float)
    ap.add_argument("--max-substep", type=float, help="winch RK4 substep [s]")
    a = ap.parse_args(argv)
    params = {"parameter_set": a.set}
    for k in ("drive_kp", "drive_ki", "max_substep"):
        if getattr(a, k) is not None:
            params[k] = getattr(a, k)
    df, c = winch_experiment(params, a.levels, a.T, a.dt, a.noise, a.seed)
    df.to_csv(a.out, index=False)
    print(f"wrote {a.out}: {len(df)} rows; true Kp={c.Kp_target} rpm/V, Tz={c.Tz} s, "
          f"Tp1={c.Tp1} s; R_a={c.R_a}, K_E={c.K_E}, K_f={c.K_f}, L_a={c.L_a}, "
          f"K_T={c.K_T}, J_m={c.J_m}, drive kp={c.drive_kp}, ki={c.drive_ki}, "
          f"shaft_ratio={c.shaft_ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
