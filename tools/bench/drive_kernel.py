#!/usr/bin/env python
"""Benchmark: the drive kernel alone, on the inputs it gets in a real run; prints JSON.

Runs the scenario (default scenarios/case1_lookup.yaml, datasheet motor, exact
integrator) with the master for ``--seconds``, logging the inputs of every
``motor_winch`` (u, T) and ``force_observer`` (u, f_meas, z_meas) at each ``do_step``.
Then replays those inputs through the kernel's C step function (``cosim_winch_step`` /
``cosim_observer_step``, called through cffi) for the kernel sources of this checkout
and of each ``--against`` git revision (compiled with the same flags into a temporary
library), side by side in one process: thread CPU time per step (best of ``--repeat``
interleaved runs, so other processes' load does not count; it includes the ~0.2 us cffi
call), pieces (exact propagations tried) and limit switches per step, and each
revision's largest deviation of the states from this checkout's (relative to their
range over the run).
The step tables are built before timing (``cosim_drive_prepare`` or, for a revision
without it, by an untimed replay), so the time is the steady per-step cost.

Usage: python tools/bench/drive_kernel.py [--seconds 5] [--scenario PATH] [--against main]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
KERNEL_DIR = "cosim/models/kernels"
STEP = {"motor_winch": "cosim_winch_step", "force_observer": "cosim_observer_step"}
INPUTS = {"motor_winch": ("u", "T"), "force_observer": ("u", "f_meas", "z_meas")}


def record(path, seconds):
    """(components, {name: [inputs per step]}, step [s]) of a master run of the scenario."""
    from cosim.scenario.builder import build
    from cosim.scenario.loader import load
    sc, src = load(path)
    sc.stop = sc.start + seconds
    sc.events = []
    sc.fused = False                      # the inputs are logged from do_step
    ex = build(sc, src)
    ex.initialize()
    comps, logs = {}, {}
    for name, e in ex.system.entries.items():
        c = e.component
        kind = c.description.type_name
        if kind not in STEP:
            continue
        comps[name], logs[name] = c, []

        def wrap(t, dt, c=c, log=logs[name], orig=c.do_step, names=INPUTS[kind]):
            log.append(tuple(getattr(c, n) for n in names))
            orig(t, dt)
        c.do_step = wrap
    inits = {n: _init_args(c) for n, c in comps.items()}
    ex.run()
    return comps, inits, logs, ex.base_ns / 1e9


def _init_args(c):
    """What the component's initialize passed to the kernel (its inputs at t = 0)."""
    from cosim.models.drive import PARAMS_STRUCT
    p = {k: float(getattr(c, k)) for k in PARAMS_STRUCT}
    if c.description.type_name == "motor_winch":
        return p, (c.u, c.T, c.l_start)
    return p, (c.m, c.k1, c.y0, c.x0, c.g, [c.K1, c.K2, c.K3, c.K4], c.omega_o,
               c.u, c.f_meas, c.z_meas, int(c.init_from_measurement), c.l_start)


def library(rev=None):
    """(ffi, lib) of the kernels of this checkout (rev None) or of git revision rev."""
    from cosim.models import kernels
    if rev is None:
        return kernels.load()
    import cffi
    tmp = Path(tempfile.mkdtemp(prefix="drive_kernel_"))
    for name in kernels.SOURCES + kernels.HEADERS:
        res = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{KERNEL_DIR}/{name}"],
                             capture_output=True, text=True)
        if res.returncode == 0:           # a file the revision does not have is skipped
            (tmp / name).write_text(res.stdout)
    target = tmp / "kernels.so"
    kernels._build(kernels.compiler(), target, tmp)
    ffi = cffi.FFI()
    ffi.cdef(kernels._cdef(tmp))
    lib = ffi.dlopen(str(target))
    shutil.rmtree(tmp)                    # the opened library stays mapped
    return ffi, lib


