"""CLI plugin: ``cosim ui`` (the live page of a run, or the replay of a finished one)."""

from __future__ import annotations

import argparse
import sys
import time

from ..errors import UserError


def require_bokeh() -> None:
    try:
        import bokeh  # noqa: F401
    except ModuleNotFoundError:
        raise UserError('needs Bokeh: pip install -e ".[ui]"', "cosim ui") from None


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def wait(duration: float | None) -> None:
    """Until Ctrl-C (or SIGTERM), or ``duration`` s."""
    import signal
    import threading
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _interrupt)
    end = None if duration is None else time.monotonic() + duration
    try:
        while end is None or time.monotonic() < end:
            time.sleep(0.2 if end is None else max(0.0, min(0.2, end - time.monotonic())))
    except KeyboardInterrupt:
        pass


def cmd_ui(args) -> int:
    require_bokeh()
    from .layout import panels_from
    from .server import UiServer
    args.token = UiServer(None, args.listen, args.token).token  # a bad --listen/--token: now
    if args.replay:
        if args.run or args.connect:
            raise UserError("give either RUN --connect ENDPOINT or --replay RUN_DIR", "cosim ui")
        from .layout import replay_document
        from .replay import load_run
        run = load_run(args.replay)
        panels = panels_from(run.plot, args.signal, list(run.frame.columns))
        server = UiServer(replay_document(run.frame, panels, run.faults, run.summary,
                                          title=f"replay of {run.name}"),
                          args.listen, args.token).start()
        print(f"cosim ui: replay of {args.replay} on {server.url}", file=sys.stderr, flush=True)
        try:
            wait(args.duration)
        finally:
            server.stop()
        return 0
    if not args.run:
        raise UserError("give the run id (RUN) or --replay RUN_DIR", "cosim ui")
    if not (args.connect or args.zenoh_config):
        raise UserError("say where the run publishes: --connect ENDPOINT (its --telemetry "
                        "endpoint) or --zenoh-config", "--connect")
    from ..bus import keys
    from ..bus.session import config_from_args, open_session
    try:
        keys.check_chunk(args.run, "run id")
    except UserError as e:
        raise UserError(e.message, "RUN") from None
    plot = None
    if args.scenario:
        from ..scenario.loader import load
        plot = load(args.scenario)[0].plot
    panels = panels_from(plot, args.signal) if (plot or args.signal) else None
    from .live import LivePage
    bus = argparse.Namespace(mode="client" if args.connect else "peer", listen=[],
                             connect=args.connect, zenoh_config=args.zenoh_config,
                             user=args.user, password_env=args.password_env,
                             auth_dictionary=None)
    session = open_session(config_from_args(bus))
    try:
        page = LivePage(session, args.run, panels, args.listen, args.token,
                        title=f"cosim run {args.run}", probe=args.probe).start()
        try:
            wait(args.duration)
        finally:
            page.close()
    finally:
        session.close()
    return 0


def register(subparsers) -> None:
    from ..cli import STEP
    from .server import DEFAULT_LISTEN
    p = subparsers.add_parser(
        "ui", help="the operator's page in the browser: live plots, state, faults, e-stop",
        description="Serve a run's live page (RUN --connect ENDPOINT) or a finished run's "
                    "replay (--replay RUN_DIR). Loopback needs no token; any other --listen "
                    "address requires ?token=TOKEN (random unless given, printed at start).")
    p.add_argument("run", nargs="?", metavar="RUN", help="run id (printed by cosim run)")
    p.add_argument("--connect", action="append", metavar="ENDPOINT",
                   help="the run's Zenoh endpoint (its --telemetry), e.g. tcp/127.0.0.1:7450")
    p.add_argument("--replay", metavar="RUN_DIR", help="a finished run's results directory")
    p.add_argument("--listen", default=DEFAULT_LISTEN, metavar="HOST:PORT",
                   help=f"where the page is served (default {DEFAULT_LISTEN})")
    p.add_argument("--token", help="access token (required off loopback; default random)")
    p.add_argument("--scenario", metavar="FILE", help="take the plot panels from this scenario")
    p.add_argument("--signal", action="append", metavar="COMP.VAR",
                   help="plot these signals instead of the scenario's panels (repeatable)")
    p.add_argument("--probe", metavar="COMP.VAR",
                   help="a signal of wall-clock stamps (s since the epoch): the page records "
                        "its update latency in window.cosim_latency (tools/bench/ui_latency.py)")
    p.add_argument("--duration", type=STEP, metavar="S",
                   help="stop serving after S seconds (default: until Ctrl-C)")
    p.add_argument("--zenoh-config", metavar="FILE", help="Zenoh config file (JSON5), as is")
    p.add_argument("--user", help="Zenoh user name (usrpwd auth)")
    p.add_argument("--password-env", metavar="VAR",
                   help="environment variable holding the Zenoh password")
    p.set_defaults(func=cmd_ui)
