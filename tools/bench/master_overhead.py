"""Master overhead: chains of N trivial native components, per component-step cost.

Each component copies its input to its output (no feed-through, so the chain is
a pure delay line); the master does one batched set and one batched get per
component and step. Prints JSON: for each N the wall time per component-step
(us, best of ``--repeat``) and a least-squares line total_us_per_macro_step = a + b N
with its R^2 (linear growth in N means R^2 close to 1 and a per-component cost b).

    python tools/bench/master_overhead.py [--steps 20000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from cosim.component import NativeComponent, Real
from cosim.master import Execution, System


class Relay(NativeComponent):
    type_name = "bench_relay"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0)]

    def step(self, t, dt):
        self.y = self.u + 1.0


def chain(n: int, steps: int, algorithm: str) -> float:
    s = System()
    for i in range(n):
        s.add(f"c{i}", Relay(f"c{i}"))
    for i in range(1, n):
        s.connect(f"c{i - 1}.y", f"c{i}.u")
    ex = Execution(s, algorithm, base_step=0.001, stop=steps * 0.001)
    ex.initialize()
    t0 = time.perf_counter()
    r = ex.run()
    wall = time.perf_counter() - t0
    assert r.status == "completed" and r.steps == steps
    return wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1,10,50,200")
    ap.add_argument("--component-steps", type=int, default=400_000,
                    help="component-steps per measurement (macro steps = this / N)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sizes = [int(x) for x in args.sizes.split(",")]
    out = {"benchmark": "master_overhead", "python": platform.python_version(),
           "machine": platform.machine(), "results": {}}
    for alg in ("gauss-seidel", "jacobi"):
        rows = []
        for n in sizes:
            steps = max(1000, args.component_steps // n)
            best = min(chain(n, steps, alg) for _ in range(args.repeat))
            rows.append({"n": n, "macro_steps": steps,
                         "us_per_macro_step": best / steps * 1e6,
                         "us_per_component_step": best / steps / n * 1e6})
        x = np.array([r["n"] for r in rows], float)
        y = np.array([r["us_per_macro_step"] for r in rows])
        b, a = np.polyfit(x, y, 1)
        r2 = 1 - np.sum((y - (a + b * x)) ** 2) / np.sum((y - y.mean()) ** 2)
        out["results"][alg] = {"chains": rows, "fit_us_per_macro_step": {
            "intercept": a, "per_component": b, "r2": r2}}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