def setup(ffi, lib, kind, init):
    params, args = init
    p = ffi.new("cosim_motor_params *", params)
    if kind == "motor_winch":
        k = ffi.new("cosim_winch *")
        lib.cosim_winch_setup(k, p, 1)
        lib.cosim_winch_init(k, *args)
    else:
        k = ffi.new("cosim_observer *")
        m, k1, y0, x0, g, K, omega_o, u, f_meas, z_meas, from_meas, l_start = args
        lib.cosim_observer_setup(k, p, 1, m, k1, y0, x0, g, K, omega_o)
        lib.cosim_observer_init(k, u, f_meas, z_meas, from_meas, l_start)
    return k


class Replay:
    """One kernel struct of one library, ready to replay the logged inputs."""

    def __init__(self, ffi, lib, kind, init, log, dt):
        self.k = k = setup(ffi, lib, kind, init)
        self.x0, self.log, self.dt = list(k.d.x), log, dt
        self.step = getattr(lib, STEP[kind])
        self.best = float("inf")
        if hasattr(lib, "cosim_drive_prepare"):
            lib.cosim_drive_prepare(ffi.addressof(k[0], "d"), dt)
        else:                              # tables built lazily: an untimed pass first
            self.run()

    def run(self):
        """Replay from the initial state; returns the states after each step."""
        d, step, k, dt = self.k.d, self.step, self.k, self.dt
        d.x = self.x0
        d.n_steps = d.n_events = d.n_pieces = d.n_fallback = 0.0
        if hasattr(d, "n_sliding"):
            d.n_sliding = 0.0
        clock = time.thread_time
        t0 = clock()
        for args in self.log:
            step(k, *args, dt)
        self.best = min(self.best, clock() - t0)

    def stats_and_states(self):
        d, states = self.k.d, []
        n = d.n_steps
        stats = {"us_per_step": round(1e6 * self.best / n, 3),
                 "pieces_per_step": round(d.n_pieces / n, 1),
                 "switches_per_step": round(d.n_events / n, 2),
                 "rk4_fallback_steps": int(d.n_fallback)}
        if hasattr(d, "n_sliding"):        # revisions before the statistic lack it
            stats["switches_with_sliding_condition"] = int(d.n_sliding)
        d.x = self.x0
        for args in self.log:
            self.step(self.k, *args, self.dt)
            states.append(list(d.x))
        return stats, states


def deviation(a, b):
    import numpy as np
    a, b = np.array(a), np.array(b)
    scale = np.maximum(np.abs(b).max(axis=0), 1e-300)
    return float((np.abs(a - b).max(axis=0) / scale).max())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds recorded")
    ap.add_argument("--scenario", default=str(ROOT / "scenarios/case1_lookup.yaml"))
    ap.add_argument("--against", action="append", default=[],
                    help="git revision whose kernel sources to time as well (repeatable)")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    comps, inits, logs, dt = record(args.scenario, args.seconds)
    sources = [("checkout", None)] + [(rev, rev) for rev in args.against]
    libs = {label: library(rev) for label, rev in sources}
    result = {}
    for name, c in comps.items():
        kind = c.description.type_name
        reps = {label: Replay(*libs[label], kind, inits[name], logs[name], dt)
                for label, _ in sources}
        for _ in range(args.repeat):       # interleaved: the same load for every source
            for r in reps.values():
                r.run()
        per, ours = {}, None
        for label, _ in sources:
            stats, states = reps[label].stats_and_states()
            if label == "checkout":
                ours = states
            else:
                stats["max_rel_state_deviation_from_checkout"] = float(
                    f"{deviation(states, ours):.3g}")
            per[label] = stats
        if args.against:
            base = per[args.against[0]]["us_per_step"]
            per["speedup_vs_" + args.against[0]] = round(base / per["checkout"]["us_per_step"], 2)
        result[name] = {"type": kind, **per}
    out = {"benchmark": "drive_kernel", "scenario": os.path.relpath(args.scenario, ROOT),
           "steps": len(next(iter(logs.values()))), "step_s": dt,
           "clock": "thread CPU time, best of %d" % args.repeat, "components": result}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
