#!/usr/bin/env python
"""Benchmark: a rig sweep on Dask, 2 workers against 1; prints JSON.

The campaign is ``--cases`` cases of scenarios/case1_steps.yaml (controller gain kp
varied, ``--stop`` s simulated each, no figure), run in one process, side by side:

* ``one_worker`` / ``two_workers``: the campaign on a loopback ``LocalCluster`` of 1 and
  2 worker processes (one thread each), timed from the first submission to the catalog
  written (cluster start-up is reported apart, ``cluster_start_s``);
* ``speedup`` = wall(1 worker) / wall(2 workers) (goal >= 1.7 on 2 idle cores);
* ``overhead_per_task_s`` = (wall(1 worker) - the cases' own run time measured inside
  the worker) / cases: scheduling, transfer, result files, catalog; ``overhead_ratio``
  = that over the mean case run time (goal <= 5 %).

Usage: python tools/bench/sweep.py [--cases 8] [--stop 28]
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
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="cosim-bench-sweep-") as d:
        tmp = Path(d)
        c = campaign(tmp, args.cases, args.stop)
        one = measure(c, tmp, 1)
        two = measure(c, tmp, 2)
    per_task = (one["wall_s"] - one["case_run_s_sum"]) / args.cases
    result = {"bench": "sweep", "python": platform.python_version(), "cpus": os.cpu_count(),
              "load_avg": os.getloadavg(), "cases": args.cases, "stop_s": args.stop,
              "one_worker": one, "two_workers": two,
              "speedup": one["wall_s"] / two["wall_s"],
              "overhead_per_task_s": per_task,
              "overhead_ratio": per_task / one["case_run_s_mean"]}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
