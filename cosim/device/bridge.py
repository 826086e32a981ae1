"""``DeviceBridge``: the process next to the hardware (``cosim device CONFIG``).

It runs at its own ``rate`` on its own clock; every tick (:meth:`DeviceBridge.tick`)
it takes the newest COMMAND that arrived (older ones are superseded), checks it
against the command limits (:class:`cosim.safety.Limit`, plus the ranges the
driver declares), hands it to the driver, reads a sample and publishes it with
the seq of the last command applied (ack: in effect, for a driver that reports
it, :meth:`cosim.device.driver.Driver.in_effect`; else handed over) and its state
flags.

Safe state, on the device side and without the master:

* before the first command: the safe command is applied at open;
* **watchdog**: no command for ``watchdog`` s (master killed, network cut) ->
  the safe command, flag WATCHDOG; the next command resumes;
* a command with the SAFE flag (the master's safe state) -> the safe command;
* a command breaking a limit -> refused, the safe command, flag LIMIT, latched;
* **e-stop**: any put on the run's e-stop key -> the safe command, flag ESTOP,
  latched (until the bridge restarts);
* a malformed command is counted (``garbage``) and refused.

Every state change is printed on stderr with the bridge's clock time.
"""

from __future__ import annotations

import sys
import threading
from collections import deque

import zenoh

from ..bus import codec, keys
from ..bus.codec import COMMAND, CodecError
from ..safety import Limit
from .clock import MonotonicClock
from .protocol import (ESTOP, LIMIT, SAFE, WATCHDOG, DeviceInfo, check_message, encode_info,
                       encode_sample)


