"""Cost per step of the delay components against a gain block, side by side in one run.

    python tools/bench/delay_components.py [--steps 20000] [--repeat 3]

Each component is stepped directly (do_step, inputs set each step, 1 ms steps) for
``--steps`` steps; the fastest of ``--repeat`` runs is kept.  Printed as JSON: us per
step (mean, setting the inputs by name included) for each, the worst do_step alone
(for the delay_estimator: a correlation update, 2 s window, 100 ms search at 1 kHz),
and the ratio to the gain.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)

from cosim import registry  # noqa: E402

CASES = {
    "gain": ("gain", {}, ["u"]),
    "pure_delay": ("pure_delay", {"delay": 0.02}, ["u"]),
    "poly_predictor": ("poly_predictor", {"order": 2, "delay": 0.02}, ["x", "v"]),
    "energy_monitor": ("energy_monitor", {"window": 2.0}, ["f_meas", "f_ref", "v"]),
    "delay_estimator": ("delay_estimator", {"window": 2.0, "max_delay": 0.1,
                                            "update_every": 10}, ["ref", "meas"]),
}


def run_case(type_name, params, inputs, steps, h=1e-3):
    c = registry.create(type_name, "c", params)
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    worst = 0.0
    t0 = time.perf_counter()
    for k in range(steps):
        x = math.sin(0.01 * k)
        c.set({n: x for n in inputs})
        s = time.perf_counter()
        c.do_step(k * h, h)
        worst = max(worst, time.perf_counter() - s)
    total = time.perf_counter() - t0
    c.terminate()
    return total / steps * 1e6, worst * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    out = {}
    for name, (t, p, ins) in CASES.items():
        runs = [run_case(t, p, ins, a.steps) for _ in range(a.repeat)]
        mean, worst = min(runs)
        out[name] = {"us_per_step": round(mean, 2), "worst_step_us": round(worst, 1)}
    g = out["gain"]["us_per_step"]
    for v in out.values():
        v["ratio_to_gain"] = round(v["us_per_step"] / g, 2)
    print(json.dumps({"steps": a.steps, "repeat": a.repeat, "components": out}, indent=2))


if __name__ == "__main__":
    main()
