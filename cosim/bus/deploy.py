"""Shared sessions, spawned servers and the scenario hook ``remote_from_scenario``.

A master process opens one *hub* session listening on a free loopback port;
servers spawned with ``remote: true`` connect to it. Servers already running
elsewhere (``remote: {name, endpoint}``) are reached through one session per
endpoint. Sessions are reference counted and closed when the last remote
component using them is freed.
"""

from __future__ import annotations

import atexit
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
from typing import Any, Mapping

import zenoh

from ..errors import UserError
from . import keys
from .remote import RemoteComponent, RemoteLost, RemoteNotFound
from .session import loopback_endpoint, make_config, open_session

DEFAULT_TIMEOUT = 10.0          # s, per exchange
DEFAULT_CONNECT_TIMEOUT = 20.0  # s, until the server is up

_lock = threading.Lock()
_sessions: dict[tuple, list] = {}   # key -> [session, refcount, endpoint]


def acquire_session(key: tuple, make) -> tuple[zenoh.Session, str | None]:
    """The shared session for ``key`` (made by ``make() -> (session, endpoint)``)."""
    with _lock:
        entry = _sessions.get(key)
        if entry is None:
            entry = _sessions[key] = [*make(), 0]
        entry[2] += 1
        return entry[0], entry[1]


def release_session(key: tuple) -> None:
    with _lock:
        entry = _sessions.get(key)
        if entry is None:
            return
        entry[2] -= 1
        if entry[2] <= 0:
            del _sessions[key]
            entry[0].close()


def close_all() -> None:
    """Close every shared session; remote components not freed are cut off.

    Runs at exit before Python joins its threads: Zenoh runs Python callbacks in
    threads of its own that end only with their session, so an open session
    would hang the interpreter's shutdown.
    """
    with _lock:
        entries = list(_sessions.values())
        _sessions.clear()
    for session, *_ in entries:
        try:
            session.close()
        except Exception:  # noqa: BLE001 - shutting down anyway
            pass


# threading._register_atexit runs before non-daemon threads are joined (as
# concurrent.futures uses it); atexit.register alone would run too late
getattr(threading, "_register_atexit", atexit.register)(close_all)


def _make_hub(attempts: int = 3):
    """A session on a free loopback port (another process may take the port between
    finding it free and binding it: then try another)."""
    for i in range(attempts):
        endpoint = loopback_endpoint()
        try:
            return open_session(listen=[endpoint]), endpoint
        except UserError:
            if i == attempts - 1:
                raise


def spawn_server(name: str, run: str, connect: str, type_name: str | None = None,
                 fmu: str | None = None, parameters: Mapping[str, Any] | None = None
                 ) -> subprocess.Popen:
    """Start ``cosim serve`` for one component as a child process."""
    cmd = [sys.executable, "-m", "cosim.bus.server", "--name", name, "--run", run,
           "--once", "--exit-with-parent", "--connect", connect,
           "--params-json", json.dumps(dict(parameters or {}))]
    cmd += ["--type", type_name] if type_name else ["--fmu", fmu]
    # the server removes its log itself if this master vanishes
    return spawn_process(cmd, "server", f"cosim-serve-{name}-", f"component '{name}'",
                         log_option="--log-file")


def spawn_process(cmd: list[str], what: str, log_prefix: str, where: str,
                  log_option: str | None = None) -> subprocess.Popen:
    """Start ``cmd`` as a child process logging to a temporary file (``proc.log_path``);
    ``log_option``: also pass the log's path to the child with this option."""
    log = tempfile.NamedTemporaryFile(prefix=log_prefix, suffix=".log", delete=False)
    if log_option:
        cmd = [*cmd, log_option, log.name]
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                                env={**os.environ, "PYTHONUNBUFFERED": "1"})
    except OSError as e:
        log.close()
        os.unlink(log.name)
        raise UserError(f"cannot start a {what} process ({' '.join(cmd[:3])}): {e}",
                        where) from None
    log.close()
    proc.log_path = log.name
    return proc


def stop_process(proc: subprocess.Popen, grace: float = 2.0) -> None:
    """Wait ``grace`` s for a spawned server to exit, then kill it; remove its log."""
    try:
        proc.wait(grace)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    path = getattr(proc, "log_path", None)
    if path and os.path.exists(path):
        os.unlink(path)


