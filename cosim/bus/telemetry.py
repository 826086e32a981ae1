"""Live telemetry: a running execution publishes outputs; ``cosim monitor`` shows them.

:class:`TelemetryPublisher` is an observer (``start``/``observe``/``stop``).
Every ``decimation``-th observation it puts, per component, one TELEMETRY
message on ``cosim/v1/<run>/telemetry/<component>``: the selected values as
float64, ``t_ns`` the simulation time, ``seq`` the observation count and a JSON
body with the variable names (so a monitor needs nothing else). On
``cosim/v1/<run>/events`` it puts each fault (``{"event": "fault", **Fault.as_dict()}``)
and, when the run ends, ``{"event": "end", "status", "exit_code", "error", "t_end"}``
(CTL messages, JSON body): what ``cosim ui`` shows as the run's fault log and state.
"""

from __future__ import annotations

import csv
import sys
import threading
import time
from typing import Sequence

import zenoh

from ..component import VarType
from ..errors import UserError
from . import codec, keys


class TelemetryPublisher:
    """Publish ``variables`` ("comp.var" or "comp.*"; default every output) of a run.

    ``run_id`` defaults to the execution's ``run_id`` (set by the scenario builder).
    Without ``session``, one is opened from ``session_options`` (see
    :func:`cosim.bus.session.make_config`), e.g. ``listen=["tcp/127.0.0.1:7450"]``
    for ``cosim monitor RUN --connect tcp/127.0.0.1:7450``.
    """

    def __init__(self, run_id: str | None = None, variables: Sequence[str] | None = None,
                 decimation: int = 10, session: zenoh.Session | None = None, **session_options):
        if decimation < 1:
            raise UserError(f"decimation must be >= 1, got {decimation}")
        self.run_id = None if run_id is None else keys.check_chunk(run_id, "run id")
        self.variables = list(variables) if variables else None
        self.decimation = int(decimation)
        self._session, self._own = session, session is None
        self._options = session_options
        self._groups: list = []
        self._events = None
        self.count = 0

    def start(self, execution) -> None:
        if self.run_id is None:
            self.run_id = keys.check_chunk(getattr(execution, "run_id", None) or "default",
                                           "run id")
        if self._session is None:
            from .session import open_session
            self._session = open_session(**self._options)
        try:
            self._declare(execution.system)
            # faults and the end are rare and must arrive: block, never drop (telemetry drops)
            self._events = self._session.declare_publisher(
                keys.events_key(self.run_id), congestion_control=zenoh.CongestionControl.BLOCK)
        except BaseException:   # the execution calls stop() only after a good start
            self.stop(None)
            raise
        self._n = 0

    def _declare(self, system) -> None:
        from ..observers import Sampler
        sampler = Sampler(self.variables)
        sampler.bind(system)
        by_comp: dict[str, list[str]] = {}
        for ref in sampler.names:
            comp, var = ref.split(".", 1)
            by_comp.setdefault(comp, []).append(var)
        for comp, names in by_comp.items():
            c = system.component(comp)
            md = c.description
            readers = []
            for n in names:
                v = md.variable(n)
                readers.append(c.reader(v.type, (v.vr,)) if v.type != VarType.STRING else None)
            pub = self._session.declare_publisher(keys.telemetry_key(self.run_id, comp),
                                                  congestion_control=zenoh.CongestionControl.DROP)
            self._groups.append((pub, readers, codec.schema_hash(names), {"names": names}))

    def observe(self, t_ns: int) -> None:
        n = self._n
        self._n = n + 1
        if n % self.decimation:
            return
        self.count += 1
        for pub, readers, schema, body in self._groups:
            values = [float(r()[0]) for r in readers]
            pub.put(codec.encode(codec.TELEMETRY, self.count, values, t_ns, 0, schema, body))

    def _event(self, body: dict) -> None:
        if self._events is not None:
            self._events.put(codec.encode(codec.CTL, 0, body=body))

    def on_fault(self, fault) -> None:
        """Publish a :class:`cosim.safety.Fault` on the run's events key."""
        self._event({"event": "fault", **fault.as_dict()})

    def stop(self, status) -> None:
        if status is not None:
            self._event({"event": "end", "status": status.status, "exit_code": status.exit_code,
                         "error": status.error, "t_end": status.t_end})
        for pub, *_ in self._groups:
            pub.undeclare()
        self._groups = []
        if self._events is not None:
            self._events.undeclare()
            self._events = None
        if self._own and self._session is not None:
            self._session.close()
            self._session = None


