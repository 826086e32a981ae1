"""Mooring benchmark: 8 lines x 20 segments (scenarios/mooring/fpso_spread8.txt) coupled
at 100 Hz, cosim against MoorDyn called alone in a loop, side by side in one run.

Cases, each over the same simulated time and heave (4 m / 13 s full scale), best of
``--repeat`` interleaved runs:

* ``bare``: ``moordyn.Step`` in a plain Python loop (the floor; MoorDyn prints its
  progress line per step to the console, here sent to /dev/null for the whole loop);
* ``component``: ``moordyn_mooring.do_step`` alone (fd redirection per call, scaling,
  outputs);
* ``master``: a Gauss-Seidel :class:`cosim.master.Execution` with ``wave_sine`` feeding
  the mooring, no recorder.

For ``--scale 70`` (the basin: 100 Hz model-scale coupling, full-scale steps of
0.084 s) and ``--scale 1`` (100 Hz at full scale).  Real-time factor = simulated model
time / wall time; overhead = case / bare - 1, from wall time and from the thread's CPU
time (``*_cpu_pct``: other processes' load does not count); ``python_us_per_step`` =
(component - bare) CPU time per step.  ``--against REV`` (repeatable) also times the
cosim of git revision REV (``git archive`` into a temporary folder) against the same
bare loop: every source then runs in its own worker process, one repetition each in
turn, so load drifts hit them alike.  Prints JSON.

    python tools/bench/mooring.py [--seconds 60] [--repeat 5] [--scales 70,1] [--against main]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, os.environ.get("COSIM_BENCH_SRC", str(ROOT)))   # the cosim to time

from cosim import registry  # noqa: E402
from cosim.master import Execution, System  # noqa: E402
from cosim.models import linefile  # noqa: E402
from cosim.scaling import Froude  # noqa: E402

SPREAD = ROOT / "scenarios" / "mooring" / "fpso_spread8.txt"
DT = 0.01                       # coupling step [s], model-scale time
AMP_FULL, PERIOD_FULL = 4.0, 13.0


def _heave_full(t_full):
    return AMP_FULL * math.sin(2 * math.pi * t_full / PERIOD_FULL)


def bare(scale: float, n: int) -> float:
    import moordyn

    f = Froude(scale)
    pts = linefile.read(SPREAD).fairleads
    dt = DT * f.time
    tmp = tempfile.mkdtemp(prefix="bench-moordyn-")   # MoorDyn writes <name>.out there
    src = shutil.copy(SPREAD, tmp)
    devnull = os.open(os.devnull, os.O_WRONLY)
    saved = os.dup(1), os.dup(2)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    try:
        md = moordyn.Create(src)
        moordyn.Init(md, [c for p in pts for c in p], [0.0] * 3 * len(pts))
        t0, c0 = time.perf_counter(), time.thread_time()
        z0 = 0.0
        for k in range(n):
            t = k * dt
            z1 = _heave_full(t + dt)
            x = [c for (px, py, pz) in pts for c in (px, py, pz + z0)]
            v = [c for _ in pts for c in (0.0, 0.0, (z1 - z0) / dt)]
            moordyn.Step(md, x, v, t, dt)
            z0 = z1
        wall = time.perf_counter() - t0, time.thread_time() - c0
        moordyn.Close(md)
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)
        shutil.rmtree(tmp, ignore_errors=True)
    return wall


def component(scale: float, n: int) -> float:
    f = Froude(scale)
    c = registry.create("moordyn_mooring", "m", {"file": str(SPREAD), "scale": scale})
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    t0, c0 = time.perf_counter(), time.thread_time()
    for k in range(n):
        t = k * DT
        c.heave = _heave_full((t + DT) * f.time) / f.length
        c.do_step(t, DT)
    wall = time.perf_counter() - t0, time.thread_time() - c0
    c.free()
    return wall


def master(scale: float, n: int) -> float:
    f = Froude(scale)
    s = System()
    s.add("wave", registry.create("wave_sine", "wave", {
        "amplitude": AMP_FULL / f.length, "period": PERIOD_FULL / f.time, "bias": 0.0}))
    s.add("mooring", registry.create("moordyn_mooring", "mooring",
                                     {"file": str(SPREAD), "scale": scale}))
    s.connect("wave.heave", "mooring.heave")
    ex = Execution(s, "gauss-seidel", base_step=DT, stop=n * DT, order=["wave", "mooring"])
    ex.initialize()
    t0, c0 = time.perf_counter(), time.thread_time()
    ex.run()
    return time.perf_counter() - t0, time.thread_time() - c0


CASES = (("bare", bare), ("component", component), ("master", master))


def once(scales, n) -> dict:
    """One repetition of every case: {scale: {case: (wall, cpu)}}."""
    return {scale: {name: fn(scale, n) for name, fn in CASES} for scale in scales}


def worker(src, scales, seconds) -> dict:
    """:func:`once` in a fresh process timing the cosim in folder ``src``."""
    env = {**os.environ, "COSIM_BENCH_SRC": str(src)}
    env.pop("PYTHONPATH", None)
    out = subprocess.run([sys.executable, __file__, "--worker", "--seconds", str(seconds),
                          "--scales", ",".join(f"{s:g}" for s in scales)], env=env,
                         cwd=tempfile.gettempdir(), check=True, capture_output=True,
                         text=True).stdout
    return {float(k): v for k, v in json.loads(out).items()}


def summary(best, seconds, n) -> dict:
    """The JSON entry of one scale from the best (wall, cpu) per case."""
    wall = {k: v[0] for k, v in best.items()}
    cpu = {k: v[1] for k, v in best.items()}
    return {
        **{f"{k}_wall_s": round(v, 4) for k, v in wall.items()},
        **{f"{k}_real_time_factor": round(seconds / v, 1) for k, v in wall.items()},
        "component_overhead_pct": round(100 * (wall["component"] / wall["bare"] - 1), 1),
        "master_overhead_pct": round(100 * (wall["master"] / wall["bare"] - 1), 1),
        "component_overhead_cpu_pct": round(100 * (cpu["component"] / cpu["bare"] - 1), 1),
        "master_overhead_cpu_pct": round(100 * (cpu["master"] / cpu["bare"] - 1), 1),
        "bare_us_per_step": round(1e6 * cpu["bare"] / n, 2),
        "python_us_per_step": round(1e6 * (cpu["component"] - cpu["bare"]) / n, 2),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated model time")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--scales", default="70,1")
    ap.add_argument("--against", action="append", default=[],
                    help="git revision whose cosim to time as well (repeatable)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    n = int(round(args.seconds / DT))
    scales = [float(s) for s in args.scales.split(",")]
    if args.worker:
        print(json.dumps(once(scales, n)))
        return 0
    out = {"bench": "mooring", "lines": 8, "segments": 20, "coupling_hz": 1 / DT,
           "simulated_s": args.seconds, "python": platform.python_version(),
           "cpu_count": os.cpu_count(), "clock": f"best of {args.repeat}", "cases": {}}
    tmp = tempfile.mkdtemp(prefix="bench-mooring-src-")
    try:
        sources = {"checkout": ROOT}
        for rev in args.against:
            dest = Path(tmp) / rev.replace("/", "_")
            dest.mkdir()
            tar = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "cosim"],
                                 check=True, capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(dest)], input=tar, check=True)
            sources[rev] = dest
        best = {src: {s: {} for s in scales} for src in sources}
        for _ in range(args.repeat):       # interleaved, so load drifts hit all cases
            for src, path in sources.items():
                rep = worker(path, scales, args.seconds) if args.against else once(scales, n)
                for s, cases in rep.items():
                    for name, (wall, cpu) in cases.items():
                        w0, c0 = best[src][s].get(name, (math.inf, math.inf))
                        best[src][s][name] = (min(w0, wall), min(c0, cpu))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for s in scales:
        key = f"scale_{s:g}"
        out["cases"][key] = {"full_scale_step_s": round(DT * Froude(s).time, 5),
                             **summary(best["checkout"][s], args.seconds, n)}
        for rev in args.against:
            out["cases"][key][rev] = summary(best[rev][s], args.seconds, n)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
