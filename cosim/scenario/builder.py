"""Turn a validated scenario into an :class:`~cosim.master.Execution`.

Component sources: ``type:`` (a registered native type, :mod:`cosim.registry`),
``fmu:`` (:class:`cosim.fmi.FmuComponent`), ``remote:``
(:func:`cosim.bus.remote_from_scenario`) and ``proxy:``
(:func:`cosim.device.deploy.proxy_from_scenario`). Relative paths (``fmu:`` and any
String parameter called ``file`` or ending in ``_file``) are taken relative to
the scenario file. Every error names the scenario line and key.
"""

from __future__ import annotations

import re
import uuid
from pathlib import Path

from pydantic import ValidationError

from .. import registry, units
from ..errors import UserError
from ..events import Event
from ..component import _coerce
from ..component import VarType
from ..master import Execution, System, WallClock
from ..master.hardening import Hardening
from ..safety import NAMED_LIMITS, Limit, Supervisor
from ..timebase import to_ns
from .loader import Source
from .schema import ConnectionSpec, RealtimeSpec, Scenario

_ARROW = re.compile(r"^\s*(\S+)\s*->\s*(\S+)\s*$")


def file_parameters(params: dict) -> list[str]:
    """The keys of ``params`` that name files: ``file`` or ``*_file``, a non-empty string."""
    return [k for k, v in params.items()
            if isinstance(v, str) and v and (k == "file" or k.endswith("_file"))]


def resolve_paths(params: dict, base: Path) -> dict:
    """``params`` with its relative file paths made relative to ``base`` instead."""
    out = dict(params)
    for k in file_parameters(params):
        p = Path(params[k])
        out[k] = str(p if p.is_absolute() else (base / p))
    return out


def _locate(src: Source, where: str | None, default: tuple, name: str | None = None) -> str:
    """A scenario place for an error another module located by key path.

    ``components.g.remote.timeout`` is used as is; ``X.fmu: parameters.k`` (an
    FMU's own location) becomes ``components.<name>.parameters.k``.
    """
    if where:
        tail = where.rsplit(": ", 1)[-1]
        if tail.startswith("components."):
            return src.where(*tail.split("."))
        if name and tail.startswith("parameters."):
            return src.where("components", name, *tail.split("."))
    return src.where(*default)


def make_component(name: str, spec, base: Path, src: Source, run_id: str):
    where = src.where("components", name)
    params = resolve_paths(spec.parameters, base)
    if spec.proxy is not None:
        from ..device.deploy import proxy_from_scenario
        try:
            return proxy_from_scenario(name, spec.proxy, run_id, base)
        except UserError as e:
            raise UserError(e.message, _locate(src, e.where, ("components", name, "proxy"))) \
                from None
    if spec.remote:
        from ..bus import remote_from_scenario
        data = spec.model_dump(exclude_none=True)
        data["parameters"] = params
        if spec.fmu:
            data["fmu"] = str(base / spec.fmu)
        try:
            return remote_from_scenario(name, data, run_id, base)
        except UserError as e:
            raise UserError(e.message, _locate(src, e.where, ("components", name))) from None
    if spec.fmu:
        from ..fmi import FmuComponent
        path = Path(spec.fmu)
        path = path if path.is_absolute() else base / path
        try:
            return FmuComponent(str(path), name, params)
        except UserError as e:
            raise UserError(e.message,
                            _locate(src, e.where, ("components", name, "fmu"), name)) from None
    try:
        cls = registry.lookup(spec.type)
    except KeyError as e:
        raise UserError(e.args[0], src.where("components", name, "type")) from None
    md = cls.model_description()
    for key, value in params.items():
        here = src.where("components", name, "parameters", key)
        try:
            var = md.variable(key)
        except KeyError as e:
            raise UserError(e.args[0], here) from None
        try:
            _coerce(var, value)
        except (TypeError, ValueError):
            raise UserError(f"expected a {var.type.value} value, got {value!r}", here) from None
    try:
        return cls(name, params)
    except UserError as e:
        raise UserError(e.message, src.where("components", name, "parameters")) from None
    except (ValueError, TypeError, KeyError, OSError) as e:
        msg = str(e.args[0]) if e.args else str(e)
        first = re.split(r"[\s:,]", msg, maxsplit=1)[0]
        keys = ("components", name, "parameters") + ((first,) if first in params else ())
        raise UserError(f"invalid parameters for '{spec.type}': {msg}", src.where(*keys)) from None


def connection_ends(item) -> tuple[str, str, float, float]:
    if isinstance(item, ConnectionSpec):
        return item.src, item.dst, item.gain, item.offset
    m = _ARROW.match(item)
    if not m:
        raise UserError(f"'{item}' is not a connection 'component.output -> component.input'")
    return m.group(1), m.group(2), 1.0, 0.0


def make_clock(scenario: Scenario, overrides: dict | None = None) -> WallClock | None:
    """The scenario's wall clock (``realtime:``, or ``real_time``/``watchdog``), with
    ``overrides`` (the CLI's real-time options) on top; None for an offline run."""
    rt = scenario.realtime
    if rt is None and scenario.real_time:
        speed = 1.0 if scenario.real_time is True else float(scenario.real_time)
        rt = RealtimeSpec(speed=speed, watchdog=scenario.watchdog)
    if overrides:
        try:
            rt = RealtimeSpec(**{**(rt.model_dump() if rt else {}), **overrides})
        except ValidationError as e:
            err = e.errors()[0]
            raise UserError(f"{err['msg']}", "command line: --"
                            + "-".join(str(x) for x in err["loc"]).replace("_", "-")) from None
    if rt is None:
        return None
    hardening = Hardening(rt.priority, rt.scheduler, rt.lock_memory, rt.cpus, rt.freeze_gc)
    return WallClock(rt.speed, rt.tolerance, rt.watchdog, rt.overrun,
                     hardening if hardening.requested() else None)


