#!/usr/bin/env python
"""Benchmark: the full rig loop at 1 kHz, in-process; prints the real-time factor as JSON.

The loop is scenarios/case1_lookup.yaml (wave, lookup mooring, winch, vessel with line,
force ring, observer, controller), run three ways:

* ``master``: built by the scenario builder and run by ``cosim.master.Execution``
  (Gauss-Seidel, no recorder), stepping in Python (``fused=False``);
* ``fused``: the same with the fused plan (``cosim.master.fused``: chunks of macro steps
  of the compiled components in one C call); ``fused`` in the output says whether the
  run was fused, else why not (``fused_reason``), ``fused_equals_master`` whether
  every component's output after the run is the same, bit for bit, as the master's,
  ``fuse_ms`` the time to build the fused plan (before the timed stepping);
  ``fused_profiled``: a third run, fused, with each component's C steps timed inside
  the executor (``c_step_us_per_step``; the clock reads add ~0.03 us per
  component-step) and ``rest_us_per_step`` the rest of its wall time (the executor's
  connections, limit checks and rows, and the Python around each chunk);
* ``direct``: the same component instances stepped by a bare Python loop with the
  connections as precomputed attribute copies - the floor the components set, without
  the master's bookkeeping - with the time spent in each component's ``do_step``.

Each run is repeated for every drive integrator (``--integrator rk4,exact``: the winch's and
the observer's ``integrator`` parameter, both in the C drive kernel; ``rk4`` reproduces the
former Python RK4 path bit for bit, ``exact`` is the piecewise-exact step) and every motor
parameter set (``--parameter-set datasheet,identified``; ``scenario`` keeps the
scenario's), so they are measured side by side in one process.  ``drive_kernel``: the
kernel statistics of each drive component in the master run - limit switches located
per step, pieces (exact propagations tried) per step, steps finished by the RK4
fallback, located switches at which Filippov's sliding condition held (both
neighbouring fields pointing into the switching surface; 0: every switch of the
current-limit cycle is a transversal crossing, so there is no sliding motion to take
instead), step tables built at initialization (``prepare_step``) and while stepping
(0: no matrix exponential in any do_step).
``master_us_per_step`` / ``direct_us_per_step``: wall time per macro step of the two loops;
their difference is the master's bookkeeping, the direct loop's rest (beyond the
components' do_step) the wiring.  Both time the stepping only (initialization -
building the drive tables, loading the kernels on the first run - is
``initialization_ms``).  ``*_cpu``: the same from this process's CPU time, which other
processes' load on a shared machine does not inflate; ``load_average`` says how loaded
it was.  Kernel-only timings, old and new kernel sources side by side:
tools/bench/drive_kernel.py.

Usage: python tools/bench/rig_loop.py [--seconds 5] [--scenario PATH]
       [--parameter-set datasheet,identified] [--integrator rk4,exact]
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


DRIVE_TYPES = ("motor_winch", "force_observer")


def build(path, seconds, parameter_set, integrator=None, fused=False):
    from cosim.scenario.builder import build as build_execution
    from cosim.scenario.loader import load
    sc, src = load(path)
    sc.stop = sc.start + seconds
    for spec in sc.components.values():
        if spec.type in DRIVE_TYPES:
            if parameter_set and parameter_set != "scenario":
                spec.parameters["parameter_set"] = parameter_set
            if integrator:
                spec.parameters["integrator"] = integrator
    sc.events = []
    sc.fused = fused
    return build_execution(sc, src)


def drive_kernels(ex):
    """The cosim_drive structs of the scenario's drive components, by name."""
    return {name: e.component._k.ptr.d for name, e in ex.system.entries.items()
            if e.component.description.type_name in DRIVE_TYPES
            and getattr(e.component, "_k", None) is not None}


def outputs(ex) -> dict:
    """Every Real output of every component after the run (to compare two runs)."""
    from cosim.component import VarType
    out = {}
    for name, e in ex.system.entries.items():
        c = e.component
        for v in c.description.outputs:
            if v.type == VarType.REAL:
                out[f"{name}.{v.name}"] = c.get_real([v.vr])[0]
    return out


