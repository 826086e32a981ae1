"""Opening Zenoh sessions for the cosim bus.

Defaults are safe for one host: peer mode, multicast and gossip scouting off,
listening on ``tcp/127.0.0.1:0`` (loopback, any free port) and connecting only to
explicit endpoints; Zenoh's low-latency unicast transport (:data:`LOW_LATENCY`). ``mode="router"`` opens a router (several hosts; there is no
zenohd binary on the registries here). A user config file
(:meth:`zenoh.Config.from_file`) is used as is; only options given explicitly
here are applied on top of it. User/password auth and TLS are plain Zenoh
config, see ``examples/zenoh/``.
"""

from __future__ import annotations

import atexit
import json
import os
import re
import socket
import threading
import time
from typing import Sequence

import zenoh

from ..errors import UserError

LOOPBACK_ANY_PORT = "tcp/127.0.0.1:0"

# Zenoh's low-latency unicast transport: a message goes to the link without the
# batching pipeline's queue (lockstep STEP/OUTPUTS exchanges gain most); it needs
# QoS off. On in cosim's default config (COSIM_ZENOH_LOWLATENCY=0 switches it off,
# e.g. to compare), never added to a user's config file. Sessions with and without
# it still talk (checked in tests/bus).
LOW_LATENCY = {"transport/unicast/lowlatency": True, "transport/unicast/qos/enabled": False}
LOW_LATENCY_ENV = "COSIM_ZENOH_LOWLATENCY"


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that is free right now (bind port 0 and release it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def loopback_endpoint(port: int | None = None) -> str:
    return f"tcp/127.0.0.1:{free_port() if port is None else port}"


def make_config(mode: str = "peer", listen: Sequence[str] | None = None,
                connect: Sequence[str] | None = None, config_file: str | None = None,
                user: str | None = None, password: str | None = None,
                dictionary_file: str | None = None,
                connect_timeout: float | None = None) -> zenoh.Config:
    """A Zenoh config; see the module docstring for the defaults.

    ``user``/``password`` authenticate this session to the ones it connects to;
    ``dictionary_file`` (lines ``user:password``) is what it checks incoming
    sessions against. ``connect_timeout`` (s) makes opening fail if an endpoint
    in ``connect`` cannot be reached (or refuses the credentials) in that time.
    """
    if mode not in ("peer", "router", "client"):
        raise UserError(f"Zenoh mode {mode!r}; expected peer, router or client")
    if config_file is not None:
        if not os.path.isfile(config_file):
            raise UserError("Zenoh config file not found", config_file)
        try:
            cfg = zenoh.Config.from_file(config_file)
        except Exception as e:  # zenoh raises ZError with the parser's message
            raise UserError(f"invalid Zenoh config: {zenoh_message(e)}", config_file) from None
        explicit_mode = mode != "peer"
        if listen is None:
            _warn_if_exposed(cfg, config_file, mode if explicit_mode else config_mode(cfg))
    else:
        cfg = zenoh.Config()
        explicit_mode = True
        _insert(cfg, "scouting/multicast/enabled", False)
        _insert(cfg, "scouting/gossip/enabled", False)
        if os.environ.get(LOW_LATENCY_ENV, "1") != "0":
            for key, value in LOW_LATENCY.items():
                _insert(cfg, key, value)
        if listen is None:
            listen = [] if mode == "client" else [LOOPBACK_ANY_PORT]
        if connect is None:
            connect = []
    if explicit_mode:
        _insert(cfg, "mode", mode)
    if listen is not None:
        _insert(cfg, "listen/endpoints", list(listen))
    if connect is not None:
        _insert(cfg, "connect/endpoints", list(connect))
    if connect_timeout is not None and (connect or config_file is not None):
        _insert(cfg, "connect/timeout_ms", int(connect_timeout * 1000))
        _insert(cfg, "connect/exit_on_failure", True)
    usrpwd = {}
    if user is not None or password is not None:
        if not (user and password):
            raise UserError("Zenoh authentication needs both a user and a password")
        usrpwd.update(user=user, password=password)
    if dictionary_file is not None:
        if not os.path.isfile(dictionary_file):
            raise UserError("Zenoh credentials dictionary not found", dictionary_file)
        usrpwd["dictionary_file"] = os.path.abspath(dictionary_file)
    if usrpwd:
        _insert(cfg, "transport/auth/usrpwd", usrpwd)
    return cfg


def config_mode(cfg: zenoh.Config) -> str:
    """The Zenoh mode of ``cfg`` (Zenoh's default: peer)."""
    return json.loads(cfg.get_json("mode") or "null") or "peer"


def _warn_if_exposed(cfg: zenoh.Config, config_file: str, mode: str) -> None:
    """A config file used as is may leave Zenoh's defaults (all interfaces, multicast on): say
    so. A client listens on nothing, whatever its listen endpoints say."""
    import logging
    log = logging.getLogger("cosim.bus")
    flat = config_endpoints(cfg, "listen")
    if mode != "client" and (not flat or any("[::]" in e or "0.0.0.0" in e for e in flat)):
        log.warning("%s: listen endpoints not restricted (%s): Zenoh listens on all "
                    "interfaces; set listen.endpoints to tcp/127.0.0.1:PORT to stay on loopback",
                    config_file, flat or "default")
    if json.loads(cfg.get_json("scouting/multicast/enabled") or "null") is not False:
        log.warning("%s: multicast scouting is not switched off "
                    "(scouting.multicast.enabled: false)", config_file)


REFUSAL_TIMEOUT = 5.0   # s: a listening Zenoh endpoint answers a session in far less


def config_endpoints(cfg: zenoh.Config, what: str = "connect") -> list[str]:
    """The ``connect`` (or ``listen``) endpoints of ``cfg`` (a per-mode mapping flattened)."""
    value = json.loads(cfg.get_json(f"{what}/endpoints") or "null")
    if isinstance(value, dict):
        return [e for v in value.values() for e in (v if isinstance(v, list) else [v])]
    return list(value or [])


_SOCKET_ENDPOINT = re.compile(r"^(?:tcp|tls)/(?:\[([^\]]+)\]|([^:/\[\]]+)):(\d+)")


def listening(endpoint: str, timeout: float = 0.5) -> bool | None:
    """Whether something accepts TCP connections at a ``tcp/``/``tls/`` endpoint (None: not
    a socket endpoint this can probe, e.g. udp or unixsock)."""
    m = _SOCKET_ENDPOINT.match(endpoint)
    if not m:
        return None
    host, port = m.group(1) or m.group(2), int(m.group(3))
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return True
    except OSError:
        return False


def wait_listening(endpoints: Sequence[str], timeout: float) -> bool | None:
    """Poll ``endpoints`` until one accepts a connection (True), ``timeout`` s pass
    (False) or one cannot be probed (None)."""
    deadline = time.monotonic() + timeout
    while True:
        states = [listening(e, 0.5) for e in endpoints]
        if not states or None in states:
            return None
        if any(states):
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.1)


