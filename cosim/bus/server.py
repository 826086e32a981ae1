"""``cosim serve``: one component on the bus, stepped in lockstep by a master.

The server answers on the keys of :mod:`cosim.bus.keys`: CTL messages
(lifecycle, see :data:`cosim.bus.protocol.OPS`) get a REPLY or ERROR on
``state``; a STEP on ``in`` is answered with OUTPUTS (or ERROR) on ``out``.
STEPs are served on a thread blocked in Zenoh's channel, CTL in Zenoh's
callback, one at a time. Every message from the master carries the next
sequence number; a gap or a
repeat is answered with an ERROR, never absorbed. One master at a time: a
``hello`` attaches it (its liveliness token ``.../master/<id>`` is watched) and
``free`` or the master's disappearance detaches it; then the server exits
(``once``) or builds a fresh component and waits for the next master.
"""

from __future__ import annotations

import os
import sys
import threading
import traceback
from typing import Any, Callable, Mapping

import zenoh

from ..component import Causality, Component, VarType
from ..errors import UserError
from . import codec, keys
from .codec import CTL, ERROR, OUTPUTS, REPLY, STEP, WAKE
from .protocol import description_to_json, wire_schema, wire_variables


DEFAULT_LISTEN = "tcp/127.0.0.1:7447"   # without --listen/--connect/--zenoh-config


def make_component(name: str, type_name: str | None = None, fmu: str | None = None,
                   parameters: Mapping[str, Any] | None = None) -> Component:
    """A native component (registered type) or an FMU component."""
    if (type_name is None) == (fmu is None):
        raise UserError("give exactly one of a component type or an FMU path")
    if type_name is not None:
        from .. import registry
        from ..component import _coerce
        try:
            cls = registry.lookup(type_name)
        except KeyError as e:
            raise UserError(e.args[0], f"component '{name}'") from None
        md = cls.model_description()
        for key, value in (parameters or {}).items():   # locate a bad one by its name
            where = f"component '{name}': parameters.{key}"
            try:
                var = md.variable(key)
            except KeyError as e:
                raise UserError(e.args[0], where) from None
            try:
                _coerce(var, value)
            except (TypeError, ValueError):
                raise UserError(f"'{key}' expects a {var.type.value}, got {value!r}",
                                where) from None
        try:
            return cls(name, parameters or {})
        except UserError:
            raise
        except (KeyError, ValueError, TypeError) as e:
            msg = e.args[0] if e.args else str(e)
            raise UserError(f"invalid parameters for '{type_name}': {msg}",
                            f"component '{name}'") from None
    try:
        from ..fmi import FmuComponent
    except ImportError as e:
        raise UserError(f"FMU support (cosim.fmi) is not available: {e}") from None
    return FmuComponent(fmu, name, parameters or {})


