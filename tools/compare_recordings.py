#!/usr/bin/env python
"""Compare the recordings of two result directories; prints JSON.

Per signal common to both: the max and RMS absolute difference over the common time
rows (rows matched on time), and whether the two are bit-identical.  Used to state how
far a change moves a scenario's answers, e.g. against an older revision:

    git worktree add /tmp/old REV
    PYTHONPATH=/tmp/old cosim run scenarios/case1_lookup.yaml -o /tmp/a --no-plot
    cosim run scenarios/case1_lookup.yaml -o /tmp/b --no-plot
    python tools/compare_recordings.py /tmp/a /tmp/b

Usage: python tools/compare_recordings.py DIR_A DIR_B [--signal S ...]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def read(directory: Path):
    import pandas as pd
    for name in ("recording.parquet", "recording.csv"):
        p = directory / name
        if p.exists():
            return pd.read_parquet(p) if p.suffix == ".parquet" else pd.read_csv(p)
    raise SystemExit(f"error: {directory}: no recording.parquet or recording.csv")


def compare(a, b, signals=None) -> dict:
    import numpy as np
    m = a.merge(b, on="time", suffixes=("_a", "_b"))
    cols = [c for c in a.columns if c != "time" and c in b.columns]
    if signals:
        cols = [c for c in cols if c in signals]
    out = {}
    for c in cols:
        x, y = m[c + "_a"].to_numpy(float), m[c + "_b"].to_numpy(float)
        d = np.abs(x - y)
        out[c] = {"max_abs": float(np.nanmax(d)) if len(d) else 0.0,
                  "rms": float(np.sqrt(np.nanmean(d * d))) if len(d) else 0.0,
                  "identical": bool(np.array_equal(x, y, equal_nan=True))}
    return {"rows_a": len(a), "rows_b": len(b), "rows_compared": len(m), "signals": out}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--signal", action="append")
    args = ap.parse_args(argv)
    res = compare(read(args.a), read(args.b), args.signal)
    res.update(a=str(args.a), b=str(args.b))
    json.dump(res, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
