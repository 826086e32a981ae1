"""The scenario hook of ``proxy:``: a component that is a device behind a bridge.

::

    rig:
      proxy:
        device: rig                 # the device's name on the bus
        endpoint: tcp/10.0.0.5:7448 # its bridge's (or a router's) endpoint, or
        bridge: ../devices/case1_rig.yaml   # spawn `cosim device` with this file here
        run: case1                  # run id on the bus (default: the scenario's run id)
        stale_after: 0.02           # s: a sample older than this is a fault
        sample: hold                # or linear
        safe: {u: 0.0}              # the safe command (default: the device's)
        on_fault: abort             # or degraded (default: the run's policy)
        connect_timeout: 20         # s, until the device answers
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from typing import Any, Mapping

from ..bus import keys
from ..bus.deploy import _make_hub, acquire_session, release_session, spawn_process, stop_process
from ..bus.session import make_config, open_session
from ..errors import UserError
from .link import DeviceNotFound, ZenohLink
from .proxy import SAMPLING, HardwareProxy

KNOWN = {"device", "endpoint", "bridge", "run", "stale_after", "sample", "safe", "on_fault",
         "connect_timeout"}


def _time(spec, key, default, where):
    value = spec.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < math.inf:
        raise UserError(f"'{key}' must be a time in seconds > 0, got {value!r}", f"{where}.{key}")
    return float(value)


def proxy_from_scenario(name: str, spec: Mapping[str, Any], run_id: str,
                        base_dir: str | os.PathLike = ".") -> HardwareProxy:
    """A :class:`HardwareProxy` from one component's ``proxy:`` mapping (located errors)."""
    where = f"components.{name}.proxy"
    if not isinstance(spec, Mapping):
        raise UserError(f"proxy: expected a mapping, got {spec!r}", where)
    unknown = set(spec) - KNOWN
    if unknown:
        raise UserError(f"unknown key(s) {', '.join(sorted(unknown))}; expected "
                        f"{', '.join(sorted(KNOWN))}", where)
    device = spec.get("device", name)
    run = spec.get("run", run_id)
    for k, v, what in (("device", device, "device name"), ("run", run, "run id")):
        try:
            keys.check_chunk(v, what)
        except UserError as e:
            raise UserError(e.message, f"{where}.{k}") from None
    stale = _time(spec, "stale_after", 0.05, where)
    connect_timeout = _time(spec, "connect_timeout", 20.0, where)
    sample = spec.get("sample", "hold")
    if sample not in SAMPLING:
        raise UserError(f"expected one of {', '.join(SAMPLING)}, got {sample!r}", f"{where}.sample")
    on_fault = spec.get("on_fault")
    if on_fault not in (None, "abort", "degraded"):
        raise UserError(f"expected abort or degraded, got {on_fault!r}", f"{where}.on_fault")
    safe = spec.get("safe") or {}
    if not isinstance(safe, Mapping):
        raise UserError(f"expected a mapping input: value, got {safe!r}", f"{where}.safe")
    for k, v in safe.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise UserError(f"safe value must be a finite number, got {v!r}", f"{where}.safe.{k}")
    endpoint, bridge = spec.get("endpoint"), spec.get("bridge")
    if (endpoint is None) == (bridge is None):
        raise UserError("give exactly one of endpoint: (a running bridge) or bridge: (a "
                        "bridge file to start here)", where)
    for k, v in (("endpoint", endpoint), ("bridge", bridge)):
        if v is not None and not isinstance(v, str):
            raise UserError(f"'{k}' must be a string, got {v!r}", f"{where}.{k}")
    if bridge is not None:
        path = bridge if os.path.isabs(bridge) else os.path.join(base_dir, bridge)
        if not os.path.isfile(path):
            raise UserError(f"bridge file not found: {path}", f"{where}.bridge")
        link = _spawned_link(name, device, run, os.path.abspath(path), connect_timeout, where)
    else:
        link = _connected_link(device, run, endpoint, connect_timeout, where)
    try:
        return HardwareProxy(name, link, stale, sample, safe, on_fault)
    except UserError as e:
        link.close()
        raise UserError(e.message, f"{where}.safe" if e.message.startswith("safe:") else where) \
            from None
    except BaseException:
        link.close()
        raise


def spawn_bridge(config: str, run: str, connect: str, name: str) -> subprocess.Popen:
    """Start ``cosim device CONFIG`` as a child process connected to ``connect``."""
    cmd = [sys.executable, "-m", "cosim.device.cli", "device", config, "--run", run,
           "--connect", connect, "--listen", "tcp/127.0.0.1:0", "--exit-with-parent"]
    return spawn_process(cmd, "device bridge", f"cosim-device-{name}-", f"component '{name}'")


def _spawned_link(name, device, run, config, connect_timeout, where) -> ZenohLink:
    key = ("hub",)
    session, endpoint = acquire_session(key, _make_hub)
    try:
        proc = spawn_bridge(config, run, endpoint, name)
    except BaseException:
        release_session(key)
        raise

    def on_free():
        try:
            proc.terminate()
            stop_process(proc, 5.0)
        finally:
            release_session(key)

    def alive_check():
        code = proc.poll()
        if code is not None:
            from ..bus.deploy import _log_tail
            tail = _log_tail(proc)
            raise UserError(f"the device bridge exited with status {code} before it was up"
                            + (f":\n{tail}" if tail else ""), f"{where}.bridge")
    try:
        link = ZenohLink(session, run, device, connect_timeout=connect_timeout, on_free=on_free,
                         alive_check=alive_check)
    except DeviceNotFound as e:
        on_free()
        raise UserError(e.message, where) from None
    except BaseException:
        on_free()
        raise
    link.process = proc
    return link


def _connected_link(device, run, endpoint, connect_timeout, where) -> ZenohLink:
    key = ("device", endpoint)

    def make():
        cfg = make_config(mode="client", connect=[endpoint], listen=[],
                          connect_timeout=connect_timeout)
        try:
            return open_session(cfg), endpoint
        except UserError as e:
            raise UserError(f"cannot reach the bus at {endpoint}: {e.message}",
                            f"{where}.endpoint") from None
    session, _ = acquire_session(key, make)
    try:
        return ZenohLink(session, run, device, connect_timeout=connect_timeout,
                         on_free=lambda: release_session(key))
    except DeviceNotFound as e:
        release_session(key)
        raise UserError(e.message, where) from None
    except BaseException:
        release_session(key)
        raise
