"""CLI plugin: ``cosim mooring table`` (the hysteretic table from the dynamic line)."""

from __future__ import annotations

import json

from cosim.errors import UserError


def register(subparsers) -> None:
    p = subparsers.add_parser("mooring", help="mooring line tools")
    sub = p.add_subparsers(dest="mooring_command", required=True, metavar="COMMAND")
    t = sub.add_parser("table", help="run moordyn_mooring over a sinusoidal heave and write "
                                     "the hysteretic table lookup_mooring reads")
    t.add_argument("line_file", help="MoorDyn v2 line file (full scale)")
    t.add_argument("-o", "--output", required=True, help="CSV to write")
    t.add_argument("--amplitude", type=float, default=0.057, help="heave amplitude, model "
                   "scale [m] (default 0.057)")
    t.add_argument("--period", type=float, default=1.55, help="heave period, model scale [s] "
                   "(default 1.55)")
    t.add_argument("--scale", type=float, default=70.0, help="Froude scale (default 70)")
    t.add_argument("--rho-ratio", type=float, default=1.025)
    t.add_argument("--grid", type=int, default=41, help="heave points (default 41)")
    t.add_argument("--periods", type=int, default=4, help="periods run, the last is "
                   "tabulated (default 4)")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=_table)


def _table(args) -> int:
    from .mooring_table import write_table
    try:
        path = write_table(args.output, args.line_file, args.amplitude, args.period,
                           args.scale, args.rho_ratio, n_grid=args.grid,
                           periods=args.periods)
    except ValueError as e:
        raise UserError(str(e), "cosim mooring table") from None
    except OSError as e:
        raise UserError(f"cannot write {args.output}: {e.strerror}", "--output") from None
    if args.json:
        print(json.dumps({"table": str(path), "line_file": args.line_file}))
    else:
        print(f"table     {path}")
    return 0
