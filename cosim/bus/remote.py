"""``RemoteComponent``: a component served by ``cosim serve``, seen as a local one.

Each macro step is one lockstep exchange: ``do_step`` sends a STEP (t, dt and
the inputs cached by ``set_real``) and waits for the OUTPUTS, which
``get_real`` then returns from the cache. ``do_step_begin``/``do_step_end``
split that so Jacobi overlaps remote components. Lifecycle calls are CTL
round trips. Replies are matched by sequence number; a mismatch, an ERROR, no
reply within ``timeout`` or the loss of the server's liveliness token raise
:class:`ComponentError` / :class:`RemoteLost` naming the component.
"""

from __future__ import annotations

import itertools
import operator
import os
import queue
import secrets
import threading
import time
import weakref
from typing import Any, Sequence

import zenoh

from ..component import Causality, Component, ComponentError, VarType
from . import codec, keys
from .codec import CTL, ERROR, MAGIC, OUTPUTS, REPLY, STEP, VERSION, WAKE
from .protocol import description_from_json, from_wire, wire_schema, wire_variables

_LOST = object()
HELLO_TIMEOUT = 5.0   # s: an idle server that is up answers hello in milliseconds
_masters = itertools.count(1)


class _Watchdog:
    """One thread per process: wakes remote components whose step outlived its timeout."""

    def __init__(self, period: float = 0.1):
        self.period = period
        self._items: weakref.WeakSet = weakref.WeakSet()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None

    def watch(self, remote: "RemoteComponent") -> None:
        with self._lock:
            self._items.add(remote)
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, daemon=True,
                                                name="cosim-bus-watchdog")
                self._thread.start()

    def forget(self, remote: "RemoteComponent") -> None:
        with self._lock:
            self._items.discard(remote)

    def _run(self) -> None:
        while True:
            time.sleep(self.period)
            now = time.monotonic()
            with self._lock:
                items = list(self._items)
            for r in items:
                d = r._deadline
                if d is not None and now > d and r._woken != d:
                    r._woken = d     # once per step; the deadline itself stays (no race
                    r._wake()        # with a do_step_begin setting the next one)


_watchdog = _Watchdog()


class RemoteLost(ComponentError):
    """The server of a remote component is gone or stopped answering (``cosim run`` exit 4)."""

    exit_code = 4


class RemoteNotFound(RemoteLost):
    """No server with that name answered within the connect timeout."""


class RemoteState:
    """Handle of a state snapshot kept by the server."""

    def __init__(self, remote: "RemoteComponent", sid: int):
        self.remote, self.id = remote, sid

    def __del__(self):  # freed on the server with the next get_state (never from GC)
        self.remote._dead_states.append(self.id)