_RUST_LOCATION = re.compile(r"\s+at /\S+\.rs:\d+\.?")
_JSON5_MSG = re.compile(r'Json5Err\(Message \{ msg: "(.*?)(?:\s+at /\S+\.rs:\d+\.?)?", '
                        r'location: (?:None|Some\(Location \{[^}]*\}\)) \}\)')


def zenoh_message(e: BaseException) -> str:
    """Zenoh's error text without the Rust source locations and Debug wrappers."""
    text = str(e)
    text = _JSON5_MSG.sub(lambda m: m.group(1), text)
    return _RUST_LOCATION.sub("", text).strip()


_OPTION = {"listen/endpoints": "--listen", "connect/endpoints": "--connect", "mode": "--mode"}


def _insert(cfg: zenoh.Config, key: str, value) -> None:
    try:
        cfg.insert_json5(key, json.dumps(value))
    except Exception as e:
        raise UserError(f"cannot set Zenoh config {key} = {value!r}: {zenoh_message(e)}",
                        _OPTION.get(key)) from None


_opened: list[zenoh.Session] = []


def _close_opened() -> None:
    """At exit, before Python joins its threads: close what :func:`open_session` opened
    (Zenoh's callback threads end only with their session)."""
    while _opened:
        s = _opened.pop()
        try:
            if not s.is_closed():
                s.close()
        except Exception:  # noqa: BLE001 - shutting down anyway
            pass


