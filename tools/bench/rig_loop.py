#!/usr/bin/env python
"""Benchmark: the full rig loop at 1 kHz, in-process; prints the real-time factor as JSON.

The loop is scenarios/case1_lookup.yaml (wave, lookup mooring, winch, vessel with line,
force ring, observer, controller), run two ways:

* ``master``: built by the scenario builder and run by ``cosim.master.Execution``
  (Gauss-Seidel, no recorder);
* ``direct``: the same component instances stepped by a bare Python loop with the
  connections as precomputed attribute copies - the floor the components set, without
  the master's bookkeeping - with the time spent in each component's ``do_step``.

Usage: python tools/bench/rig_loop.py [--seconds 5] [--scenario PATH] [--parameter-set S]
Real-time factor = simulated seconds / wall seconds (goal: >= 200).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def build(path, seconds, parameter_set):
    from cosim.scenario.builder import build as build_execution
    from cosim.scenario.loader import load
    sc, src = load(path)
    sc.stop = sc.start + seconds
    if parameter_set:
        for name in ("winch", "observer"):
            if name in sc.components:
                sc.components[name].parameters["parameter_set"] = parameter_set
    sc.events = []
    return build_execution(sc, src)


def run_master(path, seconds, parameter_set):
    ex = build(path, seconds, parameter_set)
    res = ex.run()
    return seconds / res.wall_time, res.steps


def run_direct(path, seconds, parameter_set):
    ex = build(path, seconds, parameter_set)
    ex.initialize()                       # the master only initializes; we step by hand
    system = ex.system
    comps = {n: e.component for n, e in system.entries.items()}
    order = ex.order
    wires = {n: [] for n in order}
    for c in system.connections:
        wires[c.dst].append((comps[c.src], c.src_var.name, c.dst_var.name, c.gain, c.offset))
    spent = {n: 0.0 for n in order}
    h = ex.base_ns / 1e9
    n_steps = int(round(seconds / h))
    clock = time.perf_counter
    t0 = clock()
    for k in range(n_steps):
        t = k * h
        for name in order:
            comp = comps[name]
            d = comp.__dict__
            for src, sv, dv, g, o in wires[name]:
                d[dv] = src.__dict__[sv] * g + o
            a = clock()
            comp.do_step(t, h)
            spent[name] += clock() - a
    wall = clock() - t0
    per_step_us = {n: round(1e6 * s / n_steps, 2) for n, s in spent.items()}
    return seconds / wall, per_step_us


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run")
    ap.add_argument("--scenario", default=str(ROOT / "scenarios/case1_lookup.yaml"))
    ap.add_argument("--parameter-set", default=None, help="override winch/observer set")
    args = ap.parse_args(argv)
    rtf_master, steps = run_master(args.scenario, args.seconds, args.parameter_set)
    rtf_direct, per_comp = run_direct(args.scenario, args.seconds, args.parameter_set)
    out = {
        "benchmark": "rig_loop", "scenario": os.path.relpath(args.scenario, ROOT),
        "parameter_set": args.parameter_set or "scenario", "base_step_s": 0.001,
        "simulated_s": args.seconds, "steps": steps,
        "real_time_factor": round(rtf_master, 2),
        "real_time_factor_direct_loop": round(rtf_direct, 2),
        "goal": 200.0, "goal_met": rtf_master >= 200.0,
        "do_step_us_per_step": per_comp,
        "python": platform.python_version(), "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
