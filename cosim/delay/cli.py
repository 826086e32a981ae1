"""``cosim bench actuator SCENARIO``: the actuator benchmark (:func:`cosim.analysis.actuator.benchmark`).

Exit status: the scenario run's (0 completed, 1 an expectation failed, 3/4/5 as for
``cosim run``), 2 bad input.
"""

from __future__ import annotations

import json
import sys


def cmd_bench(args) -> int:
    from ..analysis.actuator import benchmark
    r = benchmark(args.scenario, args.ref, args.meas, args.output, args.settle,
                  plot=not args.no_plot, disturbance_hz=args.disturbance)
    if "freqs_hz" not in r:
        print(f"{r['scenario']}: the run stopped ({r['status']}: {r['error']}); "
              f"not analysed, see {r['output']}", file=sys.stderr)
        return r["exit_code"]
    if args.json:
        print(json.dumps({k: v for k, v in r.items()}, indent=2, default=str))
    else:
        fit = r["lag_delay_fit"]
        print(f"{r['meas']} / {r['ref']}: {len(r['freqs_hz'])} frequencies, "
              f"{r['periods_used']} periods")
        print("  f [Hz]   ratio   phase [deg]  coherence")
        for f, a, p, c in zip(r["freqs_hz"], r["amplitude_ratio"], r["phase_deg"],
                              r["coherence"]):
            print(f"  {f:6.3f}  {a:6.4f}  {p:10.3f}  {c:9.4f}")
        print(f"delay (cross-correlation) {r['delay_xcorr_s'] * 1e3:.2f} ms; fit: K "
              f"{fit['K']:.4f}, lag {fit['T'] * 1e3:.2f} ms, delay {fit['tau'] * 1e3:.2f} ms")
        for d in r["disturbance"]:
            print(f"disturbance at {d['freq_hz']:.4g} Hz: {d['meas_amplitude']:.4g} "
                  f"(amplitude of {r['meas']})")
    return r["exit_code"]


def register(subparsers) -> None:
    from ..cli import SECONDS, number_option
    b = subparsers.add_parser("bench", help="qualification benchmarks: 'cosim bench actuator "
                                            "SCENARIO' (frequency response, delay)")
    b.add_argument("kind", choices=["actuator"], help="the benchmark")
    b.add_argument("scenario", help="scenario whose reference is a multisine component")
    b.add_argument("--ref", default="ref.y", help="reference signal (default ref.y)")
    b.add_argument("--meas", default="ring.f_meas",
                   help="measured signal (default ring.f_meas)")
    b.add_argument("--settle", type=SECONDS, default=2.0,
                   help="s skipped at the start (default 2)")
    b.add_argument("--disturbance", type=number_option(1e-6, 1e6, "a frequency in Hz"),
                   action="append", default=[], metavar="HZ",
                   help="frequency of a known disturbance (the heave motion), repeatable")
    b.add_argument("-o", "--output", help="output directory (default results/<name>)")
    b.add_argument("--no-plot", action="store_true", help="no Bode figure")
    b.add_argument("--json", action="store_true", help="print the result as JSON")
    b.set_defaults(func=cmd_bench)