def make_limits(scenario: Scenario, system: System, src: Source) -> list[Limit]:
    """``safety.limits`` as :class:`cosim.safety.Limit` s; each signal must exist, be
    Real and, for a named limit, carry a compatible unit (located errors)."""
    limits = []
    for i, spec in enumerate(scenario.safety.limits):
        here = src.where("safety", "limits", i, "signal")
        try:
            _, var = system.variable(spec.signal)
        except UserError as e:
            raise UserError(e.message, here) from None
        if var.type != VarType.REAL:
            raise UserError(f"{spec.signal} is {var.type.value}; a limit needs a Real signal",
                            here)
        bounds = {k: getattr(spec, k) for k in ("min", "max", "max_rate")}
        name = next((k for k in NAMED_LIMITS if getattr(spec, k) is not None), None)
        if name is not None:
            bound, unit = NAMED_LIMITS[name]
            bounds[bound] = getattr(spec, name)
            if unit:
                try:
                    units.conversion(var.unit or unit, unit)
                except units.UnitError:
                    raise UserError(f"{name} needs a signal in {unit} (or a compatible unit), "
                                    f"{spec.signal} is in {var.unit}", here) from None
        limits.append(Limit(spec.signal, name=name, **bounds))
    return limits


def make_supervisor(scenario: Scenario, system: System, src: Source) -> Supervisor:
    """The run's fault policy; the real-time clock (source ``master``) stops the run
    on a watchdog or an ``abort`` overrun unless ``policies.master`` says otherwise."""
    names = set(system.entries) | {"master", "estop"}
    for key in scenario.safety.policies:
        if key not in names:
            raise UserError(f"policy for unknown source '{key}' (have: "
                            f"{', '.join(sorted(names))})", src.where("safety", "policies", key))
    return Supervisor(scenario.safety.policy, {"master": "abort", **scenario.safety.policies})


def build(scenario: Scenario, src: Source, run_id: str | None = None,
          clock=None, realtime: dict | None = None) -> Execution:
    """The execution for ``scenario``; components are created and connected."""
    base = src.path.parent
    run_id = run_id or uuid.uuid4().hex[:12]
    system = System()
    base_ns = to_ns(scenario.base_step)
    proxies = [n for n, spec in scenario.components.items() if spec.proxy is not None]
    if proxies and clock is None and not scenario.real_time:
        raise UserError(f"{', '.join(proxies)}: a device behind a proxy runs on its own clock; "
                        "the run must too (real_time: true, or cosim run --real-time)",
                        src.where("components", proxies[0], "proxy"))
    for name, spec in scenario.components.items():
        if spec.step is not None and to_ns(spec.step) % base_ns:
            raise UserError(f"step {spec.step} s is not a multiple of base_step "
                            f"{scenario.base_step} s", src.where("components", name, "step"))
    try:
        for name, spec in scenario.components.items():
            try:
                comp = make_component(name, spec, base, src, run_id)
                system.add(name, comp, spec.step, sampled=spec.sampled,
                           computation_delay=(0.0 if spec.computation_delay is None
                                              else spec.computation_delay))
            except UserError as e:
                raise UserError(e.message, e.where or src.where("components", name)) from None
        for i, item in enumerate(scenario.connections):
            try:
                system.connect(*connection_ends(item))
            except UserError as e:
                raise UserError(e.message, src.where("connections", i)) from None
        if clock is None:
            clock = make_clock(scenario, realtime)
        limits = make_limits(scenario, system, src)
        supervisor = make_supervisor(scenario, system, src)
        try:
            ex = Execution(system, scenario.algorithm, scenario.base_step, scenario.start,
                           scenario.stop, clock=clock, order=scenario.order,
                           extrapolation=scenario.extrapolation,
                           init_iterations=scenario.init_iterations,
                           supervisor=supervisor, limits=limits, fused=scenario.fused)
        except UserError as e:
            delayed = [n for n in scenario.components if e.message.startswith(
                f"computation delay of '{n}'")]
            key = ("components", delayed[0], "computation_delay") if delayed else (
                "order",) if "order" in e.message else ("components", "master") if (
                "reserved" in e.message) else (
                ("connections",) if "loop" in e.message else
                ("components",) if "step of" in e.message else ("base_step",))
            raise UserError(e.message, src.where(*key)) from None
        for i, ev in enumerate(scenario.events):
            action = next(k for k in ("set", "add", "ramp") if getattr(ev, k) is not None)
            try:
                ex.add_event(Event(ev.target, action, getattr(ev, action), ev.at, ev.when,
                                   ev.duration))
            except UserError as e:
                raise UserError(e.message, src.where("events", i)) from None
    except BaseException:
        for e in system.entries.values():
            try:
                e.component.free()
            except Exception:  # noqa: BLE001 - already failing
                pass
        raise
    ex.run_id = run_id
    return ex
