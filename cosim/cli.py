"""The ``cosim`` command: a thin layer over the library.

Exit status: 0 success, 1 failed expectations (``run``, ``test``), 2 bad input
(a located message, no traceback), 3 a component failed during the run,
4 a remote component or device was lost, 5 a safety stop (fault, limit, e-stop),
130 interrupted. ``COSIM_DEBUG=1`` shows
tracebacks of internal errors.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import os
import sys
import tempfile
from pathlib import Path

from . import __version__
from .errors import UserError
from .timebase import MAX_SECONDS

PLUGINS = ("cosim.fmi.cli", "cosim.bus.cli", "cosim.device.cli", "cosim.analysis.cli",
           "cosim.models.mooring_cli", "cosim.sweep.cli", "cosim.models.barge_cli",
           "cosim.delay.cli", "cosim.ui.cli")


def number_option(low: float, high: float, what: str, integer: bool = False):
    """An argparse type: a finite number in [low, high] (argparse exits 2 naming the option)."""
    def parse(text: str):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not low <= v <= high:    # also refuses nan and inf
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return v
    return parse


SECONDS = number_option(-MAX_SECONDS, MAX_SECONDS, "a time in s (finite, |t| <= 9.2e9)")
STEP = number_option(1e-9, MAX_SECONDS, "a duration in s (finite, >= 1 ns)")
SPEED = number_option(1e-300, 1e6, "a speed factor > 0 (at most 1e6)")
COUNT = number_option(1, 2**31, "a whole number >= 1", integer=True)
PRIORITY = number_option(1, 99, "a real-time priority 1..99", integer=True)


class Progress:
    """A one-line progress bar on stderr, only when it is a terminal."""

    def __init__(self, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.active = self.stream.isatty()
        self.shown = False

    def __call__(self, fraction: float) -> None:
        if not self.active:
            return
        n = int(30 * fraction)
        self.stream.write(f"\r[{'#' * n}{' ' * (30 - n)}] {100 * fraction:5.1f} %")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * 42 + "\r")
            self.stream.flush()


def _print_summary(s: dict) -> None:
    print(f"scenario  {s['scenario']}  ({s['file']})")
    print(f"status    {s['status']}" + (f": {s['error']}" if s.get("error") else ""))
    print(f"steps     {s['steps']}  simulated {s['sim_time']:.6g} s in {s['wall_time']:.3g} s "
          f"wall  ({s['real_time_factor']:.1f}x real time)")
    for o in s.get("expectations", []):
        mark = "pass" if o["passed"] else "FAIL"
        print(f"  {mark:4}  {o['name']:40} {o['value']:10.4g}  {o['limit']}")
    for w in s.get("warnings", []):
        print(f"warning   {w}")
    if s.get("run_id"):
        print(f"run id    {s['run_id']}")
    rt = s.get("realtime")
    if rt:
        late = rt["lateness_s"]
        ms = (lambda v: "-" if v is None else f"{1e3 * v:.3f}")
        print(f"realtime  lateness p50 {ms(late['p50'])} / p99 {ms(late['p99'])} / max "
              f"{ms(late['max'])} ms, {rt['missed_deadlines']} missed deadline(s) "
              f"(policy {rt['overrun_policy']}"
              + (f", {rt['skipped_deadlines']} skipped, lag {rt['lag_s']:.6g} s" if
                 rt["skipped_deadlines"] else "") + ")")
        for h in rt["hardening"]:
            print(f"hardening {h['item']} {h['requested']}: "
                  + ("applied" if h["applied"] else f"refused ({h['reason']})"))
    print(f"output    {s['output']}")
    if s.get("figure"):
        print(f"figure    {s['figure']}")


def _live_observers(args) -> tuple[list, object, object]:
    """``--telemetry``/``--ui``: (observers, the bus session, the page) of ``cosim run``.
    The run publishes its telemetry and events, obeys its e-stop and, with ``--ui``,
    serves its live page."""
    if not (args.telemetry or args.ui):
        return [], None, None
    from .bus.estop import EstopListener
    from .bus.session import loopback_endpoint, open_session
    from .bus.telemetry import TelemetryPublisher
    ui = None
    if args.ui:
        from .scenario.loader import load
        from .ui.cli import require_bokeh
        from .ui.layout import panels_from
        from .ui.live import LiveUi
        require_bokeh()
        sc = load(args.scenario, stop=args.stop, step=args.step)[0]
        panels = panels_from(sc.plot, args.ui_signal) if (sc.plot or args.ui_signal) else None
        ui = LiveUi(None, panels, args.ui_listen, args.ui_token, title=sc.name or "")
    endpoint = args.telemetry or loopback_endpoint()
    try:
        session = open_session(listen=[endpoint])
    except UserError as e:
        raise UserError(e.message, "--telemetry") from None
    observers = [TelemetryPublisher(decimation=args.telemetry_decimation, session=session),
                 EstopListener(session)]
    print(f"run {args.run_id}, telemetry on {endpoint}: cosim monitor|ui|estop {args.run_id} "
          f"--connect {endpoint}", file=sys.stderr)
    if ui is not None:
        ui.session = session
        observers.append(ui)
    return observers, session, ui


def cmd_run(args) -> int:
    import uuid
    from .scenario import run_scenario
    if args.run_id is None:
        args.run_id = uuid.uuid4().hex[:12]
    else:
        from .bus.keys import check_chunk
        try:
            check_chunk(args.run_id, "run id")
        except UserError as e:
            raise UserError(e.message, "--run-id") from None
    prog = Progress()
    observers, session, ui = _live_observers(args)
    realtime = {k: v for k, v in (
        ("speed", args.real_time), ("watchdog", args.watchdog), ("overrun", args.overrun),
        ("priority", args.rt_priority), ("scheduler", args.rt_scheduler),
        ("lock_memory", args.lock_memory or None), ("cpus", args.cpus),
        ("freeze_gc", args.freeze_gc or None)) if v is not None}
    try:
        s = run_scenario(args.scenario, args.output, args.until, progress=prog,
                         plot=not args.no_plot, observers=observers,
                         realtime=realtime or None, run_id=args.run_id,
                         stop=args.stop, step=args.step,
                         fused=False if args.no_fused else None)
        if ui is not None and ui.page is not None and args.ui_linger:
            print(f"cosim ui: the page stays up {args.ui_linger:g} s (Ctrl-C ends it)",
                  file=sys.stderr, flush=True)
            from .ui.cli import wait
            wait(args.ui_linger)
    finally:
        prog.close()
        if ui is not None:
            ui.close()
        if session is not None:
            session.close()
    if args.json:
        print(json.dumps(s, indent=2, default=str))
    else:
        _print_summary(s)
    return s["exit_code"]


def cmd_validate(args) -> int:
    from .scenario import validate
    report = validate(args.scenario)
    for w in report["warnings"]:
        print(f"warning: {w}")
    print(f"{args.scenario}: ok ({report['components']} components, "
          f"{report['connections']} connections, {report['algorithm']}, "
          f"order {' -> '.join(report['order'])})")
    return 0


def _scenario_files(paths: list[str]) -> list[Path]:
    files: list[Path] = []
    for p in paths or ["scenarios"]:
        path = Path(p)
        if path.is_dir():
            files += sorted(path.glob("*.yaml")) + sorted(path.glob("*.yml"))
        elif path.exists():
            files.append(path)
        else:
            raise UserError(f"{p} does not exist")
    return files


def cmd_test(args) -> int:
    from .scenario import load, run_scenario
    rows, failed, results = [], 0, []
    files = _scenario_files(args.paths)
    tmp = tempfile.mkdtemp(prefix="cosim-test-")
    for f in files:
        out = Path(args.output or tmp) / f.stem
        try:
            if not load(f)[0].expect:
                continue
            s = run_scenario(f, out, plot=False)
        except UserError as e:
            rows.append((f.name, "(scenario)", "", "", f"ERROR {e}"))
            results.append({"file": str(f), "error": str(e), "passed": False})
            failed += 1
            continue
        results.append(s)
        if s["status"] != "completed":
            rows.append((f.name, "(run)", "", "", f"ERROR {s['error']}"))
            failed += 1
        for o in s["expectations"]:
            rows.append((f.name, o["name"], f"{o['value']:.4g}", o["limit"],
                         "pass" if o["passed"] else "FAIL"))
            failed += not o["passed"]
    if args.json:
        print(json.dumps({"passed": failed == 0, "failures": failed, "scenarios": results},
                         indent=2, default=str))
    else:
        w = [max([len(r[i]) for r in rows] + [h]) for i, h in enumerate((8, 11, 5, 5))]
        print(f"{'scenario':{w[0]}}  {'expectation':{w[1]}}  {'value':>{w[2]}}  {'limit':{w[3]}}  result")
        for r in rows:
            print(f"{r[0]:{w[0]}}  {r[1]:{w[1]}}  {r[2]:>{w[2]}}  {r[3]:{w[3]}}  {r[4]}")
        print(f"{len(rows) - failed} passed, {failed} failed")
    return 1 if failed else 0


def cmd_list(args) -> int:
    from . import registry
    try:
        types = {args.type: registry.lookup(args.type)} if args.type else registry.types()
    except KeyError as e:
        raise UserError(e.args[0], "component type") from None
    for name, why in ({} if args.type else registry.broken()).items():
        print(f"warning: {name}: {why}", file=sys.stderr)
    out = {}
    for name, cls in types.items():
        md = cls.model_description()
        out[name] = {"package": registry.provider(name), "description": md.description,
                     "variables": [{"name": v.name, "causality": v.causality.value,
                                    "type": v.type.value, "unit": v.unit, "start": v.start,
                                    "description": v.description} for v in md.variables]}
    if args.json:
        print(json.dumps(out, indent=2, default=str))
        return 0
    for name, d in out.items():
        print(f"{name} ({d['package']}): {d['description']}")
        if args.type or args.verbose:
            for v in d["variables"]:
                unit = f" [{v['unit']}]" if v["unit"] else ""
                print(f"    {v['causality']:10} {v['name']}{unit} = {v['start']!r}  {v['description']}")
    return 0


def cmd_export_ssp(args) -> int:
    from .ssp_export import companion_scenario, export_ssp
    for note in export_ssp(args.scenario, args.output):
        print(f"note: {note}", file=sys.stderr)
    print(args.output)
    if args.companion:
        print(companion_scenario(args.scenario, args.output, args.companion))
    return 0


def cmd_check(args) -> int:
    from .ssp_schema import check_file
    bad = 0
    for f in args.files:
        problems = check_file(f)
        for where, message in problems:
            print(f"{where}: {message}")
        print(f"{f}: " + (f"{len(problems)} schema violation(s)" if problems else
                          "valid (SSP 1.0 schema)"), file=sys.stderr)
        bad += bool(problems)
    return 1 if bad else 0


def _cpus(text: str) -> list[int]:
    try:
        cpus = [int(c) for c in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected CPU numbers like 2,3, got {text}") from None
    if any(c < 0 for c in cpus):
        raise argparse.ArgumentTypeError(f"CPU numbers are >= 0, got {text}")
    return cpus


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cosim", description=__doc__.split("\n")[0])
    p.add_argument("--version", action="version", version=f"cosim {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="log more")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scenario")
    r.add_argument("scenario")
    r.add_argument("-o", "--output", help="results directory (default results/<name>)")
    r.add_argument("--until", type=SECONDS, help="stop early at this time (s)")
    r.add_argument("--stop", type=SECONDS, metavar="T",
                   help="system file (.ssd/.ssp/OspSystemStructure.xml): stop time (s), "
                        "over the file's own")
    r.add_argument("--step", type=STEP, metavar="H",
                   help="system file: base step (s), over the file's own")
    r.add_argument("--json", action="store_true", help="print the summary as JSON")
    r.add_argument("--no-plot", action="store_true", help="skip the figure")
    r.add_argument("--no-fused", action="store_true",
                   help="step compiled components in Python, not in chunks in one C call")
    r.add_argument("--real-time", nargs="?", type=SPEED, const=1.0, metavar="SPEED",
                   help="pace to the wall clock (SPEED x real time, default 1); the options "
                        "below override the scenario's realtime: block and also turn it on")
    r.add_argument("--watchdog", type=STEP, metavar="SECONDS",
                   help="real time: stop (safe state, exit 5) when a step starts this late")
    r.add_argument("--overrun", choices=("catch-up", "skip", "abort"),
                   help="real time: what a missed deadline does (default catch-up)")
    r.add_argument("--rt-priority", type=PRIORITY, metavar="N",
                   help="real time: run the loop at real-time priority N (1-99)")
    r.add_argument("--rt-scheduler", choices=("fifo", "rr"),
                   help="with --rt-priority: SCHED_FIFO (default) or SCHED_RR")
    r.add_argument("--lock-memory", action="store_true", help="real time: mlockall")
    r.add_argument("--cpus", type=_cpus, metavar="LIST",
                   help="real time: pin the loop to these CPUs (e.g. 2,3)")
    r.add_argument("--freeze-gc", action="store_true",
                   help="real time: freeze and disable the garbage collector in the loop")
    r.add_argument("--telemetry", metavar="ENDPOINT",
                   help="publish outputs live on Zenoh, listening on ENDPOINT "
                        "(e.g. tcp/127.0.0.1:7450)")
    r.add_argument("--telemetry-decimation", type=COUNT, default=10, metavar="N",
                   help="publish every N-th step (default 10)")
    r.add_argument("--run-id", metavar="ID",
                   help="the run's namespace on the bus (default random; give a device "
                        "proxy's run: here so the page's e-stop also reaches its bridge)")
    r.add_argument("--ui", action="store_true",
                   help="serve the run's live page (plots, state, faults, e-stop; cosim ui)")
    r.add_argument("--ui-listen", default="127.0.0.1:8050", metavar="HOST:PORT",
                   help="where --ui serves the page (default 127.0.0.1:8050; off loopback "
                        "it needs ?token=)")
    r.add_argument("--ui-token", metavar="TOKEN", help="--ui access token (default: random "
                                                       "off loopback, none on loopback)")
    r.add_argument("--ui-signal", action="append", metavar="COMP.VAR",
                   help="--ui plots these signals instead of the scenario's panels")
    r.add_argument("--ui-linger", type=SECONDS, default=10.0, metavar="S",
                   help="--ui keeps the page up S s after the run (default 10)")
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="check a scenario without running it")
    v.add_argument("scenario")
    v.set_defaults(func=cmd_validate)

    t = sub.add_parser("test", help="run scenarios with expect: blocks (regression)")
    t.add_argument("paths", nargs="*", help="files or folders (default scenarios/)")
    t.add_argument("-o", "--output", help="keep results here")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=cmd_test)

    ls = sub.add_parser("list", help="available component types")
    ls.add_argument("type", nargs="?")
    ls.add_argument("--json", action="store_true")
    ls.add_argument("-v", "--verbose", action="store_true", help="show variables")
    ls.set_defaults(func=cmd_list)

    ck = sub.add_parser("check", help="check SSP files (.ssp, .ssd, .ssv, ...) against the "
                        "SSP 1.0 XML schemas: violations as file:line, exit 1 if any")
    ck.add_argument("files", nargs="+")
    ck.set_defaults(func=cmd_check)

    ex = sub.add_parser("export", help="write a scenario's system in another format")
    exs = ex.add_subparsers(dest="format", required=True)
    ssp = exs.add_parser("ssp", help="the scenario's system as an SSP archive (.ssp); "
                         "native components become FMUs")
    ssp.add_argument("scenario")
    ssp.add_argument("-o", "--output", required=True, help="archive to write (.ssp)")
    ssp.add_argument("--scenario", dest="companion", metavar="YAML",
                     help="also write a scenario running the archive with everything SSP "
                          "does not carry (events, expect, record, plot, safety, real time)")
    ssp.set_defaults(func=cmd_export_ssp)

    for mod in PLUGINS:
        try:
            importlib.import_module(mod).register(sub)
        except ModuleNotFoundError as e:
            if not (e.name and mod.startswith(e.name)):
                raise
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into head & co.: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as e:  # noqa: BLE001 - an internal error: say so, briefly
        if os.environ.get("COSIM_DEBUG"):
            raise
        print(f"internal error: {type(e).__name__}: {e} (set COSIM_DEBUG=1 for a traceback)",
              file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
