#!/usr/bin/env python
"""Benchmark: each component's ``do_step`` cost in the main job, this checkout against
another revision, side by side; prints JSON.

Both trees run ``tools/bench/rig_loop.py``'s direct loop (``run_direct``: the components
of scenarios/case1_lookup.yaml stepped by a bare Python loop, time per component) in
their own subprocess, alternately, ``--repeat`` times; the JSON gives each component's
median of the repeats in microseconds per macro step, for ``this`` tree and the
``against`` revision (``git archive`` of it into a temporary directory), and their ratio.
The master is not involved (see rig_loop.py for the master's share).

Usage: python tools/bench/component_steps.py [--against d8f59c1] [--seconds 3]
       [--repeat 5] [--integrator exact] [--parameter-set datasheet]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

CHILD = """
import json, sys
sys.path.insert(0, sys.argv[1] + "/tools/bench")
from rig_loop import run_direct
rtf, rtf_cpu, per = run_direct(sys.argv[1] + "/scenarios/case1_lookup.yaml", float(sys.argv[2]),
                               sys.argv[3], sys.argv[4])
print(json.dumps({"direct_us_per_step": 1e3 / rtf, "do_step_us_per_step": per}))
"""


def run(tree: Path, args) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    res = subprocess.run([sys.executable, "-c", CHILD, str(tree), str(args.seconds),
                          args.parameter_set, args.integrator],
                         capture_output=True, text=True, env=env, cwd=tree)
    if res.returncode != 0:
        raise SystemExit(f"{tree}: {res.stderr.strip()}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", default="d8f59c1", help="git revision to compare with")
    ap.add_argument("--seconds", type=float, default=3.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--integrator", default="exact")
    ap.add_argument("--parameter-set", default="datasheet")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="component_steps_") as tmp:
        old = Path(tmp)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.against],
                                 capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
        trees = {"this": ROOT, "against": old}
        runs = {k: [] for k in trees}
        for _ in range(args.repeat):
            for key, tree in trees.items():
                runs[key].append(run(tree, args))
    out = {"benchmark": "component_steps", "against": args.against,
           "integrator": args.integrator, "parameter_set": args.parameter_set,
           "simulated_s": args.seconds, "repeat": args.repeat, "components_us_per_step": {}}
    names = runs["this"][0]["do_step_us_per_step"]
    for name in names:
        this = statistics.median(r["do_step_us_per_step"][name] for r in runs["this"])
        against = statistics.median(r["do_step_us_per_step"][name] for r in runs["against"])
        out["components_us_per_step"][name] = {"this": round(this, 2),
                                               "against": round(against, 2),
                                               "ratio": round(this / against, 3)}
    for key in trees:
        out[f"direct_us_per_step_{key}"] = round(
            statistics.median(r["direct_us_per_step"] for r in runs[key]), 2)
    out["load_average"] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