def _log_tail(proc: subprocess.Popen, n: int = 15) -> str:
    try:
        with open(proc.log_path) as f:
            return "".join(f.readlines()[-n:]).strip()
    except (OSError, AttributeError):
        return ""


def spawn_remote(name: str, run: str, type_name: str | None = None, fmu: str | None = None,
                 parameters: Mapping[str, Any] | None = None,
                 timeout: float = DEFAULT_TIMEOUT,
                 connect_timeout: float = DEFAULT_CONNECT_TIMEOUT) -> RemoteComponent:
    """Spawn a server on this host and connect to it; the server dies with ``free``."""
    key = ("hub",)
    session, endpoint = acquire_session(key, _make_hub)
    try:
        proc = spawn_server(name, run, endpoint, type_name, fmu, parameters)
    except BaseException:
        release_session(key)
        raise

    def on_free():
        try:
            stop_process(proc)
        finally:
            release_session(key)
    try:
        remote = RemoteComponent(name, session, run, timeout=timeout,
                                 connect_timeout=connect_timeout, on_free=on_free,
                                 alive_check=lambda: _check_process(proc, name))
    except BaseException:
        on_free()
        raise
    remote.process = proc
    return remote


def _check_process(proc: subprocess.Popen, name: str) -> None:
    code = proc.poll()
    if code is not None:
        tail = _log_tail(proc)
        raise RemoteNotFound(f"spawned server exited with status {code} before it was up"
                             + (f":\n{tail}" if tail else ""), name)


def connect_remote(name: str, run: str, endpoint: str | None = None,
                   server_name: str | None = None, config_file: str | None = None,
                   user: str | None = None, password: str | None = None,
                   timeout: float = DEFAULT_TIMEOUT,
                   connect_timeout: float = DEFAULT_CONNECT_TIMEOUT) -> RemoteComponent:
    """Connect to a server already running (``cosim serve``) at ``endpoint``.

    ``endpoint`` is the server's own listen endpoint or a router's; the master
    joins as a Zenoh client, which both route for.
    """
    key = ("connect", endpoint, config_file, user)

    def make():
        return _open_client(name, endpoint, config_file, user, password, connect_timeout)
    session, _ = acquire_session(key, make)
    try:
        return RemoteComponent(name, session, run, server_name=server_name, timeout=timeout,
                               connect_timeout=connect_timeout, identity=user,
                               on_free=lambda: release_session(key))
    except BaseException:
        release_session(key)
        raise


def _open_client(name: str, endpoint: str | None, config_file: str | None, user: str | None,
                 password: str | None, connect_timeout: float):
    """The master's session to a server or router (absent endpoint and refused session
    told apart by :func:`cosim.bus.session.open_session`)."""
    cfg = make_config(mode="client" if endpoint else "peer",
                      connect=[endpoint] if endpoint else None, listen=[] if endpoint else None,
                      config_file=config_file, user=user, password=password,
                      connect_timeout=connect_timeout if endpoint or config_file else None)
    try:
        return open_session(cfg), endpoint
    except UserError as e:
        raise RemoteNotFound(f"cannot reach the bus at {endpoint or config_file}: "
                             f"{e.message}", name) from None