# threading._register_atexit runs before non-daemon threads are joined (as
# concurrent.futures uses it); atexit.register alone would run too late
getattr(threading, "_register_atexit", atexit.register)(_close_opened)


def _probe(cfg: zenoh.Config) -> tuple[list[str], bool | None]:
    """For a config that must connect within a timeout (``connect_timeout``): wait up to
    that timeout for a ``tcp/``/``tls/`` connect endpoint to accept connections. None
    listening is a UserError ("nothing listens"); one listening shortens the timeout to
    :data:`REFUSAL_TIMEOUT`, since a session it refuses (credentials, certificate) would
    only be retried until the timeout. Returns (endpoints, listening or None)."""
    timeout_ms = json.loads(cfg.get_json("connect/timeout_ms") or "null")
    if not (json.loads(cfg.get_json("connect/exit_on_failure") or "null") is True
            and isinstance(timeout_ms, (int, float)) and timeout_ms > 0):
        return [], None
    targets = config_endpoints(cfg)
    up = wait_listening(targets, timeout_ms / 1000) if targets else None
    if up is False:
        raise UserError(f"nothing listens at {', '.join(targets)} within {timeout_ms / 1000:g} "
                        "s (is the server or router running, on that address?)")
    if up:
        cfg.insert_json5("connect/timeout_ms", str(int(min(timeout_ms,
                                                           REFUSAL_TIMEOUT * 1000))))
    return targets, up


def open_session(config: zenoh.Config | None = None, **options) -> zenoh.Session:
    """Open a session from ``config`` or from :func:`make_config` ``options``.

    With a connect timeout (``make_config(connect_timeout=...)``) an absent endpoint and
    a refused session are told apart (see :func:`_probe`). Sessions still open at exit are
    closed (an open one would hang shutdown).
    """
    cfg = config if config is not None else make_config(**options)
    targets, up = _probe(cfg)
    try:
        session = zenoh.open(cfg)
    except Exception as e:
        if up:
            user = json.loads(cfg.get_json("transport/auth/usrpwd/user") or "null")
            raise UserError(f"{', '.join(targets)} accepts connections but refused the Zenoh "
                            f"session: wrong user/password"
                            f"{' for ' + repr(user) if user else ' or none given'}, a TLS "
                            "certificate it does not accept, or not a Zenoh endpoint") from None
        ep = options.get("connect") or options.get("listen") or ""
        raise UserError(f"cannot open Zenoh session{' on ' + ', '.join(ep) if ep else ''}: "
                        f"{zenoh_message(e)}") from None
    _opened[:] = [s for s in _opened if not s.is_closed()]
    _opened.append(session)
    return session


def add_arguments(parser) -> None:
    """Bus options shared by ``cosim serve`` and ``cosim monitor``."""
    g = parser.add_argument_group("bus")
    g.add_argument("--listen", action="append", metavar="ENDPOINT",
                   help=f"Zenoh endpoint to listen on (repeatable; default {LOOPBACK_ANY_PORT} "
                        "unless --zenoh-config is given)")
    g.add_argument("--connect", action="append", metavar="ENDPOINT",
                   help="Zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    g.add_argument("--mode", choices=("peer", "router", "client"), default="peer")
    g.add_argument("--zenoh-config", metavar="FILE",
                   help="Zenoh config file (JSON5), used as is")
    g.add_argument("--user", help="Zenoh user name (usrpwd auth)")
    g.add_argument("--password-env", metavar="VAR",
                   help="environment variable holding the Zenoh password")
    g.add_argument("--auth-dictionary", metavar="FILE",
                   help="file of user:password lines that incoming sessions must match")


def config_from_args(args) -> zenoh.Config:
    password = None
    if args.password_env:
        password = os.environ.get(args.password_env)
        if password is None:
            raise UserError(f"environment variable {args.password_env} is not set",
                            "--password-env")
    return make_config(mode=args.mode, listen=args.listen, connect=args.connect,
                       config_file=args.zenoh_config, user=args.user, password=password,
                       dictionary_file=args.auth_dictionary,
                       connect_timeout=10.0 if args.connect else None)
