#!/usr/bin/env python
"""Accuracy of the drive integrators in a whole scenario, against a fine reference.

Runs a scenario three ways - the winch's and observer's ``integrator`` ``exact`` (the
default), ``rk4`` at the scenario's ``max_substep`` (the former Python path, which the C
kernel reproduces bit for bit), and the reference: ``rk4`` with ``max_substep`` =
``--fine`` (default 1 us, 40 times finer than the datasheet default) - and prints, per
recorded signal, the max and RMS deviation of each from the reference as JSON.

Usage: python tools/bench/drive_accuracy.py [scenarios/case1_lookup.yaml ...] [--fine 1e-6]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DRIVE_TYPES = ("motor_winch", "force_observer")


def run(path, integrator, max_substep=None):
    from cosim.observers import MemoryRecorder
    from cosim.scenario.builder import build
    from cosim.scenario.loader import load
    sc, src = load(path)
    for spec in sc.components.values():
        if spec.type in DRIVE_TYPES:
            spec.parameters["integrator"] = integrator
            if max_substep:
                spec.parameters["max_substep"] = max_substep
    ex = build(sc, src)
    names = list(sc.record.variables) if sc.record and sc.record.variables else None
    rec = MemoryRecorder(names)
    ex.add_observer(rec)
    ex.run()
    return rec.frame()


def deviation(df, ref):
    out = {}
    for col in ref.columns:
        if col == "time" or ref[col].dtype.kind not in "fi":
            continue
        a, b = ref[col].to_numpy(float), df[col].to_numpy(float)
        if a.max() == a.min():
            continue
        d = b - a
        out[col] = {"max": float(abs(d).max()), "rms": float(math.sqrt((d * d).mean()))}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenarios", nargs="*",
                    default=[str(ROOT / "scenarios/case1_lookup.yaml"),
                             str(ROOT / "scenarios/case2_mass.yaml")])
    ap.add_argument("--fine", type=float, default=1e-6, help="reference RK4 substep [s]")
    args = ap.parse_args(argv)
    result = {"benchmark": "drive_accuracy", "reference": f"rk4, max_substep {args.fine}",
              "scenarios": {}}
    for path in args.scenarios:
        ref = run(path, "rk4", args.fine)
        result["scenarios"][Path(path).name] = {
            integ: deviation(run(path, integ), ref) for integ in ("exact", "rk4")}
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
