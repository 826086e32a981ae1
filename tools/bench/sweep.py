#!/usr/bin/env python
"""Benchmark: a rig sweep on Dask, 2 workers against 1; prints JSON.

The campaign is ``--cases`` cases of scenarios/case1_steps.yaml (controller gain kp
varied, ``--stop`` s simulated each, no figure), run in one process, side by side:

* ``one_worker`` / ``two_workers``: the campaign on a loopback ``LocalCluster`` of 1 and
  2 worker processes (one thread each), timed from the first submission to the catalog
  written (cluster start-up is reported apart, ``cluster_start_s``);
* ``speedup`` = wall(1 worker) / wall(2 workers) (goal >= 1.7 on 2 idle cores);
* ``machine_ceiling``: the same ratio for a bare CPU loop in 1 and 2 processes
  (``multiprocessing``), measured in the same run: what the machine's free cores
  allow at that moment (about 2 when idle, near 1 when other jobs hold the cores);
* ``overhead_per_task_s`` = (wall(1 worker) - the cases' own run time measured inside
  the worker) / cases: scheduling, transfer, result files, catalog; ``overhead_ratio``
  = that over the mean case run time (goal <= 5 %).

Usage: python tools/bench/sweep.py [--cases 8] [--stop 28] [--repeat 2]
(1 and 2 workers interleaved ``--repeat`` times; the fastest of each counts.)
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import yaml  # noqa: E402

from cosim.sweep import load, read_catalog, run_sweep  # noqa: E402
from cosim.sweep.engine import client_for  # noqa: E402


def campaign(tmp: Path, cases: int, stop: float):
    kp = [4.0 + 6.0 * i / max(cases - 1, 1) for i in range(cases)]
    doc = {"name": "bench", "scenario": str(ROOT / "scenarios" / "case1_steps.yaml"),
           "set": {"stop": stop, "expect": []}, "grid": {"ctrl.kp": kp},
           "metrics": [{"name": "rms", "metric": "rms_error", "signal": "vessel.T",
                        "reference": "ref.y"}], "timeout": 600}
    path = tmp / "bench.yaml"
    path.write_text(yaml.safe_dump(doc))
    return load(path)


def _spin(n: int) -> int:
    x = 0
    for i in range(n):
        x += i * i % 7
    return x


def ceiling(n: int = 3_000_000, reps: int = 4) -> float:
    """wall(reps loops in 1 process) / wall(the same in 2 processes)."""
    import multiprocessing as mp
    ctx = mp.get_context("spawn")
    walls = []
    for procs in (1, 2):
        with ctx.Pool(procs) as pool:
            pool.map(_spin, [1000] * procs)          # started
            t = time.perf_counter()
            pool.map(_spin, [n] * reps, chunksize=1)
            walls.append(time.perf_counter() - t)
    return walls[0] / walls[1]


def _warm() -> None:
    import cosim.models  # noqa: F401
    import cosim.scenario.runner  # noqa: F401


def measure(c, tmp: Path, workers: int) -> dict:
    t0 = time.perf_counter()
    client, cluster = client_for(workers=workers, n_cases=len(c.cases))
    client.wait_for_workers(workers)
    client.run(_warm)             # imports done before timing, as in a long campaign
    started = time.perf_counter() - t0
    try:
        out = tmp / f"w{workers}"
        t1 = time.perf_counter()
        s = run_sweep(c, out, client=client)
        wall = time.perf_counter() - t1
    finally:
        client.close()
        cluster.close()
    df, _ = read_catalog(out)
    assert (df["status"] == "completed").all(), df["error"].tolist()
    run = float(df["wall_time"].sum())
    return {"workers": workers, "wall_s": wall, "cluster_start_s": started,
            "case_run_s_sum": run, "case_run_s_mean": run / len(df), "cases": s["run"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--stop", type=float, default=28.0, help="simulated s per case")
    ap.add_argument("--repeat", type=int, default=2, help="interleaved repeats; the fastest counts")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="cosim-bench-sweep-") as d:
        tmp = Path(d)
        c = campaign(tmp, args.cases, args.stop)
        ceil_before = ceiling()
        ones, twos = [], []
        for r in range(args.repeat):      # interleaved: a change of load hits both
            ones.append(measure(c, tmp / f"r{r}", 1))
            twos.append(measure(c, tmp / f"r{r}", 2))
        ceil_after = ceiling()
    one = min(ones, key=lambda m: m["wall_s"])
    two = min(twos, key=lambda m: m["wall_s"])
    per_task = (one["wall_s"] - one["case_run_s_sum"]) / args.cases
    result = {"bench": "sweep", "python": platform.python_version(), "cpus": os.cpu_count(),
              "load_avg": os.getloadavg(), "cases": args.cases, "stop_s": args.stop,
              "one_worker": one, "two_workers": two, "repeat": args.repeat,
              "walls_s": {"one_worker": [m["wall_s"] for m in ones],
                          "two_workers": [m["wall_s"] for m in twos]},
              "speedup": one["wall_s"] / two["wall_s"],
              "machine_ceiling": {"before": ceil_before, "after": ceil_after},
              "overhead_per_task_s": per_task,
              "overhead_ratio": per_task / one["case_run_s_mean"]}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