def monitor(args) -> int:
    """Handler of ``cosim monitor``: print (and/or record as CSV) telemetry live."""
    from .session import config_from_args, open_session, zenoh_message
    if "/" in args.keyexpr:
        keyexpr = args.keyexpr
        try:
            zenoh.KeyExpr(keyexpr)
        except Exception as e:  # noqa: BLE001 - zenoh raises ZError
            raise UserError(f"not a valid key expression: {zenoh_message(e)}",
                            "monitor KEYEXPR") from None
    else:
        try:
            keyexpr = keys.telemetry_key(args.keyexpr, "*")
        except UserError as e:
            raise UserError(e.message, "monitor KEYEXPR") from None
    if args.count < 0:
        raise UserError(f"must be >= 0, got {args.count}", "--count")
    if args.timeout < 0:
        raise UserError(f"must be >= 0, got {args.timeout:g}", "--timeout")
    if not (args.connect or args.listen or args.zenoh_config):
        raise UserError("say where the run publishes: --connect ENDPOINT (e.g. the "
                        "TelemetryPublisher's tcp/127.0.0.1:7450), --listen or --zenoh-config")
    try:
        out = open(args.csv, "w", newline="") if args.csv else None
    except OSError as e:
        raise UserError(f"cannot write: {e.strerror}", args.csv) from None
    try:
        session = open_session(config_from_args(args))
    except BaseException:
        if out:
            out.close()
        raise
    done = threading.Event()
    lock = threading.Lock()
    writer = csv.writer(out) if out else None
    if writer:
        writer.writerow(["time", "run", "component", "variable", "value"])
    seen = [0]

    def on_sample(sample):
        try:
            msg = codec.decode(sample.payload.to_bytes())
            run, comp = keys.parse_telemetry_key(sample.key_expr)
            body = msg.json() or {}
            names = body.get("names", []) if isinstance(body, dict) else None
            if msg.kind != codec.TELEMETRY or not isinstance(names, list):
                raise ValueError(f"not a TELEMETRY message with a list of names "
                                 f"({codec.KIND_NAMES[msg.kind]})")
        except (codec.CodecError, ValueError) as e:
            print(f"warning: {sample.key_expr}: {e}", file=sys.stderr)
            return
        with lock:
            if done.is_set():
                return
            t = msg.t_ns / 1e9
            if writer:
                for n, v in zip(names, msg.values):
                    writer.writerow([repr(t), run, comp, n, repr(v)])
            if not args.quiet:
                vals = "  ".join(f"{comp}.{n}={v:.6g}" for n, v in zip(names, msg.values))
                print(f"{run}  t={t:.6f}  {vals}", flush=True)
            seen[0] += 1
            if args.count and seen[0] >= args.count:
                done.set()

    sub = session.declare_subscriber(keyexpr, on_sample)
    print(f"cosim monitor: listening on {keyexpr}", file=sys.stderr, flush=True)
    deadline = time.monotonic() + args.timeout if args.timeout else None
    try:
        while not done.wait(0.2):
            if deadline is not None and time.monotonic() >= deadline:
                break
    except KeyboardInterrupt:
        pass
    finally:
        done.set()
        sub.undeclare()
        session.close()
        if out:
            out.close()
    if args.count and seen[0] < args.count:
        print(f"cosim monitor: got {seen[0]} of {args.count} messages", file=sys.stderr)
        return 1
    return 0


def add_parser(subparsers):
    from .session import add_arguments
    p = subparsers.add_parser("monitor", help="print or record live telemetry from the bus")
    p.add_argument("keyexpr", help="a run id, or a key expression such as "
                                   "cosim/v1/<run>/telemetry/** or cosim/v1/*/telemetry/vessel")
    p.add_argument("--csv", metavar="FILE", help="also write time,run,component,variable,value rows")
    p.add_argument("--count", type=int, default=0, help="stop after N messages (exit 1 if fewer)")
    p.add_argument("--timeout", type=float, default=0.0, help="stop after S seconds")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print the values")
    add_arguments(p)
    p.set_defaults(func=monitor)
    return p
