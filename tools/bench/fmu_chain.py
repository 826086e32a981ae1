#!/usr/bin/env python
"""Benchmark: a chain of N C FMUs (fmus/lag), T s at h, stepped by cosim, libcosim and plain fmpy.

lag_0.u = 1 (start value), lag_i.u <- lag_{i-1}.y. Every host does the same work per
macro step: set one input, step, read one output per FMU. Hosts: cosim's master
(Jacobi, Gauss-Seidel), cosim's FmuComponent in a hand-written loop, a plain fmpy
loop (FMU2Slave.setReal/doStep/getReal), libcosim (with a last-value observer, and
without any observer - the reference for the ratios). Prints JSON: microseconds per
FMU-step (best of --repeat) and ratios, and each host's final output (Jacobi hosts
agree with each other, sequential ones with each other).

Usage: python tools/bench/fmu_chain.py [--n 10] [--stop 10] [--step 0.001] [--repeat 3]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from cosim.fmi.build import BUILD_DIR, FMU_SRC, build_fmu  # noqa: E402


def lag_fmu() -> Path:
    path = BUILD_DIR / "lag.fmu"
    if not path.exists():
        build_fmu(FMU_SRC / "lag", BUILD_DIR, 2)
    return path


def run_cosim(path, n, stop, step, algorithm):
    from cosim.fmi import FmuComponent
    from cosim.master import Execution, System
    system = System()
    for i in range(n):
        system.add(f"lag{i}", FmuComponent(path, f"lag{i}", {"u": 1.0} if i == 0 else {}))
    for i in range(1, n):
        system.connect(f"lag{i - 1}.y", f"lag{i}.u")
    ex = Execution(system, algorithm=algorithm, base_step=step, stop=stop)
    final = LastValue(system.component(f"lag{n - 1}"))
    ex.add_observer(final)
    ex.initialize()
    t0 = time.perf_counter()
    result = ex.run()
    wall = time.perf_counter() - t0
    assert result.status == "completed", result.error
    return wall, result.steps, final.y


class LastValue:
    """Observer reading the chain's output when the run stops (before components are freed)."""

    def __init__(self, comp):
        self.comp, self.y = comp, None

    def start(self, execution):
        pass

    def observe(self, t_ns):
        pass

    def stop(self, result):
        self.y = self.comp.get("y")


def run_cosim_plain_loop(path, n, stop, step):
    """cosim's adapter in a hand-written Gauss-Seidel loop (no master)."""
    from cosim.component import VarType
    from cosim.fmi import FmuComponent
    comps = [FmuComponent(path, f"lag{i}", {"u": 1.0} if i == 0 else {}) for i in range(n)]
    md = comps[0].description
    u, y = md.variable("u").vr, md.variable("y").vr
    for c in comps:
        c.setup_experiment(0.0, stop)
        c.enter_initialization_mode()
        c.exit_initialization_mode()
    writers = [c.writer(VarType.REAL, [u]) for c in comps]
    readers = [c.reader(VarType.REAL, [y]) for c in comps]
    steps = int(round(stop / step))
    items = list(zip(comps, writers, readers))
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * step
        val = None
        for c, w, r in items:
            if val is not None:
                w(val)
            c.do_step(t, step)
            val = r()
    wall = time.perf_counter() - t0
    out = comps[-1].get("y")
    for c in comps:
        c.terminate()
        c.free()
    return wall, steps, out


def run_fmpy(path, n, stop, step):
    """A plain fmpy loop: FMU2Slave.setReal / doStep / getReal per FMU and step."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmus = []
    for i in range(n):
        d = extract(str(path))
        f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"lag{i}")
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        if i == 0:
            f.setReal([vr["u"]], [1.0])
        f.exitInitializationMode()
        fmus.append((f, d))
    steps = int(round(stop / step))
    u, y = [vr["u"]], [vr["y"]]
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * step
        val = None
        for f, _ in fmus:
            if val is not None:
                f.setReal(u, val)
            f.doStep(t, step)
            val = f.getReal(y)
    wall = time.perf_counter() - t0
    out = val[0]
    import shutil
    for f, d in fmus:
        f.terminate()
        f.freeInstance()
        shutil.rmtree(d, ignore_errors=True)
    return wall, steps, out


def run_libcosim(path, n, stop, step, observer=True):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from fmpy import read_model_description
    log_output_level(CosimLogLevel.ERROR)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    step_ns = int(round(step * 1e9))
    ex = CosimExecution.from_step_size(step_ns)
    idx = [ex.add_local_slave(CosimLocalSlave(fmu_path=str(path), instance_name=f"lag{i}"))
           for i in range(n)]
    for i in range(1, n):
        ex.connect_real_variables(idx[i - 1], vr["y"], idx[i], vr["u"])
    ex.real_initial_value(idx[0], vr["u"], 1.0)
    if observer:   # reads every variable after each step (to get the final output)
        obs = CosimObserver.create_last_value()
        ex.add_observer(obs)
    steps = int(round(stop / step))
    t0 = time.perf_counter()
    assert ex.simulate_until(steps * step_ns)
    wall = time.perf_counter() - t0
    return wall, steps, obs.last_real_values(idx[-1], [vr["y"]])[0] if observer else None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--n", type=int, default=10, help="FMUs in the chain")
    p.add_argument("--stop", type=float, default=10.0, help="simulated time, s")
    p.add_argument("--step", type=float, default=0.001, help="communication step, s")
    p.add_argument("--repeat", type=int, default=3, help="runs per host (best is reported)")
    p.add_argument("--out", help="also write the JSON here")
    args = p.parse_args(argv)
    path = lag_fmu()
    hosts = {
        "cosim_jacobi": lambda: run_cosim(path, args.n, args.stop, args.step, "jacobi"),
        "cosim_gauss_seidel": lambda: run_cosim(path, args.n, args.stop, args.step, "gauss-seidel"),
        "cosim_adapter_loop": lambda: run_cosim_plain_loop(path, args.n, args.stop, args.step),
        "fmpy_loop": lambda: run_fmpy(path, args.n, args.stop, args.step),
    }
    try:
        import libcosimpy  # noqa: F401
        hosts["libcosim"] = lambda: run_libcosim(path, args.n, args.stop, args.step)
        hosts["libcosim_no_observer"] = lambda: run_libcosim(path, args.n, args.stop, args.step,
                                                             observer=False)
        libcosim_error = None
    except Exception as e:  # noqa: BLE001
        libcosim_error = f"{type(e).__name__}: {e}"
    us, final = {}, {}
    for name, fn in hosts.items():
        best = None
        for _ in range(args.repeat):
            wall, steps, y = fn()
            per = wall / (steps * args.n) * 1e6
            best = per if best is None else min(best, per)
        us[name] = round(best, 3)
        final[name] = y
    ref = us.get("libcosim_no_observer")
    report = {
        "benchmark": "fmu_chain",
        "fmu": "fmus/lag (C, FMI 2.0 CS)",
        "n_fmus": args.n, "stop_s": args.stop, "step_s": args.step,
        "fmu_steps": int(round(args.stop / args.step)) * args.n,
        "us_per_fmu_step": us,
        # the stricter reference: libcosim with no observer at all
        "ratio_to_libcosim": ({k: round(v / ref, 3) for k, v in us.items()} if ref else None),
        "ratio_to_fmpy_loop": {k: round(v / us["fmpy_loop"], 3) for k, v in us.items()},
        "final_output": final,
        "libcosim_error": libcosim_error,
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                    "platform": platform.platform()},
    }
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
