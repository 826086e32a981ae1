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
time / wall time; overhead = case / bare - 1.  Prints JSON.

    python tools/bench/mooring.py [--seconds 60] [--repeat 5] [--scales 70,1]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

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
        t0 = time.perf_counter()
        z0 = 0.0
        for k in range(n):
            t = k * dt
            z1 = _heave_full(t + dt)
            x = [c for (px, py, pz) in pts for c in (px, py, pz + z0)]
            v = [c for _ in pts for c in (0.0, 0.0, (z1 - z0) / dt)]
            moordyn.Step(md, x, v, t, dt)
            z0 = z1
        wall = time.perf_counter() - t0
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
    t0 = time.perf_counter()
    for k in range(n):
        t = k * DT
        c.heave = _heave_full((t + DT) * f.time) / f.length
        c.do_step(t, DT)
    wall = time.perf_counter() - t0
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
    t0 = time.perf_counter()
    ex.run()
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated model time")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--scales", default="70,1")
    args = ap.parse_args(argv)
    n = int(round(args.seconds / DT))
    out = {"bench": "mooring", "lines": 8, "segments": 20, "coupling_hz": 1 / DT,
           "simulated_s": args.seconds, "python": platform.python_version(),
           "cpu_count": os.cpu_count(), "cases": {}}
    for scale in (float(s) for s in args.scales.split(",")):
        best = {}
        for _ in range(args.repeat):       # interleaved, so load drifts hit all cases
            for name, fn in (("bare", bare), ("component", component), ("master", master)):
                best[name] = min(best.get(name, math.inf), fn(scale, n))
        out["cases"][f"scale_{scale:g}"] = {
            "full_scale_step_s": round(DT * Froude(scale).time, 5),
            **{f"{k}_wall_s": round(v, 4) for k, v in best.items()},
            **{f"{k}_real_time_factor": round(args.seconds / v, 1) for k, v in best.items()},
            "component_overhead_pct": round(100 * (best["component"] / best["bare"] - 1), 1),
            "master_overhead_pct": round(100 * (best["master"] / best["bare"] - 1), 1),
        }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
