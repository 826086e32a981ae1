"""CLI plugin: ``cosim sweep SWEEP.yaml -o DIR`` and ``cosim sweep report DIR``.

Exit status of a sweep: 0 every case completed and none failed a bound, 1 some case
failed, timed out, raised or failed a bound, 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..errors import UserError


class CampaignProgress:
    """Counts and ETA: a bar on a terminal, else one line per finished case."""

    def __init__(self, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty()
        self.t0 = time.monotonic()
        self.first = None

    def __call__(self, done: int, total: int, result: dict) -> None:
        now = time.monotonic()
        if self.first is None:
            self.first = (done - 1, self.t0)
        n0, t0 = self.first
        rate = (done - n0) / max(now - t0, 1e-9)
        eta = (total - done) / rate if rate > 0 else float("nan")
        text = (f"[{done}/{total}] {result['case']} {result['status']}"
                f" ({result.get('wall_time', float('nan')):.1f} s)  eta {eta:.0f} s")
        if self.tty:
            n = int(30 * done / total)
            self.stream.write(f"\r[{'#' * n}{' ' * (30 - n)}] {text[:70]:70}")
            if done == total:
                self.stream.write("\n")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def _positive_int(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return v


def cmd_sweep(args) -> int:
    if args.sweep == "report":
        if not args.target:
            raise UserError("usage: cosim sweep report DIR")
        from .report import report
        print(report(args.target, args.output))
        return 0
    if args.target:
        raise UserError(f"unexpected argument {args.target} (cosim sweep SWEEP.yaml -o DIR)")
    if args.workers and args.scheduler:
        raise UserError("give --workers (a local cluster) or --scheduler, not both")
    from .cases import load
    from .engine import run_sweep
    campaign = load(args.sweep)
    out = Path(args.output or Path("results") / campaign.name)
    s = run_sweep(campaign, out, workers=args.workers, scheduler=args.scheduler,
                  retry_failed=args.retry_failed, on_result=CampaignProgress())
    st = s["status"]
    print(f"sweep     {s['sweep']}  ({s['cases']} cases: {s['run']} run, {s['skipped']} "
          f"already done)  in {s['wall_time']:.3g} s")
    print("status    " + ", ".join(f"{v} {k}" for k, v in sorted(st.items())))
    print(f"passed    {s['passed']} of {s['cases']}")
    print(f"catalog   {s['catalog']}")
    from .catalog import read_catalog
    df, _ = read_catalog(out)
    bad = (df["status"] != "completed").any() or (df["passed"] == False).any()  # noqa: E712
    return 1 if bad else 0


def register(subparsers) -> None:
    s = subparsers.add_parser("sweep", help="run a sweep (campaign) of a scenario on Dask; "
                                            "'cosim sweep report DIR' for its figures")
    s.add_argument("sweep", help="the sweep file, or 'report'")
    s.add_argument("target", nargs="?", help="with report: the sweep's output directory")
    s.add_argument("-o", "--output", help="output directory (default results/<name>; with "
                                          "report: where the figures go, default DIR/report)")
    s.add_argument("--workers", type=_positive_int, metavar="N",
                   help="local worker processes (default: the CPU count)")
    s.add_argument("--scheduler", metavar="ADDR",
                   help="an existing Dask scheduler, e.g. tcp://127.0.0.1:8786")
    s.add_argument("--retry-failed", action="store_true",
                   help="run again the cases that did not complete (default: only new ones)")
    s.set_defaults(func=cmd_sweep)
