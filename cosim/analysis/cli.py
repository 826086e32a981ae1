"""CLI plugin: ``cosim identify {p1z,motor}``, ``cosim calibrate force-ring``,
``cosim tune {lqr-pid,observer,controller}``.

:func:`register` adds the subcommands to the main parser's subparsers; each
handler takes the parsed ``args`` and returns the exit status. Bad input raises
:class:`cosim.errors.UserError` (the main CLI prints it and exits 2).
:func:`main` runs the plugin alone (for tests and ``python -m cosim.analysis.cli``).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from cosim.cli import COUNT, SECONDS, number_option
from cosim.errors import UserError

PERCENT = number_option(0.0, 1e6, "a percentage >= 0")
FRACTION = number_option(0.0, 1.0, "a fraction in [0, 1]")
NONNEGATIVE = number_option(0.0, 1e300, "a finite number >= 0")


def _floats(text: str, name: str, n: int | None = None) -> list[float]:
    try:
        vals = [float(x) for x in text.replace(";", ",").split(",") if x.strip()]
    except ValueError:
        raise UserError(f"expected comma-separated numbers, got {text!r}", name) from None
    if n is not None and len(vals) != n:
        raise UserError(f"expected {n} comma-separated numbers, got {len(vals)}", name)
    if not np.all(np.isfinite(vals)):
        raise UserError(f"expected finite numbers, got {text!r}", name)
    return vals


def _assignments(text: str, name: str) -> dict:
    """'kp=11,ki=3' -> {'kp': 11.0, 'ki': 3.0}."""
    out = {}
    for part in text.split(","):
        if not part.strip():
            continue
        key, sep, val = part.partition("=")
        try:
            if not sep or not key.strip():
                raise ValueError
            out[key.strip()] = float(val)
            if not np.isfinite(out[key.strip()]):
                raise ValueError
        except ValueError:
            raise UserError(f"expected NAME=NUMBER, got {part.strip()!r}", name) from None
    return out


def _check_outputs(args, *options: str) -> None:
    """Before any computation: the files of --plot (a supported image format) and of
    ``options`` (e.g. --out) can be written - a long run must not end in a traceback."""
    from cosim.analysis.data import check_output_path
    if getattr(args, "plot", None):
        from cosim.analysis.plot import check_plot_path
        check_plot_path(args.plot)
    for opt in options:
        path = getattr(args, opt.lstrip("-").replace("-", "_"), None)
        if path:
            check_output_path(path, opt)


def _positive(value: float, name: str) -> float:
    if not value > 0 or not np.isfinite(value):
        raise UserError(f"must be a finite number > 0, got {value}", name)
    return value


def _print_json(obj) -> None:
    """Strict JSON: numpy scalars as numbers, inf/nan as null."""
    from cosim.analysis.data import jsonable
    print(json.dumps(jsonable(obj), indent=2, allow_nan=False))


def _complex_pairs(text: str, name: str) -> list[complex]:
    """'-10,-20+5j,-20-5j' -> complex poles (1/s)."""
    out = []
    for part in text.split(","):
        part = part.strip().replace(" ", "").replace("i", "j")
        if not part:
            continue
        try:
            out.append(complex(part))
            if not np.isfinite(out[-1]):
                raise ValueError
        except ValueError:
            raise UserError(f"not a number or complex pole: {part!r}", name) from None
    return out


# identify -------------------------------------------------------------------
def _identify_p1z(args) -> int:
    from cosim.analysis import p1z
    _check_outputs(args)
    res = p1z.fit_file(args.data, time_col=args.time_col, u_col=args.input_col,
                       y_col=args.output_col, hold=args.hold, plot=args.plot)
    if args.json:
        _print_json(res.as_json())
    else:
        print(f"one pole one zero: w0/u_ai = Kp (1 + Tz s)/(1 + Tp1 s)  [{args.data}]")
        for k in ("Kp", "Tz", "Tp1"):
            print(f"  {k:4s} = {getattr(res, k):.6g} +- {res.std[k]:.2g}")
        print(f"  fit (validation, 2nd half)     = {res.fit_percent:.2f} %")
        print(f"  fit (identification, 1st half) = {res.fit_percent_identification:.2f} %")
        if args.plot:
            print(f"  plot: {args.plot}")
    return 0


def _identify_motor(args) -> int:
    from cosim.analysis import motor
    _check_outputs(args)
    _positive(args.shaft_ratio, "--shaft-ratio")
    target = None
    if args.target_model:
        target = _floats(args.target_model, "--target-model", 3)
        if not all(np.isfinite(target)) or target[0] == 0 or not target[2] > 0:
            raise UserError(f"expected KP,TZ,TP1 with KP != 0 and TP1 > 0 s (finite), got "
                            f"{args.target_model!r}", "--target-model")
    input_scale = (motor.speed_scale(args.input_unit, "--input-unit") if args.input_unit
                   else motor.speed_scale(args.speed_unit))
    fixed = motor.parse_assignments(args.fixed, "--fixed") if args.fixed else {}
    free = [s.strip() for s in args.free.split(",") if s.strip()] if args.free else None
    start = motor.parse_assignments(args.start, "--start") if args.start else None
    res = motor.identify_file(args.data, time_col=args.time_col, w0_col=args.input_col,
                              w_col=args.speed_col, i_col=args.current_col,
                              free=free, fixed=fixed, start=start,
                              speed_scale=motor.speed_scale(args.speed_unit),
                              input_scale=input_scale / args.shaft_ratio,
                              hold=args.hold, plot=args.plot, target=target)
    if args.json:
        _print_json(res.as_json())
    else:
        print(f"grey-box DC motor + speed loop  [{args.data}]")
        for k, v in res.parameters.items():
            sd = res.std.get(k)
            tag = f"+- {sd:.2g}" if sd is not None else "(fixed)"
            print(f"  {k:4s} = {v:.6g} {tag}")
        for k, v in res.fit_percent.items():
            print(f"  fit {k}: {v:.2f} %")
        if args.plot:
            print(f"  plot: {args.plot}")
    return 0


# calibrate ------------------------------------------------------------------
def _calibrate_force_ring(args) -> int:
    from cosim.analysis import calibration
    _check_outputs(args)
    cal = calibration.calibrate_file(args.data, u_col=args.voltage_col,
                                     f_col=args.force_col, plot=args.plot)
    if args.json:
        _print_json(cal.as_json())
    else:
        print(f"force ring: f = slope U + intercept  [{args.data}, {cal.n} points]")
        print(f"  slope     = {cal.slope:.6g} +- {cal.slope_std:.2g} "
              f"({args.force_col} per {args.voltage_col})")
        print(f"  intercept = {cal.intercept:.6g} +- {cal.intercept_std:.2g}")
        print(f"  R^2       = {cal.r2:.6f}, rms residual {cal.rms_residual:.4g}")
        if args.plot:
            print(f"  plot: {args.plot}")
    return 0


# tune -----------------------------------------------------------------------
def _tune_lqr_pid(args) -> int:
    from cosim.analysis import lqr_pid, motor_params
    _check_outputs(args)
    params = motor_params.load_motor(args.motor)
    q = _floats(args.q, "--q", 3)
    if not args.load_inertia >= 0 or not np.isfinite(args.load_inertia):
        raise UserError(f"must be >= 0 kg.m2, got {args.load_inertia}", "--load-inertia")
    res = lqr_pid.design(params, q=q, r=float(args.r), load_inertia=args.load_inertia)
    if args.plot:
        lqr_pid.plot_step(args.plot, params, res, load_inertia=args.load_inertia)
    if args.json:
        _print_json(res.as_json())
    else:
        a, b, c = res.abc
        print(f"LQR-PID speed loop, motor '{args.motor}', Q = diag{tuple(q)}, R = {args.r}")
        print(f"  w/u_a = {c:.6g} / (s^2 + {a:.6g} s + {b:.6g})")
        print(f"  ki = {res.ki:.6g} V/rad, kp = {res.kp:.6g} V.s/rad, kd = {res.kd:.6g} V.s2/rad")
        print("  closed-loop poles: " + ", ".join(f"{p:.5g}" for p in res.poles))
        print(f"  Riccati residual (relative) = {res.riccati_residual:.2e}")
    return 0


def _tune_observer(args) -> int:
    from cosim.analysis import observer
    _check_outputs(args, "--out")
    model = observer.rig_model(case=args.case, motor=args.motor, params_file=args.params,
                               drive_kp=args.drive_kp, drive_ki=args.drive_ki, k1=args.k1,
                               r=args.radius)
    if args.method == "poles":
        poles = _complex_pairs(args.poles, "--poles") if args.poles else None
        if poles is None:
            _positive(args.omega, "--omega")
        res = observer.place(model, poles=poles, omega=args.omega, move=args.move)
    else:
        if args.measurement_noise is None:
            _positive(args.noise_std, "--noise-std")
            _positive(args.sample_time, "--sample-time")
        if args.process_noise is None and not args.force_drift >= 0:
            raise UserError(f"must be >= 0 N^2/s, got {args.force_drift}", "--force-drift")
        V = (float(args.measurement_noise) if args.measurement_noise is not None
             else args.noise_std ** 2 * args.sample_time)
        W = (_floats(args.process_noise, "--process-noise", 4) if args.process_noise
             else [0.0, args.force_drift / model.kT ** 2, 0.0, 0.0])
        res = observer.kalman(model, process_noise=W, measurement_noise=V)
    if args.out:
        observer.write_gains(args.out, res)
    if args.plot:
        observer.plot_estimate(args.plot, model, res)
    if args.json:
        _print_json(res.as_json())
    else:
        print(f"force observer gains ({res.method}), case {args.case}, motor '{args.motor}', "
              f"states {', '.join(model.states)}")
        print("  K1..K4 = " + ", ".join(f"{g:.6g}" for g in res.gains)
              + "   [rad/(N.s), rad/(N.s), rad/(N.s2), A/(N.s)]")
        print("  observer poles: " + ", ".join(f"{p:.5g}" for p in np.sort_complex(res.poles)))
        print("  plant poles:    " + ", ".join(f"{p:.5g}" for p in
                                              np.sort_complex(res.plant_poles)))
        if res.riccati_residual is not None:
            print(f"  Riccati residual (relative) = {res.riccati_residual:.2e}")
    return 0


def _tune_controller(args) -> int:
    from cosim.analysis import tuning
    _check_outputs(args, "--out")
    res = tuning.tune_file(args.scenario, objective=args.objective,
                           overshoot_max=args.overshoot, budget=args.budget,
                           method=args.method, controller=args.controller,
                           signal=args.signal, reference=args.reference,
                           window=_floats(args.window, "--window", 2) if args.window else None,
                           stop=args.stop, out=args.out, plot=args.plot, seed=args.seed,
                           gains=[g.strip() for g in args.gains.split(",") if g.strip()]
                           if args.gains else None, max_saturation=args.max_saturation,
                           start=_assignments(args.start, "--start") if args.start else None,
                           workers=args.workers, scheduler=args.scheduler)
    if args.json:
        _print_json(res.as_json())
    else:
        print(tuning.format_report(res))
    return 0


def register(subparsers) -> None:
    """Add ``identify``, ``calibrate`` and ``tune`` to ``subparsers``."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print the result as JSON")
    common.add_argument("--plot", metavar="FILE.png", help="write a measured-vs-model figure")

    p = subparsers.add_parser("identify", help="identify models from measured data")
    sub = p.add_subparsers(dest="what", metavar="{p1z,motor}")
    sub.required = True
    q = sub.add_parser("p1z", parents=[common],
                       help="one-pole-one-zero model, analog voltage -> target speed")
    q.add_argument("data", metavar="DATA.csv")
    q.add_argument("--time-col", default="time", help="time column [s] (default time)")
    q.add_argument("--input-col", default="u_ai", help="input column [V] (default u_ai)")
    q.add_argument("--output-col", default="w0", help="target speed column (default w0)")
    q.add_argument("--hold", choices=["zoh", "zoh-prior", "foh"], default="zoh",
                   help="input between samples: sample k held until the next (zoh, default), "
                        "held since the previous sample (zoh-prior: a cosim recording of "
                        "the input) or linear (foh)")
    q.set_defaults(func=_identify_p1z)

    q = sub.add_parser("motor", parents=[common],
                       help="grey-box DC motor + speed loop from target speed, speed, current")
    q.add_argument("data", metavar="DATA.csv")
    q.add_argument("--time-col", default="time")
    q.add_argument("--input-col", default="w0", help="target speed column (default w0)")
    q.add_argument("--speed-col", default="w", help="shaft speed column (default w)")
    q.add_argument("--current-col", default="i", help="armature current column [A] (default i)")
    q.add_argument("--speed-unit", default="rad/s", help="unit of the speed column "
                   "(rad/s or rpm, default rad/s)")
    q.add_argument("--input-unit", help="unit of the target-speed column (default: "
                   "--speed-unit)")
    q.add_argument("--shaft-ratio", type=float, default=1.0,
                   help="divide the target speed by this (a target in motor speed for a "
                        "pulley-side model: 43)")
    q.add_argument("--hold", choices=["zoh", "zoh-prior", "foh"], default="foh",
                   help="target speed between samples: linear (foh, default) or held "
                        "(zoh: from the sample on; zoh-prior: up to the sample)")
    q.add_argument("--target-model", metavar="KP,TZ,TP1",
                   help="the input column is the analog voltage [V], filtered by this known "
                        "target model (Kp in the target-speed unit per V, Tz, Tp1 in s; "
                        "e.g. from identify p1z)")
    q.add_argument("--free", help="comma-separated parameters to estimate "
                   "(default R_a,K_E,K_f,L_a,K_T)")
    q.add_argument("--fixed", help="known values, e.g. J_m=3.4e-6,kp=0.05,ki=2")
    q.add_argument("--start", help="start values, e.g. R_a=1,L_a=1e-3")
    q.set_defaults(func=_identify_motor)

    p = subparsers.add_parser("calibrate", help="sensor calibrations")
    sub = p.add_subparsers(dest="what", metavar="{force-ring}")
    sub.required = True
    q = sub.add_parser("force-ring", parents=[common],
                       help="linear least squares f = slope U + intercept")
    q.add_argument("data", metavar="DATA.csv")
    q.add_argument("--voltage-col", default="voltage_mV", help="voltage column (default voltage_mV)")
    q.add_argument("--force-col", default="force_N", help="force column (default force_N)")
    q.set_defaults(func=_calibrate_force_ring)

    p = subparsers.add_parser("tune", help="controller and observer design")
    sub = p.add_subparsers(dest="what", metavar="{lqr-pid,observer,controller}")
    sub.required = True
    q = sub.add_parser("lqr-pid", parents=[common], help="Yu & Hwang LQR-PID of the speed loop")
    q.add_argument("--motor", default="datasheet", help="datasheet|identified|FILE (JSON/YAML)")
    q.add_argument("--q", default="100,5000,0", help="diag(Q) for [int e, e, e_d]")
    q.add_argument("--r", default=1.0, type=float, help="R (weight on du_a/dt)")
    q.add_argument("--load-inertia", default=0.0, type=float,
                   help="extra inertia at the motor shaft [kg.m2]")
    q.set_defaults(func=_tune_lqr_pid)

    q = sub.add_parser("observer", parents=[common], help="force observer gains K1..K4")
    q.add_argument("--method", choices=["poles", "kalman"], default="poles")
    q.add_argument("--case", choices=["1", "2"], default="1",
                   help="rig case: 1 (no mass) or 2 (0.64 kg mass)")
    q.add_argument("--motor", default="identified", help="datasheet|identified|FILE")
    q.add_argument("--params", help="JSON/YAML file overriding rig/motor parameters "
                   "(k1, r, m, drive_kp, drive_ki, gear_ratio, gear_efficiency, shaft_ratio, "
                   "R_a, ...)")
    q.add_argument("--drive-kp", type=float, help="speed-loop kp [V.s/rad]")
    q.add_argument("--drive-ki", type=float, help="speed-loop ki [V/rad]")
    q.add_argument("--k1", type=float, help="spring stiffness [N/m]")
    q.add_argument("--radius", type=float, help="pulley radius [m]")
    q.add_argument("--poles", help="observer poles [1/s], e.g. --poles=-60,-0.14,-150+3400j,-150-3400j "
                        "(with '=' since they start with '-')")
    q.add_argument("--omega", type=float, default=60.0,
                   help="without --poles: rate [1/s] for the moved poles (default 60)")
    q.add_argument("--move", choices=["integrator", "slow"], default="integrator",
                   help="without --poles: move only the integrating pole (default) or "
                        "every pole slower than --omega")
    q.add_argument("--process-noise",
                   help="kalman: noise intensities on xi, theta, w, i (their units^2/s; "
                        "default: only theta, from --force-drift)")
    q.add_argument("--force-drift", type=float, default=8e-3,
                   help="kalman: intensity [N^2/s] of the unmodelled force drift, put on "
                        "theta as force-drift/kT^2 (default 8e-3: ~57 rad/s with the "
                        "default noise)")
    q.add_argument("--noise-std", type=float, default=0.05,
                   help="kalman: force-ring noise std [N] (default 0.05)")
    q.add_argument("--sample-time", type=float, default=1e-3,
                   help="kalman: sample time of that noise [s] (default 1e-3)")
    q.add_argument("--measurement-noise", type=NONNEGATIVE,
                   help="kalman: force-noise intensity [N^2 s] (default noise-std^2 sample-time)")
    q.add_argument("--out", help="write the gains as JSON")
    q.set_defaults(func=_tune_observer)

    q = sub.add_parser("controller", parents=[common],
                       help="optimize the force controller's gains on a scenario")
    q.add_argument("scenario", metavar="SCENARIO.yaml")
    q.add_argument("--objective", choices=["itae", "settling"], default="itae")
    q.add_argument("--overshoot", type=PERCENT, default=20.0,
                   help="overshoot bound [%% of the step] (default 20)")
    q.add_argument("--start", help="start from these gains instead of the scenario's "
                   "(the 'before'), e.g. kp=11,ki=3,kd=0.02")
    q.add_argument("--max-saturation", type=FRACTION,
                   help="bound on the time share (0..1) at the output limit (default: none)")
    q.add_argument("--gains", help="controller parameters to tune, e.g. kp,ki,kd or "
                   "kp,tu_filter (default kp, and ki/kd where the scenario's value is > 0)")
    q.add_argument("--budget", type=COUNT, default=40, help="scenario runs allowed")
    q.add_argument("--method", choices=["nelder-mead", "de"], default="nelder-mead")
    q.add_argument("--controller", help="controller component (default: the one with kp, ki, kd)")
    q.add_argument("--signal", help="measured force signal (default from the scenario's expect:)")
    q.add_argument("--reference", help="reference signal (default from expect:)")
    q.add_argument("--window", help="time window t0,t1 [s] for the metrics")
    q.add_argument("--stop", type=SECONDS, help="shorter stop time [s] for the runs")
    q.add_argument("--out", help="write tuned gains + metrics (YAML or JSON by suffix)")
    q.add_argument("--seed", type=int, default=0)
    q.add_argument("--workers", type=int, metavar="N",
                   help="run candidates in parallel on N local Dask worker processes")
    q.add_argument("--scheduler", metavar="ADDR",
                   help="run candidates on this Dask scheduler (tcp://HOST:PORT)")
    q.set_defaults(func=_tune_controller)


def main(argv: list[str] | None = None) -> int:
    """``python -m cosim.analysis.cli identify p1z X.csv``: the same as ``cosim identify ...``."""
    from cosim.cli import main as cosim_main
    return cosim_main(argv)


if __name__ == "__main__":
    sys.exit(main())