class RemoteComponent(Component):
    """Component ``name`` served as ``server_name`` in run ``run`` on ``session``."""

    def __init__(self, name: str, session: zenoh.Session, run: str,
                 server_name: str | None = None, timeout: float = 10.0,
                 connect_timeout: float = 10.0, on_free=None, alive_check=None,
                 identity: str | None = None):
        self.name = name
        self.identity = identity   # the Zenoh user this master authenticated as, if any
        self.server_name = server = server_name or name
        self.run = run
        self.timeout = timeout
        self._session = session
        self._on_free = on_free
        self._seq = 0
        self._pending: int | None = None
        self._init_mode = False
        self._lost: str | None = None
        self._dead_states: list[int] = []
        self._up = threading.Event()
        self._q: queue.SimpleQueue = queue.SimpleQueue()
        key = lambda ch: keys.component_key(run, server, ch)  # noqa: E731
        self._where = f"'{server}' in run '{run}'"
        opts = dict(express=True, congestion_control=zenoh.CongestionControl.BLOCK)
        self._pub_in = session.declare_publisher(key("in"), **opts)
        self._pub_ctl = session.declare_publisher(key("ctl"), **opts)
        put = self._q.put
        self._id = secrets.randbits(63) | 1
        mine = self._id.to_bytes(8, "little")

        def on_state(sample):  # replies to other masters (e.g. a refused hello) are not ours
            data = sample.payload.to_bytes()
            if data[36:44] == mine:
                put(data)
        self._out_key = key("out")
        self._out = session.declare_subscriber(self._out_key)
        self._deadline: float | None = None
        self._woken: float | None = None
        self._subs = [self._out, session.declare_subscriber(key("state"), on_state),
                      session.liveliness().declare_subscriber(key("alive"), self._on_alive,
                                                              history=True)]
        self._token = session.liveliness().declare_token(
            keys.master_token_key(run, server, self._id))
        _watchdog.watch(self)
        try:
            self._connect(connect_timeout, alive_check)
        except BaseException:
            self._close_bus()
            raise

    def _connect(self, connect_timeout: float, alive_check) -> None:
        deadline = time.monotonic() + connect_timeout
        while not self._up.wait(0.05 if alive_check else connect_timeout):
            if alive_check is not None:
                alive_check()
            if time.monotonic() >= deadline:
                break
        if not self._up.is_set():
            raise RemoteNotFound(f"no server {self._where} on the bus within "
                                 f"{connect_timeout:g} s (start one with `cosim serve "
                                 f"--name {self.server_name} --run {self.run} ...`)", self.name)
        master = f"{os.getpid()}.{next(_masters)}"
        hello_timeout = min(self.timeout, HELLO_TIMEOUT)
        try:
            reply = self._ctl("hello", {"master": master}, timeout=hello_timeout).json()
        except RemoteNotFound:
            raise
        except RemoteLost as e:
            if self._lost is None or not self._lost.startswith("no reply"):
                raise
            who = f"identity '{self.identity}'" if self.identity else "this session"
            raise RemoteNotFound(
                f"server {self._where} is on the bus but did not answer hello within "
                f"{hello_timeout:g} s: the bus's access control probably denies {who} puts "
                f"on {keys.component_key(self.run, self.server_name, 'ctl')} (only the "
                "master identity may steer, see examples/zenoh/README.md), or the server "
                "is stuck", self.name) from e
        except ComponentError as e:   # e.g. busy with another master: not usable at start
            raise RemoteNotFound(e.message, self.name) from None
        self.description = description_from_json(reply["description"])
        self.server_pid = reply.get("pid")
        md = self.description
        self._in_vars = wire_variables(md, Causality.INPUT)
        self._out_vars = wire_variables(md, Causality.OUTPUT)
        self._in_index = {v.vr: i for i, v in enumerate(self._in_vars)}
        self._out_index = {v.vr: i for i, v in enumerate(self._out_vars)}
        self._in_schema = wire_schema(self._in_vars)
        self._out_schema = wire_schema(self._out_vars)
        self._n_step = 2 + len(self._in_vars)
        self._step_struct = codec.message_struct(self._n_step)
        self._out_struct = codec.message_struct(len(self._out_vars))
        self._inputs = [float(v.start) if isinstance(v.start, (int, float)) else 0.0
                        for v in self._in_vars]
        self._outputs = [float(v.start) if isinstance(v.start, (int, float)) else 0.0
                         for v in self._out_vars]

    def _on_alive(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            self._up.set()
        elif self._up.is_set():
            self._lost = "server disappeared (its liveliness token was dropped)"
            self._q.put(_LOST)
            self._wake()

    def _wake(self) -> None:
        """Unblock a ``do_step_end`` waiting on the out channel (loss or timeout)."""
        try:
            self._session.put(self._out_key, WAKE,
                              allowed_destination=zenoh.Locality.SESSION_LOCAL)
        except Exception:  # the session is closing
            pass

    # exchanges ---------------------------------------------------------
    def _wait(self, seq: int, what: str, time_s: float | None = None,
              first: Any = False, timeout: float | None = None) -> codec.Message:
        """The reply to request ``seq`` within ``timeout`` s (default :attr:`timeout`);
        ``first``: an item already taken off the queue (None: the queue was found empty
        after the timeout)."""
        timeout = self.timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        while True:
            try:
                if first is False:
                    item = self._q.get(timeout=max(0.0, deadline - time.monotonic()))
                else:
                    item, first = first, False
                    if item is None:
                        raise queue.Empty
            except queue.Empty:
                self._lost = f"no reply within {timeout:g} s"
                raise RemoteLost(f"no reply from server {self._where} to {what} within "
                                 f"{timeout:g} s", self.name, time_s) from None
            if item is _LOST:
                # liveliness and replies come on different threads: a reply sent just
                # before the server went away (e.g. to free) may still be on its way
                try:
                    item = self._q.get(timeout=0.05)
                except queue.Empty:
                    item = None
                if item is None or item is _LOST:
                    self._q.put(_LOST)
                    raise RemoteLost(f"server {self._where}: {self._lost}", self.name, time_s)
                self._q.put(_LOST)
            try:
                msg = codec.decode(item)
            except codec.CodecError as e:
                raise ComponentError(f"bad message from server {self._where}: {e}",
                                     self.name, time_s) from None
            if msg.seq == seq:
                break
            if msg.kind == ERROR and msg.seq == 0:  # the server could not even decode ours
                break
            raise ComponentError(f"sequence error: reply seq {msg.seq} to request seq {seq} "
                                 f"({what}); a message was lost or duplicated", self.name, time_s)
        if msg.kind == ERROR:
            err = (msg.json() or {}).get("error", "unknown error")
            raise ComponentError(f"{what} failed on server {self._where}: {err}", self.name, time_s)
        return msg

    def _check_alive(self, time_s: float | None = None) -> None:
        if self._lost is not None:
            raise RemoteLost(f"server {self._where}: {self._lost}", self.name, time_s)

    def _ctl(self, op: str, body: dict | None = None, values: Sequence[float] = (),
             timeout: float | None = None) -> codec.Message:
        self._check_alive()
        if self._pending is not None:  # a Jacobi step abandoned after another one failed
            try:
                self.do_step_end()
            except RemoteLost:
                raise
            except ComponentError:
                pass
        self._seq += 1
        self._pub_ctl.put(codec.encode(CTL, self._seq, values, schema=self._id,
                                       body={"op": op, **(body or {})}))
        msg = self._wait(self._seq, op, timeout=timeout)
        if msg.kind != REPLY:
            raise ComponentError(f"{op}: expected REPLY, got {codec.KIND_NAMES[msg.kind]}", self.name)
        return msg

    # lifecycle ---------------------------------------------------------
    def setup_experiment(self, start=0.0, stop=None, tolerance=None):
        self._ctl("setup", {"start": start, "stop": stop, "tolerance": tolerance})

    def enter_initialization_mode(self):
        self._ctl("enter_init")
        self._init_mode = True

    def exit_initialization_mode(self):
        self._outputs = list(self._ctl("exit_init").values)
        self._init_mode = False

    def do_step(self, t, dt):
        self.do_step_begin(t, dt)
        self.do_step_end()

    def do_step_begin(self, t: float, dt: float) -> None:
        """Send the STEP; :meth:`do_step_end` waits for the outputs."""
        self._check_alive(t)
        if self._pending is not None:
            raise ComponentError("do_step_begin twice without do_step_end", self.name, t)
        self._seq = seq = self._seq + 1
        self._pending, self._t = seq, t
        self._deadline = time.monotonic() + self.timeout
        self._pub_in.put(self._step_struct.pack(MAGIC, VERSION, STEP, 0, self._n_step, seq,
                                                round(t * 1e9), round(dt * 1e9),
                                                self._in_schema, t, dt, *self._inputs))

    def do_step_end(self) -> None:
        seq, self._pending = self._pending, None
        if seq is None:
            raise ComponentError("do_step_end without do_step_begin", self.name)
        while True:
            data = self._out.recv().payload.to_bytes()   # blocks in Zenoh, GIL released
            if len(data) == self._out_struct.size:   # hot path: the expected OUTPUTS
                f = self._out_struct.unpack(data)
                if (f[0] == MAGIC and f[1] == VERSION and f[2] == OUTPUTS and f[5] == seq
                        and f[8] == self._out_schema):
                    self._deadline = None
                    self._outputs = f[9:]
                    if f[3] & codec.END:
                        self._ended(f[6])
                    return
            if data != WAKE:
                break
            # a wake meant for an earlier step (the watchdog fired as its reply came in)
            # says nothing about this one: only a loss or this step's deadline counts
            deadline = self._deadline
            if self._lost is None and deadline is not None and time.monotonic() <= deadline:
                continue
            self._deadline = None
            if self._lost is None:
                self._lost = f"no reply within {self.timeout:g} s"
            raise RemoteLost(f"server {self._where}: {self._lost} (step)", self.name, self._t)
        self._deadline = None
        msg = self._wait(seq, "step", self._t, first=data)   # anything else: full checks
        if msg.kind != OUTPUTS or msg.schema != self._out_schema \
                or len(msg.values) != len(self._outputs):
            raise ComponentError(f"step: reply is not the expected OUTPUTS "
                                 f"({codec.KIND_NAMES[msg.kind]}, {len(msg.values)} values)",
                                 self.name, self._t)
        self._outputs = list(msg.values)
        if msg.flags & codec.END:
            self._ended(msg.t_ns)

    end_requests: list | None = None  # set by the execution: (name, t_end s) ends the run

    def _ended(self, t_ns: int) -> None:
        """The served component asked to end the run at ``t_ns`` (an FMU's terminate)."""
        if self.end_requests is None:
            raise ComponentError(f"server {self._where}: the component requested to "
                                 "terminate the simulation", self.name, t_ns / 1e9)
        self.end_requests.append((self.name, t_ns / 1e9))

    def enter_safe_state(self):
        if self._lost is None:
            self._ctl("safe_state")

    def terminate(self):
        if self._lost is None:
            self._ctl("terminate")

    def free(self):
        try:
            if self._lost is None and self._token is not None:
                self._ctl("free")
        finally:
            try:
                self._close_bus()
            finally:   # even if the session is already closed: stop the spawned server
                if self._on_free is not None:
                    on_free, self._on_free = self._on_free, None
                    on_free()

    def _close_bus(self) -> None:
        _watchdog.forget(self)
        if self._token is None:
            return
        self._token.undeclare()
        self._token = None
        for s in self._subs:
            s.undeclare()
        self._pub_in.undeclare()
        self._pub_ctl.undeclare()

    # values --------------------------------------------------------------
    def _set(self, vt: VarType, vrs, values) -> None:
        if vt != VarType.STRING and not self._init_mode:
            idx = self._in_index
            if all(vr in idx for vr in vrs):
                inputs = self._inputs
                for vr, x in zip(vrs, values):
                    inputs[idx[vr]] = float(x)
                return
        vrs, values = list(vrs), list(values)
        if vt == VarType.STRING:
            self._ctl("set", {"type": vt.value, "vrs": vrs, "values": values})
            return
        for vr, x in zip(vrs, values):
            i = self._in_index.get(vr)
            if i is not None:
                self._inputs[i] = float(x)
        self._ctl("set", {"type": vt.value, "vrs": vrs}, [float(x) for x in values])

    def _get(self, vt: VarType, vrs) -> list:
        if vt != VarType.STRING and not self._init_mode:
            idx = self._out_index
            try:
                out = [self._outputs[idx[vr]] for vr in vrs]
            except KeyError:
                pass
            else:
                return out if vt == VarType.REAL else [from_wire(vt, x) for x in out]
        msg = self._ctl("get", {"type": vt.value, "vrs": list(vrs)})
        if vt == VarType.STRING:
            return list(msg.json()["values"])
        return [from_wire(vt, x) for x in msg.values]

    def set_real(self, vrs, values):
        self._set(VarType.REAL, vrs, values)

    def get_real(self, vrs):
        return self._get(VarType.REAL, vrs)

    def set_integer(self, vrs, values):
        self._set(VarType.INTEGER, vrs, values)

    def get_integer(self, vrs):
        return self._get(VarType.INTEGER, vrs)

    def set_boolean(self, vrs, values):
        self._set(VarType.BOOLEAN, vrs, values)

    def get_boolean(self, vrs):
        return self._get(VarType.BOOLEAN, vrs)

    def set_string(self, vrs, values):
        self._set(VarType.STRING, vrs, values)

    def get_string(self, vrs):
        return self._get(VarType.STRING, vrs)

    def reader(self, vtype, vrs):
        idx = self._out_index
        if vtype == VarType.STRING or not all(vr in idx for vr in vrs):
            return super().reader(vtype, vrs)
        pos = [idx[vr] for vr in vrs]
        if vtype != VarType.REAL:
            return lambda: [from_wire(vtype, self._outputs[i]) for i in pos]
        if len(pos) == 1:
            p = pos[0]
            return lambda: (self._outputs[p],)
        get = operator.itemgetter(*pos)
        return lambda: get(self._outputs)

    def writer(self, vtype, vrs):
        idx = self._in_index
        if vtype == VarType.STRING or not all(vr in idx for vr in vrs):
            return super().writer(vtype, vrs)
        pos = [idx[vr] for vr in vrs]
        inputs = self._inputs

        def write(values):
            for i, x in zip(pos, values):
                inputs[i] = float(x)
        return write

    # state ---------------------------------------------------------------
    def get_state(self) -> Any:
        if not self.can_get_and_set_state:
            return super().get_state()
        dead, self._dead_states[:] = list(self._dead_states), []
        reply = self._ctl("get_state", {"free": dead}).json()
        return RemoteState(self, reply["id"])

    def set_state(self, state: Any) -> None:
        if not isinstance(state, RemoteState) or state.remote is not self:
            raise ComponentError("set_state: not a state of this remote component", self.name)
        self._outputs = list(self._ctl("set_state", {"id": state.id}).values)