class DeviceBridge:
    """The bridge's logic: ``driver`` behind ``info``; ``publish(bytes)`` sends a SAMPLE."""

    def __init__(self, info: DeviceInfo, driver, publish, clock=None,
                 limits: dict[str, Limit] | None = None, log=None):
        self.info, self.driver, self.publish = info, driver, publish
        self.clock = clock or MonotonicClock()
        self.log = log or (lambda text: print(text, file=sys.stderr, flush=True))
        self.limits = []
        for s in info.inputs:
            lim = (limits or {}).get(s.name)
            lo = max((x for x in (s.min, lim and lim.min) if x is not None), default=None)
            hi = min((x for x in (s.max, lim and lim.max) if x is not None), default=None)
            self.limits.append(Limit(s.name, lo, hi, lim.max_rate if lim else None))
        self.watchdog_ns = round(info.watchdog * 1e9)
        self.period_ns = round(1e9 / info.rate)
        self.safe_values = info.safe_values()
        self._lock = threading.Lock()
        self._cmd: codec.Message | None = None
        self._estop: str | None = None
        self.flags = SAFE
        self.ack = 0
        self.seq = 0
        self.last_cmd_ns: int | None = None
        self._prev: tuple[tuple, int] | None = None     # last applied values, their t_ns
        self._in_effect = getattr(driver, "in_effect", None)
        # (write number, seq) not in effect yet; bounded like the proxy's sent list, so a
        # driver whose in_effect() stalls cannot grow it without limit
        self._writes: deque[tuple[int, int]] = deque(maxlen=100_000)
        self._n_writes = 0
        self.counts = {"commands": 0, "superseded": 0, "garbage": 0, "refused": 0,
                       "watchdog_trips": 0, "samples": 0, "overruns": 0}
        self.events: list[tuple[int, str]] = []         # (clock ns, what) of state changes
        self.last_error: str | None = None

    # from the bus (any thread) -------------------------------------------
    def on_command(self, data: bytes) -> None:
        try:
            msg = check_message(data, COMMAND, len(self.info.inputs), self.info.input_schema)
        except CodecError as e:
            with self._lock:
                self.counts["garbage"] += 1
                self.last_error = str(e)
            return
        with self._lock:
            if self._cmd is not None:
                self.counts["superseded"] += 1
            self._cmd = msg

    def on_estop(self, text: str) -> None:
        with self._lock:
            self._estop = text

    # the loop -------------------------------------------------------------
    def open(self) -> None:
        now = self.clock.now_ns()
        self.driver.safe(self.safe_values, now)
        self._event(now, "open: safe command applied until the first command")

    def _event(self, now: int, text: str) -> None:
        self.events.append((now, text))
        self.log(f"cosim device {self.info.name}: t = {now / 1e9:.6f} s: {text}")

    def _go_safe(self, now: int, flag: int, why: str) -> None:
        self.driver.safe(self.safe_values, now)
        was = self.flags
        self.flags |= SAFE | flag
        if self.flags != was:
            self._event(now, f"safe command applied ({why})")

    def tick(self, now: int | None = None) -> None:
        now = self.clock.now_ns() if now is None else now
        with self._lock:
            cmd, self._cmd = self._cmd, None
            estop, self._estop = self._estop, None
        if estop is not None and not self.flags & ESTOP:
            self._go_safe(now, ESTOP, estop)
        if cmd is not None:
            self.counts["commands"] += 1
            self.last_cmd_ns = now
            self._apply(cmd, now)
        elif (self.last_cmd_ns is not None and not self.flags & SAFE
              and now - self.last_cmd_ns > self.watchdog_ns):
            self.counts["watchdog_trips"] += 1
            self._go_safe(now, WATCHDOG, f"watchdog: no command for "
                          f"{(now - self.last_cmd_ns) / 1e6:.1f} ms")
        values = self.driver.read(now)
        if self._writes:
            self._acknowledge()
        if values is not None:
            self.seq += 1
            self.counts["samples"] += 1
            self.publish(encode_sample(self.seq, values, now, self.ack, self.info.output_schema,
                                       self.flags))

    def _apply(self, cmd: codec.Message, now: int) -> None:
        if self.flags & (ESTOP | LIMIT):
            self.counts["refused"] += 1
            return
        if cmd.flags & SAFE:
            self.ack = cmd.seq
            self._prev = (tuple(self.safe_values), cmd.t_ns)
            self._go_safe(now, 0, "the master's safe state")
            return
        prev = self._prev
        dt = (cmd.t_ns - prev[1]) / 1e9 if prev is not None else None
        for i, (lim, x) in enumerate(zip(self.limits, cmd.values)):
            why = lim.violation(x, prev[0][i] if prev else None, dt if dt and dt > 0 else None)
            if why:
                self.counts["refused"] += 1
                self._go_safe(now, LIMIT, f"command {cmd.seq} refused: {why}")
                return
        self.driver.write(cmd.values, now)
        self._n_writes += 1
        if self._in_effect is not None and self._in_effect() is not None:
            self._writes.append((self._n_writes, cmd.seq))
        else:
            self.ack = cmd.seq
        self._prev = (cmd.values, cmd.t_ns)
        if self.flags & SAFE:
            self.flags &= ~(SAFE | WATCHDOG)
            self._event(now, f"commands applied from seq {cmd.seq}")

    def _acknowledge(self) -> None:
        """ack := the seq of the latest write the driver reports in effect."""
        n = self._in_effect()
        while self._writes and self._writes[0][0] <= n:
            self.ack = max(self.ack, self._writes.popleft()[1])

    def run(self, stop: threading.Event, duration: float | None = None) -> None:
        """Tick every period until ``stop`` is set (or ``duration`` s passed)."""
        clock, period = self.clock, self.period_ns
        t0 = clock.now_ns()
        end = None if duration is None else t0 + round(duration * 1e9)
        k = 0
        while not stop.is_set():
            k += 1
            due = t0 + k * period
            clock.sleep_until(due)
            now = clock.now_ns()
            if now - due > period:          # late by more than a period: skip, never burst
                self.counts["overruns"] += 1
                k = (now - t0) // period
            self.tick(now)
            if end is not None and now >= end:
                break

    def close(self) -> None:
        now = self.clock.now_ns()
        try:
            self.driver.safe(self.safe_values, now)
            self._event(now, "close: safe command applied")
        finally:
            self.driver.close()