def remote_from_scenario(name: str, spec: Mapping[str, Any], run_id: str,
                         base_dir: str | os.PathLike = ".") -> RemoteComponent:
    """Build a remote component from one component's scenario mapping.

    ``remote: true`` spawns ``cosim serve`` on this host with the component's
    ``type:``/``fmu:`` and ``parameters:``; ``remote: {name, endpoint, run,
    config, user, password_env, timeout, connect_timeout}`` connects to a server
    already running (default name: the component's, default run: ``run_id``);
    ``parameters:`` are then set on it before initialization.
    """
    if hasattr(spec, "model_dump"):
        spec = spec.model_dump()
    where = f"components.{name}"
    remote = spec.get("remote")
    params = dict(spec.get("parameters") or {})
    keys.check_chunk(run_id, "run id")
    if remote is True:
        type_name, fmu = spec.get("type"), spec.get("fmu")
        if (type_name is None) == (fmu is None):
            raise UserError("a remote component needs exactly one of type: or fmu:", where)
        if fmu is not None:
            if not (os.path.isabs(fmu) or os.path.exists(fmu)):   # the builder may have joined
                fmu = os.path.join(base_dir, fmu)
            fmu = os.path.abspath(fmu)
            if not os.path.exists(fmu):
                raise UserError(f"FMU not found: {fmu}", f"{where}.fmu")
        keys.check_chunk(name, "component name")
        try:
            return spawn_remote(name, run_id, type_name, fmu, params)
        except RemoteNotFound as e:   # at build time: a located input error (exit 2)
            raise UserError(e.message, where) from None
    if not isinstance(remote, Mapping):
        raise UserError(f"remote: expected true or a mapping, got {remote!r}", f"{where}.remote")
    known = {"name", "endpoint", "run", "config", "user", "password_env", "timeout",
             "connect_timeout"}
    unknown = set(remote) - known
    if unknown:
        raise UserError(f"unknown key(s) {', '.join(sorted(unknown))}; expected "
                        f"{', '.join(sorted(known))}", f"{where}.remote")
    for k in ("name", "endpoint", "run", "config", "user", "password_env"):
        if remote.get(k) is not None and not isinstance(remote[k], str):
            raise UserError(f"'{k}' must be a string, got {remote[k]!r}",
                            f"{where}.remote.{k}")
    for k, what in (("name", "component name"), ("run", "run id")):
        if remote.get(k) is not None:
            try:
                keys.check_chunk(remote[k], what)
            except UserError as e:
                raise UserError(e.message, f"{where}.remote.{k}") from None
    timeouts = {}
    for k, default in (("timeout", DEFAULT_TIMEOUT), ("connect_timeout", DEFAULT_CONNECT_TIMEOUT)):
        value = remote.get(k, default)
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not ok or not 0 < value < float("inf"):
            raise UserError(f"'{k}' must be a time in seconds > 0, got {value!r}",
                            f"{where}.remote.{k}")
        timeouts[k] = float(value)
    endpoint, config = remote.get("endpoint"), remote.get("config")
    if not endpoint and not config:
        raise UserError("give endpoint: (e.g. tcp/10.0.0.5:7447) or config: (a Zenoh "
                        "config file)", f"{where}.remote")
    if config:
        config = os.path.join(base_dir, config)
    password = None
    if remote.get("password_env"):
        password = os.environ.get(remote["password_env"])
        if password is None:
            raise UserError(f"environment variable {remote['password_env']} is not set",
                            f"{where}.remote.password_env")
    try:
        comp = connect_remote(name, str(remote.get("run", run_id)), endpoint,
                              server_name=remote.get("name"), config_file=config,
                              user=remote.get("user"), password=password,
                              timeout=timeouts["timeout"],
                              connect_timeout=timeouts["connect_timeout"])
    except RemoteNotFound as e:
        raise UserError(e.message, f"{where}.remote") from None
    if params:
        try:
            _set_parameters(comp, params, where)
        except BaseException:
            comp.free()
            raise
    return comp


def _set_parameters(comp: RemoteComponent, params: Mapping[str, Any], where: str) -> None:
    """Set scenario ``parameters:`` on a connected server; a bad one is a located UserError."""
    from ..component import Causality, ComponentError, VarType
    for key, value in params.items():
        at = f"{where}.parameters.{key}"
        try:
            var = comp.description.variable(key)
        except KeyError as e:
            raise UserError(e.args[0], at) from None
        if var.causality not in (Causality.PARAMETER, Causality.INPUT, Causality.LOCAL):
            raise UserError(f"'{key}' is {var.causality.value}; only parameters, inputs and "
                            "locals take a start value", at)
        try:
            if var.type == VarType.REAL:
                if isinstance(value, bool):
                    raise TypeError(value)
                value = float(value)
            elif var.type == VarType.INTEGER:
                if isinstance(value, float) and not value.is_integer():
                    raise ValueError(value)
                value = int(value)
            elif var.type == VarType.BOOLEAN:
                value = bool(value)
            else:
                value = str(value)
        except (TypeError, ValueError):
            raise UserError(f"'{key}' expects a {var.type.value}, got {value!r}", at) from None
        try:
            comp.set({key: value})
        except ComponentError as e:
            if isinstance(e, RemoteLost):
                raise
            raise UserError(f"the server rejected {key} = {value!r}: {e.message}", at) from None