def run_master(path, seconds, parameter_set, integrator=None, fused=False, profile=False):
    ex = build(path, seconds, parameter_set, integrator, fused)
    wall0 = time.perf_counter()
    ex.initialize()
    init_ms = 1e3 * (time.perf_counter() - wall0)
    fuse_ms = None
    if fused:                             # the fused plan built before the stepping is timed
        from cosim.master.fused import fuse
        t0 = time.perf_counter()
        ex._fused = fuse(ex) or False
        fuse_ms = round(1e3 * (time.perf_counter() - t0), 2)
        if profile and ex._fused:         # time each component's C steps in the executor
            ex._fused.profile()
    tables = {name: d.n_tables for name, d in drive_kernels(ex).items()}
    cpu0 = time.process_time()
    res = ex.run()                        # initialized: the wall time is the stepping's
    cpu = time.process_time() - cpu0
    stats = {}
    for name, d in drive_kernels(ex).items():
        n = max(d.n_steps, 1.0)
        stats[name] = {"switches_per_step": round(d.n_events / n, 2),
                       "pieces_per_step": round(d.n_pieces / n, 1),
                       "rk4_fallback_steps": int(d.n_fallback),
                       "switches_with_sliding_condition": int(d.n_sliding),
                       "tables_built_at_initialization": int(tables[name]),
                       "tables_built_while_stepping": int(d.n_tables - tables[name])}
    fused_state = bool(ex._fused) if fused else None
    extra = {"fused": fused_state, "fused_reason": ex.fused_reason, "outputs": outputs(ex),
             "fuse_ms": fuse_ms}
    if profile and ex._fused:
        spent = ex._fused.component_seconds()
        extra["c_step_us_per_step"] = {n: round(1e6 * s / res.steps, 2) for n, s in spent.items()}
        extra["rest_us_per_step"] = round(1e6 * (res.wall_time - sum(spent.values()))
                                          / res.steps, 2)
    return seconds / res.wall_time, seconds / cpu, res.steps, stats, init_ms, extra


def run_direct(path, seconds, parameter_set, integrator=None):
    ex = build(path, seconds, parameter_set, integrator)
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
    cpu0 = time.process_time()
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
    cpu = time.process_time() - cpu0
    per_step_us = {n: round(1e6 * s / n_steps, 2) for n, s in spent.items()}
    return seconds / wall, seconds / cpu, per_step_us


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run")
    ap.add_argument("--scenario", default=str(ROOT / "scenarios/case1_lookup.yaml"))
    ap.add_argument("--parameter-set", default="datasheet,identified",
                    help="comma list of winch/observer sets (scenario: as in the scenario)")
    ap.add_argument("--integrator", default="rk4,exact",
                    help="comma list of drive integrators: rk4, exact")
    args = ap.parse_args(argv)
    runs = []
    for ps in args.parameter_set.split(","):
        for integ in args.integrator.split(","):
            rtf_master, cpu_master, steps, stats, init_ms, plain = run_master(
                args.scenario, args.seconds, ps, integ)
            rtf_fused, cpu_fused, _, _, _, fz = run_master(
                args.scenario, args.seconds, ps, integ, fused=True)
            prof = run_master(args.scenario, args.seconds, ps, integ, fused=True,
                              profile=True)[5]
            rtf_direct, cpu_direct, per_comp = run_direct(args.scenario, args.seconds, ps,
                                                          integ)
            h = 1e-3
            runs.append({
                "parameter_set": ps, "integrator": integ, "steps": steps,
                "real_time_factor": round(rtf_master, 2),
                "real_time_factor_cpu": round(cpu_master, 2),
                "real_time_factor_direct_loop": round(rtf_direct, 2),
                "real_time_factor_direct_loop_cpu": round(cpu_direct, 2),
                "goal_met": rtf_master >= 200.0,
                "master_us_per_step": round(1e6 * h / rtf_master, 2),
                "master_cpu_us_per_step": round(1e6 * h / cpu_master, 2),
                "fused": fz["fused"], "fused_reason": fz["fused_reason"],
                "fused_equals_master": fz["outputs"] == plain["outputs"],
                "real_time_factor_fused": round(rtf_fused, 2),
                "real_time_factor_fused_cpu": round(cpu_fused, 2),
                "fused_us_per_step": round(1e6 * h / rtf_fused, 2),
                "fused_cpu_us_per_step": round(1e6 * h / cpu_fused, 2),
                "goal_met_fused": rtf_fused >= 200.0,
                "fuse_ms": fz["fuse_ms"],
                "fused_profiled": {k: prof.get(k) for k in ("c_step_us_per_step",
                                                            "rest_us_per_step")},
                "initialization_ms": round(init_ms, 1),
                "direct_us_per_step": round(1e6 * h / rtf_direct, 2),
                "do_step_us_per_step": per_comp,
                "drive_kernel": stats,
            })
    out = {
        "benchmark": "rig_loop", "scenario": os.path.relpath(args.scenario, ROOT),
        "base_step_s": 0.001, "simulated_s": args.seconds, "goal": 200.0,
        "runs": runs,
        "python": platform.python_version(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