class BridgePort:
    """The bridge's side of the bus: liveliness, INFO queryable, commands, e-stop, samples."""

    def __init__(self, session: zenoh.Session, run: str, info: DeviceInfo):
        key = lambda ch: keys.device_key(run, info.name, ch)  # noqa: E731
        self.session, self._info = session, encode_info(info)
        self._pub = session.declare_publisher(key("sample"), express=True)
        self._queryable = session.declare_queryable(key("info"), self._on_query)
        self._subs = []
        self._token = session.liveliness().declare_token(key("alive"))
        self.run = run

    def attach(self, bridge: DeviceBridge) -> None:
        def estop(sample):
            bridge.on_estop(f"e-stop on {sample.key_expr}")
        self._subs = [
            self.session.declare_subscriber(keys.device_key(self.run, bridge.info.name, "command"),
                                            lambda s: bridge.on_command(s.payload.to_bytes())),
            self.session.declare_subscriber(keys.estop_key(self.run), estop)]

    def _on_query(self, query) -> None:
        query.reply(query.key_expr, self._info)

    def publish(self, data: bytes) -> None:
        self._pub.put(data)

    def close(self) -> None:
        try:
            for s in self._subs:
                s.undeclare()
            self._queryable.undeclare()
            self._pub.undeclare()
            self._token.undeclare()
        except Exception:  # noqa: BLE001 - the session may be closing
            pass


def make_bridge(config_path, clock=None, log=None):
    """A :class:`DeviceBridge` from a bridge config file (driver opened; not on the bus yet)."""
    from .config import check_names, load_config
    from .driver import driver_class
    cfg, src = load_config(config_path)
    cls = driver_class(cfg.driver, src.where("driver"))
    driver = cls(cfg.options, cfg, src)
    inputs, outputs = driver.open()
    try:
        check_names(cfg, src, [s.name for s in inputs])
        info = DeviceInfo(cfg.device, inputs, outputs, cfg.rate, cfg.watchdog, dict(cfg.safe))
        limits = {k: Limit(k, v.min, v.max, v.max_rate) for k, v in cfg.limits.items()}
        bridge = DeviceBridge(info, driver, lambda data: None, clock, limits, log)
    except BaseException:
        driver.close()
        raise
    return bridge


def serve_device(args) -> int:
    """Handler of ``cosim device``."""
    import os
    import signal
    from ..errors import UserError
    from ..bus.session import config_from_args, open_session
    try:
        keys.check_chunk(args.run, "run id")
    except UserError as e:
        raise UserError(e.message, "--run") from None
    bridge = make_bridge(args.config)
    stop = threading.Event()
    if args.exit_with_parent:
        from ..bus.server import _watch_parent
        _watch_parent(stop)
    try:
        signal.signal(signal.SIGTERM, lambda *a: stop.set())
    except ValueError:   # not the main thread
        pass
    try:
        if args.listen is None and not args.connect and not args.zenoh_config:
            args.listen = ["tcp/127.0.0.1:7448"]
        session = open_session(config_from_args(args))
    except BaseException:
        bridge.driver.close()
        raise
    port = None
    status = 0
    try:
        port = BridgePort(session, args.run, bridge.info)
        bridge.publish = port.publish
        bridge.open()
        port.attach(bridge)
        where = ", ".join(args.listen or []) or "no listener"
        if args.connect:
            where += "; connected to " + ", ".join(args.connect)
        print(f"cosim device: '{bridge.info.name}' ({args.config}) in run '{args.run}' ready on "
              f"{where}, {bridge.info.rate:g} Hz, watchdog {bridge.info.watchdog * 1e3:g} ms, "
              f"pid {os.getpid()}", file=sys.stderr, flush=True)
        try:
            bridge.run(stop, args.duration)
        except KeyboardInterrupt:
            pass
        except Exception as e:  # noqa: BLE001 - the driver failed: safe, say so, exit 3
            status = 3
            print(f"cosim device: '{bridge.info.name}': driver failed: {type(e).__name__}: {e}",
                  file=sys.stderr, flush=True)
    finally:
        try:
            bridge.close()
        except Exception as e:  # noqa: BLE001
            status = 3
            print(f"cosim device: '{bridge.info.name}': safe state on close failed: {e}",
                  file=sys.stderr, flush=True)
        finally:
            if port is not None:
                port.close()
            session.close()
        stats = {**bridge.counts, **bridge.driver.stats()}
        print(f"cosim device: '{bridge.info.name}' stopped: "
              + ", ".join(f"{k} {v}" for k, v in stats.items()), file=sys.stderr, flush=True)
    return status
