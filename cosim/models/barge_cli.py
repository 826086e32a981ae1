"""CLI plugin for the 3-DOF barge study: ``cosim scale`` (Froude scaling of one value)
and ``cosim analyze frequency`` (frequency response and sampling rate of a vessel).

Bad input raises :class:`cosim.errors.UserError` (the main CLI prints it, exit 2).
"""

from __future__ import annotations

import json

from cosim.cli import number_option
from cosim.errors import UserError
from cosim.scaling import QUANTITIES, SEA_OVER_BASIN, Froude

POSITIVE = number_option(1e-300, 1e300, "a finite number > 0")
SCALE = number_option(*Froude.LIMITS, "a Froude factor in [1e-6, 1e6]")
FINITE = number_option(-1e308, 1e308, "a finite number")


def register(subparsers) -> None:
    p = subparsers.add_parser("scale", help="Froude-scale one value between model and "
                                            "full scale")
    p.add_argument("--scale", type=SCALE, required=True, help="lambda = L_full / L_model")
    p.add_argument("--rho-ratio", type=SCALE, default=SEA_OVER_BASIN,
                   help=f"rho_full / rho_model (default {SEA_OVER_BASIN})")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--quantity", choices=sorted(QUANTITIES), help="named quantity")
    what.add_argument("--unit", help="any SI-based unit, e.g. kN, N.m, kg.m2")
    val = p.add_mutually_exclusive_group(required=True)
    val.add_argument("--full", type=FINITE, help="full-scale value -> model scale")
    val.add_argument("--model", type=FINITE, help="model-scale value -> full scale")
    p.add_argument("--json", action="store_true", help='print {"full", "model", "factor"}')
    p.set_defaults(func=_scale)

    a = subparsers.add_parser("analyze", help="vessel analyses")
    sub = a.add_subparsers(dest="analyze_command", required=True, metavar="COMMAND")
    f = sub.add_parser("frequency", help="DC gain and -3 dB bandwidth of every force -> "
                                         "velocity channel, modes, recommended sampling rate")
    f.add_argument("spec", help="a YAML file with matrices M (or M_rb + M_a), D, G at full "
                                "scale, 'barge_3dof' for MODELS.md section 3, or a scenario "
                                "with a barge_3dof component")
    f.add_argument("--component", help="the scenario's barge_3dof component (if several)")
    f.add_argument("--scale", type=SCALE, default=None, help="analyse at model scale "
                   "1:SCALE (default: the component's scale, else 1 = full scale)")
    f.add_argument("--rho-ratio", type=SCALE, default=None,
                   help=f"rho_full / rho_model (default: the component's, else "
                        f"{SEA_OVER_BASIN})")
    f.add_argument("--safety-factor", type=POSITIVE, default=10.0, help="sampling rate = "
                   "factor x the highest frequency to resolve [Hz] (default 10)")
    f.add_argument("--wave-period", type=POSITIVE, default=None, help="full-scale wave "
                   "period [s] to resolve too (default: the spec's, 7 s for the barge)")
    f.add_argument("--plot", help="write a Bode figure (PNG/PDF/SVG)")
    f.add_argument("--json", action="store_true")
    f.set_defaults(func=_frequency)


def _scale(args) -> int:
    froude = Froude(args.scale, args.rho_ratio)
    unit = QUANTITIES[args.quantity] if args.quantity else args.unit
    try:
        k = froude.factor(unit)
    except ValueError as e:
        raise UserError(str(e), "--unit") from None
    full, model = ((args.full, args.full / k) if args.full is not None
                   else (args.model * k, args.model))
    if args.json:
        print(json.dumps({"full": full, "model": model, "factor": k, "unit": unit}))
    else:
        print(f"full {full:.6g} {unit} = model {model:.6g} {unit} (factor {k:.6g})")
    return 0


def _is_scenario(path: str) -> bool:
    from .frequency import read_yaml
    doc = read_yaml(path)
    return isinstance(doc, dict) and "components" in doc


def _frequency(args) -> int:
    from .frequency import analyze, load_spec
    if args.plot:
        from cosim.analysis.plot import check_plot_path
        check_plot_path(args.plot)
    params = {}
    if args.spec.endswith((".yaml", ".yml")) and _is_scenario(args.spec):
        from .frequency import scenario_vessel
        spec, params = scenario_vessel(args.spec, args.component)
    else:
        spec = load_spec(args.spec)
    scale = args.scale if args.scale is not None else params.get("scale", 1.0)
    rho = (args.rho_ratio if args.rho_ratio is not None
           else params.get("rho_ratio", SEA_OVER_BASIN))
    try:
        froude = Froude(scale, rho)
    except ValueError as e:
        raise UserError(str(e), args.spec) from None
    res = analyze(spec, froude, safety_factor=args.safety_factor,
                  wave_period_full=args.wave_period)
    if args.plot:
        from .frequency import bode_figure
        bode_figure(spec, froude, args.plot)
    if args.json:
        from cosim.analysis.data import jsonable
        print(json.dumps(jsonable(res), indent=2, allow_nan=False))
    else:
        for c in res["channels"]:
            print(f"{c['input']:>2} -> {c['output']:<8} dc_gain {c['dc_gain']:.4g}  "
                  f"bandwidth {c['bandwidth_rad_s']:.4g} rad/s")
        for m in res["modes"]:
            zeta = "-" if m["zeta"] is None else f"{m['zeta']:.4g}"
            print(f"mode {m['kind']:<11} omega_n {m['omega_n_rad_s']:.4g} rad/s  zeta {zeta}")
        print(f"sampling {res['sampling_hz']:.4g} Hz: {res['reasoning']}")
    return 0
