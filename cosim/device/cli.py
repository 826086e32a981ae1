"""CLI plugin: ``cosim device`` (a device bridge) and ``cosim estop`` (send a run safe)."""

from __future__ import annotations

import argparse
import sys


def cmd_estop(args) -> int:
    """Put on the run's e-stop key; every bridge and master of the run goes safe."""
    from ..bus import keys
    from ..bus.estop import send_estop
    from ..bus.session import config_from_args, open_session
    from ..errors import UserError
    try:
        keys.estop_key(args.run)
    except UserError as e:
        raise UserError(e.message, "RUN") from None
    if not args.connect and not args.zenoh_config:
        raise UserError("give --connect ENDPOINT (the master's or a bridge's bus endpoint)",
                        "--connect")
    if args.mode == "peer":
        args.mode = "client"
    if args.listen is None:
        args.listen = []
    session = open_session(config_from_args(args))
    try:
        key = send_estop(session, args.run, args.reason, repeat=args.repeat)
    finally:
        session.close()
    print(f"cosim estop: sent on {key}", file=sys.stderr)
    return 0


def register(subparsers) -> None:
    from ..bus.session import add_arguments
    from .bridge import serve_device
    p = subparsers.add_parser("device",
                              help="run a device bridge (hardware or emulated) on the bus",
                              description="Run the bridge of one device: its driver at its own "
                                          "rate, samples out, commands in, watchdog and e-stop.")
    p.add_argument("config", help="bridge configuration file (YAML, docs/device_protocol.md)")
    p.add_argument("--run", default="default", help="run id namespace (default: default)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop after S seconds (default: until Ctrl-C / SIGTERM)")
    p.add_argument("--exit-with-parent", action="store_true", help=argparse.SUPPRESS)
    add_arguments(p)
    p.set_defaults(func=serve_device)

    e = subparsers.add_parser("estop", help="e-stop: send every device and master of a run safe")
    e.add_argument("run", metavar="RUN", help="run id")
    e.add_argument("--reason", default="", help="free text recorded with the fault")
    e.add_argument("--repeat", type=int, default=3, help="puts to send (default 3)")
    add_arguments(e)
    e.set_defaults(func=cmd_estop)


def main(argv=None) -> int:
    """``python -m cosim.device.cli ARGS`` is ``cosim ARGS`` (what ``proxy: {bridge:}`` spawns)."""
    from ..cli import main as cosim_main
    return cosim_main(sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
