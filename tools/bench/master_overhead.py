"""Master overhead: chains of N trivial native components, per component-step cost.

Each component adds 1 to its input (no feed-through, so the chain is a pure
delay line). Measured side by side in one run for the generic stepper loops
(``Execution.compiled = False``: one prepared batched set and get per component),
the compiled straight-line steppers (dict-to-dict copies) and the fused plan
(``fused``: the same relay in C, ``relay.c``, chunks of macro steps in one C call,
:mod:`cosim.master.fused`; the first two run the Python relay). Prints JSON: for
each algorithm, path and N the wall time per component-step (us, best of
``--repeat``, the component's own ``step`` included) and a least-squares line
total_us_per_macro_step = a + b N with its R^2 (b: the per-component cost);
then the recorder's per-row cost on the rig (sampling all 28 outputs, or taking
them in blocks from a fused run, ``observe_rows``, and
turning a chunk into Parquet columns: one numpy conversion vs value by value).

    python tools/bench/master_overhead.py [--component-steps 400000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import platform
import time

from pathlib import Path

import numpy as np

from cosim.component import NativeComponent, Real
from cosim.master import Execution, System
from cosim.models import kernels

HERE = Path(__file__).resolve().parent


class Relay(NativeComponent):
    type_name = "bench_relay"
    variables = [Real("u", "input", 0.0), Real("y", "output", 0.0)]

    def step(self, t, dt):
        self.y = self.u + 1.0


_relay_lib = None


class CRelay(Relay):
    """The relay in C (relay.c), with its compiled step."""

    type_name = "bench_c_relay"

    def __init__(self, name):
        global _relay_lib
        super().__init__(name)
        if _relay_lib is None:
            import cffi
            ffi = cffi.FFI()
            ffi.cdef("void bench_relay(void *, double *, double, double);")
            _relay_lib = ffi, ffi.dlopen(str(kernels.shared_library(
                "cosim_bench_relay", HERE, ("relay.c",), includes=(kernels.HERE,))))
        self._ffi, lib = _relay_lib
        self._fn, self._v = lib.bench_relay, self._ffi.new("double[2]")

    def step(self, t, dt):
        self._v[0] = self.u
        self._fn(self._ffi.NULL, self._v, t, dt)
        self.y = self._v[1]

    def compiled_step(self):
        def load(n_steps):
            self._v[0], self._v[1] = self.u, self.y

        def store():
            self.u, self.y = self._v[0], self._v[1]
        return kernels.CStep(self._fn, self._ffi.NULL, self._v, {"u": 0, "y": 1}, load, store)


def chain(n: int, steps: int, algorithm: str, path: str) -> float:
    s = System()
    for i in range(n):
        s.add(f"c{i}", (CRelay if path == "fused" else Relay)(f"c{i}"))
    for i in range(1, n):
        s.connect(f"c{i - 1}.y", f"c{i}.u")
    ex = Execution(s, algorithm, base_step=0.001, stop=steps * 0.001,
                   fused=path == "fused")
    ex.compiled = path != "generic"
    ex.initialize()
    t0 = time.perf_counter()
    r = ex.run()
    wall = time.perf_counter() - t0
    assert r.status == "completed" and r.steps == steps
    assert bool(ex._fused) == (path == "fused"), ex.fused_reason
    assert s.component(f"c{n - 1}").y == min(n, steps)     # the delay line filled up
    return wall


def fit(rows: list[dict]) -> dict:
    x = np.array([r["n"] for r in rows], float)
    y = np.array([r["us_per_macro_step"] for r in rows])
    b, a = np.polyfit(x, y, 1)
    r2 = 1 - np.sum((y - (a + b * x)) ** 2) / np.sum((y - y.mean()) ** 2)
    return {"intercept": a, "per_component": b, "r2": r2}


def recorder_costs(repeat: int, rows: int = 5000) -> dict:
    """us per row on the in-process rig: sampling every output, the fused plan's bulk
    path instead (``observe_rows`` of 4096-row blocks, what a fused run hands the
    recorders: the MemoryRecorder keeps lists, the Recorder numpy blocks, turned into
    Parquet columns without a list in between), and chunk -> columns (the chunk is what a MemoryRecorder kept of a
    run of ``rows`` steps)."""
    import pyarrow as pa
    from cosim.models.rig import rig_system
    import tempfile
    from cosim.observers import MemoryRecorder, Recorder, float_columns
    system = rig_system()
    ex = Execution(system, stop=rows * 0.001)
    rec = MemoryRecorder()
    ex.add_observer(rec)
    ex.run()
    chunk, sample = rec.rows, rec.sampler.sample
    block = np.array(chunk)
    times_ns = np.round(block[:, 0] * 1e9).astype(np.int64)

    def bulk(kind):
        """A recorder fed the chunk as a fused run feeds it (no flush: all held)."""
        into = (MemoryRecorder() if kind == "memory" else
                Recorder(tempfile.gettempdir(), chunk_rows=10**9, chunk_seconds=1e9))
        into.sampler, into._last_flush = rec.sampler, time.perf_counter()
        for j in range(0, len(block), 4096):
            into.observe_rows(times_ns[j:j + 4096], block[j:j + 4096, 1:])
        assert into._block_rows == len(chunk) if kind == "disk" else into.rows == chunk

    def best_of(fn):
        runs = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            runs.append(time.perf_counter() - t0)
        return min(runs) / len(chunk) * 1e6
    return {"columns": len(rec.sampler.columns), "rows": len(chunk),
            "sample_us_per_row": best_of(lambda: [sample(i) for i in range(len(chunk))]),
            "observe_rows_us_per_row": {"memory_recorder_lists": best_of(lambda: bulk("memory")),
                                        "recorder_blocks": best_of(lambda: bulk("disk"))},
            "chunk_to_columns_us_per_row": {
                "value_by_value": best_of(lambda: [pa.array(c, type=pa.float64())
                                                   for c in zip(*chunk)]),
                "numpy": best_of(lambda: float_columns(chunk))}}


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
        out["results"][alg] = {}
        for path in ("generic", "compiled", "fused"):
            rows = []
            for n in sizes:
                steps = max(1000, args.component_steps // n)
                best = min(chain(n, steps, alg, path) for _ in range(args.repeat))
                rows.append({"n": n, "macro_steps": steps,
                             "us_per_macro_step": best / steps * 1e6,
                             "us_per_component_step": best / steps / n * 1e6})
            out["results"][alg][path] = {"chains": rows, "fit_us_per_macro_step": fit(rows)}
        r = out["results"][alg]
        out["results"][alg]["generic_over_compiled_per_component"] = (
            r["generic"]["fit_us_per_macro_step"]["per_component"]
            / r["compiled"]["fit_us_per_macro_step"]["per_component"])
        out["results"][alg]["compiled_over_fused_per_component"] = (
            r["compiled"]["fit_us_per_macro_step"]["per_component"]
            / r["fused"]["fit_us_per_macro_step"]["per_component"])
    out["recorder"] = recorder_costs(args.repeat)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