class Server:
    """Serve the component made by ``factory()`` as ``name`` in run ``run``."""

    def __init__(self, session: zenoh.Session, run: str, name: str,
                 factory: Callable[[], Component], once: bool = False):
        self.session, self.run, self.name = session, run, name
        self.factory, self.once = factory, once
        self.stopped = threading.Event()
        self.master_lost = False   # the attached master (or the spawning parent) vanished
        self._lock = threading.Lock()
        self._new_component()
        key = lambda ch: keys.component_key(run, name, ch)  # noqa: E731
        self._pub_out = session.declare_publisher(key("out"), express=True,
                                                  congestion_control=zenoh.CongestionControl.BLOCK)
        self._pub_state = session.declare_publisher(key("state"), express=True,
                                                    congestion_control=zenoh.CongestionControl.BLOCK)
        self._subs = [
            session.declare_subscriber(key("in")),   # a Zenoh channel, read by _step_loop
            session.declare_subscriber(key("ctl"), self._on_ctl),
            session.liveliness().declare_subscriber(keys.master_token_key(run, name),
                                                    self._on_master),
        ]
        self._in_key = key("in")
        self._stepper = threading.Thread(target=self._step_loop, args=(self._subs[0],),
                                         daemon=True, name="cosim-serve-steps")
        self._stepper.start()
        self._token = session.liveliness().declare_token(key("alive"))

    # ------------------------------------------------------------------
    def _new_component(self) -> None:
        self.component = self.factory()
        md = self.component.description
        self._in_vars = wire_variables(md, Causality.INPUT)
        self._out_vars = wire_variables(md, Causality.OUTPUT)
        self._in_vrs = [v.vr for v in self._in_vars]
        self._out_vrs = [v.vr for v in self._out_vars]
        self._in_schema = wire_schema(self._in_vars)
        self._out_schema = wire_schema(self._out_vars)
        self._states: dict[int, Any] = {}
        self._step_struct = codec.message_struct(2 + len(self._in_vrs))
        self._out_struct = codec.message_struct(len(self._out_vrs))
        self._fast = None   # prepared (writer, reader) once the component is initialized
        self._ends: list = []   # the component's requests to end the run (FMU terminate)
        if hasattr(type(self.component), "end_requests"):
            self.component.end_requests = self._ends
        self._attached = False
        self._expected = 0

    def _outputs(self) -> list[float]:
        return self._get_numeric(self._out_vars, self._out_vrs)

    def _get_numeric(self, variables, vrs) -> list[float]:
        if not vrs:
            return []
        c = self.component
        if all(v.type == VarType.REAL for v in variables):
            return c.get_real(vrs)
        return [float(c._getter(v.type)([v.vr])[0]) for v in variables]

    def _check_seq(self, msg: codec.Message) -> str | None:
        if not self._attached:
            return "no master attached (send hello first)"
        if msg.seq != self._expected:
            what = ("duplicated or stale" if msg.seq < self._expected else "lost message(s) before")
            return (f"sequence error: got seq {msg.seq}, expected {self._expected} "
                    f"({what} this one)")
        self._expected += 1
        return None

    def _error(self, pub, seq: int, text: str, master: int = 0) -> None:
        pub.put(codec.encode(ERROR, seq, schema=master, body={"error": text}))

    # ------------------------------------------------------------------
    def _step_loop(self, sub) -> None:
        """STEPs are served on this thread, blocked in Zenoh (GIL released) in between."""
        while not self.stopped.is_set():
            try:
                data = sub.recv().payload.to_bytes()
            except Exception:  # noqa: BLE001 - the subscriber is gone: the server closes
                break
            if data == WAKE:
                continue
            try:
                self._on_step(data)
            except Exception as e:  # noqa: BLE001 - e.g. an output that is not a number
                self._reply_failure(self._pub_out, data, e)

    def _reply_failure(self, pub, data: bytes, e: BaseException) -> None:
        """Answer a message whose handling failed unexpectedly, so the master is not left
        waiting for its timeout (and this server thread keeps serving)."""
        seq = int.from_bytes(data[12:20], "little") if len(data) >= 20 else 0
        who = int.from_bytes(data[36:44], "little") if len(data) >= 44 else 0
        try:
            self._error(pub, seq, _describe(e), who if pub is self._pub_state else 0)
        except Exception as e2:  # noqa: BLE001 - cannot even answer: say so here
            print(f"cosim serve {self.name}: cannot answer seq {seq}: {e2}", file=sys.stderr,
                  flush=True)

    def _on_step(self, data: bytes) -> None:
        with self._lock:
            fast = self._fast
            if fast is not None and len(data) == self._step_struct.size:
                f = self._step_struct.unpack(data)
                if (f[0] == codec.MAGIC and f[1] == codec.VERSION and f[2] == STEP
                        and f[5] == self._expected and f[8] == self._in_schema):
                    self._expected += 1
                    try:
                        fast[0](f[11:])
                        self.component.do_step(f[9], f[10])
                        out = fast[1]()
                    except Exception as e:
                        return self._error(self._pub_out, f[5], _describe(e))
                    flags, t_end = self._end(f[6] + f[7]) if self._ends else (0, f[6] + f[7])
                    self._pub_out.put(self._out_struct.pack(
                        codec.MAGIC, codec.VERSION, OUTPUTS, flags, len(out), f[5], t_end,
                        f[7], self._out_schema, *out))
                    return
            self._slow_step(data)

    def _prepare_fast(self) -> None:
        """Prepared batched access for the STEP hot path (all-Real inputs and outputs)."""
        if not all(v.type == VarType.REAL for v in self._in_vars + self._out_vars):
            return
        c = self.component
        write = c.writer(VarType.REAL, self._in_vrs) if self._in_vrs else (lambda values: None)
        read = c.reader(VarType.REAL, self._out_vrs) if self._out_vrs else (lambda: ())
        self._fast = (write, read)

    def _slow_step(self, data: bytes) -> None:
        """A STEP off the hot path: full checks, precise errors, any variable types."""
        try:
            msg = codec.decode(data)
        except codec.CodecError as e:
            return self._error(self._pub_out, 0, f"undecodable STEP: {e}")
        problem = self._check_seq(msg)
        if problem is None and msg.kind != STEP:
            problem = f"expected STEP on 'in', got {codec.KIND_NAMES[msg.kind]}"
        if problem is None and (msg.schema != self._in_schema
                                or len(msg.values) != 2 + len(self._in_vrs)):
            problem = (f"input schema mismatch: got {len(msg.values) - 2} values with "
                       f"schema {msg.schema:#x}, expected {len(self._in_vrs)} "
                       f"({', '.join(v.name for v in self._in_vars)})")
        if problem is not None:
            return self._error(self._pub_out, msg.seq, problem)
        t, dt = msg.values[0], msg.values[1]
        try:
            if self._in_vrs:
                self._set_numeric(self._in_vars, self._in_vrs, msg.values[2:])
            self.component.do_step(t, dt)
            out = self._outputs()
        except Exception as e:  # the component failed; tell the master
            return self._error(self._pub_out, msg.seq, _describe(e))
        flags, t_end = self._end(msg.t_ns + msg.dt_ns)
        self._pub_out.put(codec.encode(OUTPUTS, msg.seq, out, t_end, msg.dt_ns,
                                       self._out_schema, flags=flags))

    def _end(self, t_ns: int) -> tuple[int, int]:
        """(flags, time ns) of an OUTPUTS: END and the end time once the component asked to
        end the run (the master ends it after this step), else (0, ``t_ns``)."""
        if not self._ends:
            return 0, t_ns
        return codec.END, min(t_ns, round(self._ends[0][1] * 1e9))

    def _set_numeric(self, variables, vrs, values) -> None:
        c = self.component
        if all(v.type == VarType.REAL for v in variables):
            c.set_real(vrs, values)
        else:
            for v, x in zip(variables, values):
                c._setter(v.type)([v.vr], [_to_type(v.type, x)])

    def _on_ctl(self, sample: zenoh.Sample) -> None:
        data = sample.payload.to_bytes()
        try:
            self._handle_ctl(data)
        except Exception as e:  # noqa: BLE001 - never leave the master without a reply
            self._reply_failure(self._pub_state, data, e)

    def _handle_ctl(self, data: bytes) -> None:
        with self._lock:
            try:
                msg = codec.decode(data)
                body = msg.json() or {}
            except codec.CodecError as e:
                return self._error(self._pub_state, 0, f"undecodable CTL: {e}")
            if not isinstance(body, dict):
                return self._error(self._pub_state, msg.seq, "CTL body is not a JSON object",
                                   msg.schema)
            op, who = body.get("op"), msg.schema
            if msg.kind != CTL:
                return self._error(self._pub_state, msg.seq, "expected CTL on 'ctl'", who)
            if op == "hello":
                return self._hello(msg, body)
            if self._attached and who != self._master_id:
                return self._error(self._pub_state, msg.seq, "not the attached master", who)
            problem = self._check_seq(msg)
            if problem is not None:
                return self._error(self._pub_state, msg.seq, problem, who)
            try:
                values, reply = self._do(op, msg, body)
            except Exception as e:
                return self._error(self._pub_state, msg.seq, _describe(e), who)
            self._pub_state.put(codec.encode(REPLY, msg.seq, values, schema=who, body=reply))
            if op == "free":
                self._detach()

    def _hello(self, msg: codec.Message, body: dict) -> None:
        if self._attached:
            return self._error(self._pub_state, msg.seq,
                               f"'{self.name}' in run '{self.run}' is already attached to "
                               f"master {self._master}", msg.schema)
        self._attached, self._master = True, body.get("master", "?")
        self._master_id = msg.schema
        self._expected = msg.seq + 1
        self._pub_state.put(codec.encode(REPLY, msg.seq, schema=msg.schema, body={
            "description": description_to_json(self.component.description),
            "pid": os.getpid()}))

    def _do(self, op: str, msg: codec.Message, body: dict):
        c = self.component
        if op == "setup":
            c.setup_experiment(body["start"], body.get("stop"), body.get("tolerance"))
        elif op == "enter_init":
            c.enter_initialization_mode()
        elif op == "exit_init":
            c.exit_initialization_mode()
            self._prepare_fast()
            return self._outputs(), None
        elif op == "set":
            vt, vrs = VarType(body["type"]), body["vrs"]
            values = body["values"] if vt == VarType.STRING else \
                [_to_type(vt, x) for x in msg.values]
            c._setter(vt)(vrs, values)
        elif op == "get":
            vt, vrs = VarType(body["type"]), body["vrs"]
            values = c._getter(vt)(vrs)
            if vt == VarType.STRING:
                return (), {"values": list(values)}
            return [float(x) for x in values], None
        elif op == "get_state":
            for dead in body.get("free", ()):
                self._states.pop(dead, None)
            sid = max(self._states, default=0) + 1
            self._states[sid] = c.get_state()
            return (), {"id": sid}
        elif op == "set_state":
            c.set_state(self._states[body["id"]])
            return self._outputs(), None
        elif op == "safe_state":
            c.enter_safe_state()
        elif op == "terminate":
            c.terminate()
        elif op == "free":
            c.free()
        else:
            raise UserError(f"unknown operation {op!r}")
        return (), None

    def _on_master(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.DELETE:
            with self._lock:
                if self._attached and str(sample.key_expr).endswith(f"/{self._master_id:016x}"):
                    print(f"cosim serve {self.name}: master {self._master} disappeared; "
                          "safe state", file=sys.stderr, flush=True)
                    self.master_lost = True
                    try:
                        self.component.enter_safe_state()
                    except Exception as e:  # noqa: BLE001 - still free it
                        print(f"cosim serve {self.name}: safe state failed: {e}",
                              file=sys.stderr, flush=True)
                    try:
                        self.component.free()
                    except Exception:
                        pass
                    self._detach()

    def _detach(self) -> None:
        if self.once:
            self.stop()
            return
        try:
            self._new_component()
        except Exception as e:  # noqa: BLE001 - e.g. the FMU file went away: stop serving
            self._attached = False
            self._fast = None
            print(f"cosim serve {self.name}: cannot make a fresh component for the next "
                  f"master ({e}); exiting", file=sys.stderr, flush=True)
            self.stop()

    # ------------------------------------------------------------------
    def stop(self) -> None:
        self.stopped.set()
        self.session.put(self._in_key, WAKE, allowed_destination=zenoh.Locality.SESSION_LOCAL)

    def close(self) -> None:
        self.stop()
        self._stepper.join(2.0)
        self._token.undeclare()
        for s in self._subs:
            s.undeclare()
        self._pub_out.undeclare()
        self._pub_state.undeclare()


def _to_type(vt: VarType, x: float):
    if vt == VarType.INTEGER:
        return int(x)
    if vt == VarType.BOOLEAN:
        return bool(x)
    return x


def _describe(e: BaseException) -> str:
    if isinstance(e, (UserError, RuntimeError, ValueError, KeyError, ZeroDivisionError,
                      ArithmeticError)):
        return f"{type(e).__name__}: {e}"
    return "".join(traceback.format_exception_only(type(e), e)).strip()


def _watch_parent(server: "Server", interval: float = 0.5) -> None:
    parent = os.getppid()

    def loop():
        while not server.stopped.wait(interval):
            if os.getppid() != parent:
                server.master_lost = True
                server.stopped.set()
    threading.Thread(target=loop, daemon=True, name="cosim-parent-watch").start()


def serve(args) -> int:
    """Handler of ``cosim serve``."""
    from .session import config_endpoints, config_from_args, config_mode, open_session
    for value, what, opt in ((args.name, "component name", "--name"),
                             (args.run, "run id", "--run")):
        try:
            keys.check_chunk(value, what)
            if opt == "--name" and value == keys.TELEMETRY:
                raise UserError(f"component name '{keys.TELEMETRY}' is reserved on the bus")
        except UserError as e:
            raise UserError(e.message, opt) from None
    params = _parse_params(args)
    factory = lambda: make_component(args.name, args.type, args.fmu, params)  # noqa: E731
    factory().free()  # fail early (exit 2) on a bad type, FMU or parameter
    if args.listen is None and not args.connect and not args.zenoh_config:
        args.listen = [DEFAULT_LISTEN]
    cfg = config_from_args(args)
    session = open_session(cfg)
    try:
        server = Server(session, args.run, args.name, factory, once=args.once)
        if args.exit_with_parent:
            _watch_parent(server)
        where = _locators(config_mode(cfg), config_endpoints(cfg, "listen"),
                          config_endpoints(cfg, "connect"))
        print(f"cosim serve: '{args.name}' in run '{args.run}' ready on {where} "
              f"({keys.component_key(args.run, args.name, 'in')}), pid {os.getpid()}",
              file=sys.stderr, flush=True)
        try:
            while not server.stopped.wait(0.5):
                pass
        except KeyboardInterrupt:
            pass
        server.close()
        if args.log_file and server.master_lost:
            _remove(args.log_file)   # nobody is left to read it (or to remove it)
    finally:
        session.close()
    return 0


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _locators(mode: str, listen: list[str], connect: list[str]) -> str:
    """Where a server is reachable, for its ready line (the effective Zenoh config)."""
    if mode == "client":
        where = "no listener (Zenoh client)"
    elif listen:
        where = ", ".join(listen)
    else:
        where = "Zenoh's default listener (all interfaces, a free port)"
    if connect:
        where += "; connected to " + ", ".join(connect)
    return where


def _parse_params(args) -> dict:
    import json
    params: dict = {}
    if args.params_json:
        try:
            given = json.loads(args.params_json)
        except ValueError as e:
            raise UserError(f"not valid JSON: {e}", "--params-json") from None
        if not isinstance(given, dict):
            raise UserError(f"expected a JSON object of name: value, got {args.params_json!r}",
                            "--params-json")
        params.update(given)
    for item in args.param or ():
        k, sep, v = item.partition("=")
        if not sep or not k:
            raise UserError(f"expected NAME=VALUE, got {item!r}", "--param")
        import yaml
        params[k] = yaml.safe_load(v)
    return params


def add_parser(subparsers):
    import argparse
    from .session import add_arguments
    p = subparsers.add_parser("serve", help="serve one component on the Zenoh bus",
                              description=__doc__.split("\n\n")[0])
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--type", help="registered component type")
    what.add_argument("--fmu", help="path to an FMU (co-simulation)")
    p.add_argument("--name", required=True, help="name on the bus (and component name)")
    p.add_argument("--run", default="default", help="run id namespace (default: default)")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="parameter (value parsed as YAML); repeatable")
    p.add_argument("--params-json", metavar="JSON", help="parameters as a JSON object")
    p.add_argument("--once", action="store_true",
                   help="exit when the master frees the component or disappears")
    p.add_argument("--exit-with-parent", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--log-file", help=argparse.SUPPRESS)   # removed if the master vanishes
    add_arguments(p)
    p.set_defaults(func=serve)
    return p


def main(argv=None) -> int:
    """``python -m cosim.bus.server ...`` (what ``remote: true`` spawns): ``cosim serve ...``."""
    from ..cli import main as cosim_main
    return cosim_main(["serve", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
