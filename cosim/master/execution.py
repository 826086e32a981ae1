"""An execution: initialize a system, step it with an algorithm, observe, stop.

Time is integer nanoseconds (:mod:`cosim.timebase`); the macro step n runs from
``start + n h`` to ``start + (n + 1) h``, so there is no accumulated drift.
Events (manipulators) apply at the start of a macro step; observers see the
state after initialization and after every macro step. A failing component,
a lost remote, a missed real-time deadline or Ctrl-C stops the run cleanly:
every component is put in its safe state, observers are stopped (flushing
what they hold), components are terminated, and the :class:`RunResult` says
what happened.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from ..component import ComponentError, VarType
from ..errors import UserError
from ..safety import Limit, LimitMonitor, Supervisor
from ..timebase import to_ns
from .algorithms import ALGORITHMS, compile_plan, make_stepper, publish, sample
from .clock import SimulationClock
from .system import System

log = logging.getLogger("cosim.master")


@dataclass
class RunResult:
    status: str                  # "completed" | "failed" | "lost" | "safe_stop" | "interrupted"
    steps: int                   # macro steps done
    t_end: float                 # s, simulation time reached
    wall_time: float             # s
    error: str | None = None
    exit_code: int = 0
    warnings: list[str] = field(default_factory=list)
    overruns: int = 0            # wall-clock runs: missed deadlines

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("inf")

    sim_time: float = 0.0        # s simulated in this run
    faults: list[dict] = field(default_factory=list)   # cosim.safety.Fault.as_dict()
    realtime: dict | None = None  # wall-clock runs: WallClock.report()
    fused: bool = False          # stepped in chunks by the fused plan (cosim.master.fused)

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status, "steps": self.steps, "t_end": self.t_end,
                "sim_time": self.sim_time, "wall_time": self.wall_time,
                "real_time_factor": self.real_time_factor, "error": self.error,
                "exit_code": self.exit_code, "warnings": self.warnings,
                "overruns": self.overruns, "faults": self.faults, "fused": self.fused,
                **({"realtime": self.realtime} if self.realtime is not None else {})}


def _interrupted(e: BaseException) -> bool:
    """Whether a KeyboardInterrupt (SIGINT) is among the causes of ``e``."""
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


def _culprit(e: BaseException) -> str | None:
    """Name of the innermost component whose method raised ``e`` (from its traceback)."""
    from ..component import Component
    name, tb = None, e.__traceback__
    while tb is not None:
        obj = tb.tb_frame.f_locals.get("self")
        if isinstance(obj, Component):
            name = getattr(obj, "name", name)
        tb = tb.tb_next
    return name


class Execution:
    """Runs a :class:`System` (libcosim: *execution* with an *algorithm*).

    ``base_step``, ``start``, ``stop`` in seconds (floats or exact decimal
    strings). ``order`` overrides the Gauss-Seidel order (component names;
    the rest follow in graph order). ``init_iterations`` > 1 allows algebraic
    loops, resolved at initialization by fixed-point iteration. ``compiled``
    (class default True) picks the generated straight-line stepper where one
    exists (:mod:`cosim.master.compiled`); False, the generic loops.
    ``supervisor`` (:class:`cosim.safety.Supervisor`) receives faults; a
    component with ``attach_supervisor(supervisor, name)`` is handed it at
    initialization. ``limits`` (:class:`cosim.safety.Limit`) are checked after
    every macro step (:class:`cosim.safety.LimitMonitor`). A real-time clock's
    signals (:class:`cosim.master.clock.ClockSignals`) join the system as
    component ``master``. ``fused`` (default True): where every component is
    compiled and the run is eligible, chunks of macro steps run in one C call
    (:mod:`cosim.master.fused`; ``fused_reason`` says why a run is not fused).
    """

    compiled: bool = True
    finished = False        # observers stopped and components freed (the run is over)

    def __init__(self, system: System, algorithm: str = "gauss-seidel",
                 base_step: float | str = 1e-3, start: float | str = 0.0,
                 stop: float | str = 10.0, clock=None, order: list[str] | None = None,
                 extrapolation: str = "none", init_iterations: int = 1,
                 init_tolerance: float = 1e-10, supervisor: Supervisor | None = None,
                 limits: list[Limit] | None = None, fused: bool = True):
        if algorithm not in ALGORITHMS:
            raise UserError(f"unknown algorithm '{algorithm}', expected one of: {', '.join(ALGORITHMS)}")
        if extrapolation not in ("none", "linear"):
            raise UserError(f"unknown extrapolation '{extrapolation}', expected none or linear")
        self.system = system
        self.fused = fused
        self.fused_reason: str | None = None    # why the run is not fused (None: not tried)
        self._observing = False                 # observers started (by the first run)
        self._fused = None
        self.algorithm = algorithm
        self.extrapolation = extrapolation
        self.base_ns = to_ns(base_step)
        self.start_ns = to_ns(start)
        self.stop_ns = to_ns(stop)
        if self.base_ns <= 0:
            raise UserError(f"base_step must be > 0 s, got {base_step}")
        if self.stop_ns <= self.start_ns:
            raise UserError(f"stop ({stop} s) must be after start ({start} s)")
        if (self.stop_ns - self.start_ns) % self.base_ns:
            raise UserError(f"stop - start = {(self.stop_ns - self.start_ns) / 1e9} s "
                            f"is not a multiple of base_step {base_step} s")
        self.clock = clock or SimulationClock()
        if getattr(self.clock, "signals", None) is not None:
            if "master" in system.entries:
                raise UserError("component name 'master' is reserved for the real-time "
                                "clock's signals in a real-time run")
            system.add("master", self.clock.signals)
        self.step_ns: dict[str, int] = {}
        for name, e in system.entries.items():
            ns = self.base_ns if e.step is None else to_ns(e.step)
            if ns <= 0 or ns % self.base_ns:
                raise UserError(f"step of '{name}' ({e.step} s) must be a positive multiple "
                                f"of base_step ({base_step} s)")
            self.step_ns[name] = ns
        self.delays = {n: self._delay(n, e) for n, e in system.entries.items() if e.sampled}
        self.supervisor = supervisor or Supervisor()
        self.supervisor.attach(self)
        self.order = self._order(order)
        self.monitor = (LimitMonitor(limits, system, self.base_ns, self.step_ns)
                        if limits else None)
        self.init_iterations = int(init_iterations)
        self.init_tolerance = init_tolerance
        self.observers: list = []
        self.events: list = []
        self.time_ns = self.start_ns
        self.steps = 0
        self.warnings: list[str] = []
        # (component, t_end s) appended by a component that ends the run itself (an FMU's
        # terminateSimulation): the run stops after that macro step, "completed"
        self.end_requests: list[tuple[str, float]] = []
        loops = system.algebraic_loops()
        if loops and self.init_iterations < 2:
            text = "; ".join(" -> ".join(loop + [loop[0]]) for loop in loops)
            raise UserError(f"algebraic loop (direct feed-through cycle): {text}. "
                            "Break it, or set init_iterations: N to resolve it by fixed-point "
                            "iteration at initialization")
        loose = system.unconnected_inputs()
        if loose:
            self.warnings.append(f"{len(loose)} input(s) not connected, keeping their start "
                                 f"values: {', '.join(loose)}")

    def _delay(self, name: str, entry) -> int:
        """A sampled component's computation delay in base steps (0 .. its step)."""
        k = self.step_ns[name] // self.base_ns
        if entry.computation_delay == "sample":
            return k
        ns = to_ns(entry.computation_delay)
        if ns % self.base_ns or ns > k * self.base_ns:
            raise UserError(f"computation delay of '{name}' ({entry.computation_delay} s) must "
                            f"be a multiple of base_step ({self.base_ns / 1e9} s) and at most "
                            f"its step ({k * self.base_ns / 1e9} s)")
        return ns // self.base_ns

    def _order(self, order: list[str] | None) -> list[str]:
        default = self.system.step_order()
        if not order:
            return default
        for n in order:
            if n not in self.system.entries:
                raise UserError(f"order names unknown component '{n}' "
                                f"(have: {', '.join(self.system.entries)})")
        if len(set(order)) != len(order):
            raise UserError("order lists a component twice")
        return list(order) + [n for n in default if n not in order]

    @property
    def time(self) -> float:
        """Current simulation time, s."""
        return self.time_ns / 1e9

    def add_observer(self, observer) -> None:
        self.observers.append(observer)

    def add_event(self, event) -> None:
        event.bind(self.system)
        self.events.append(event)

    # -------------------------------------------------------------------
    def initialize(self) -> None:
        """Set up, propagate connections through feed-through chains, exit initialization."""
        t0, t1 = self.start_ns / 1e9, self.stop_ns / 1e9
        comps = [e.component for e in self.system.entries.values()]
        for name, e in self.system.entries.items():
            attach = getattr(e.component, "attach_supervisor", None)
            if attach is not None:
                attach(self.supervisor, name)
        for c in comps:
            if hasattr(type(c), "end_requests"):
                c.end_requests = self.end_requests
        for c in comps:
            c.setup_experiment(t0, t1)
        for c in comps:
            c.enter_initialization_mode()
        conns = self.system.init_order()
        for it in range(max(1, self.init_iterations)):
            change = 0.0
            for c in conns:
                src = self.system.entries[c.src].component
                dst = self.system.entries[c.dst].component
                v = src._getter(c.src_var.type)([c.src_var.vr])[0]
                if c.src_var.type == VarType.REAL:
                    v = v * c.gain + c.offset
                    old = dst.get_real([c.dst_var.vr])[0] if it else None
                    if old is not None:
                        change = max(change, abs(v - old))
                dst._setter(c.dst_var.type)([c.dst_var.vr], [v])
            if it and change <= self.init_tolerance:
                break
        else:
            if self.init_iterations > 1:
                self.warnings.append(f"initialization did not converge in {self.init_iterations} "
                                     f"iterations (last change {change:.3g})")
        for c in comps:
            c.exit_initialization_mode()
        for name, e in self.system.entries.items():
            e.component.prepare_step(self.step_ns[name] / 1e9)
        self.plan = compile_plan(self.system, self.order, self.base_ns, self.step_ns,
                                 self.extrapolation, self.delays)
        for i in range(len(self.plan.comps)):
            publish(self.plan, i, self.start_ns, False)
            sample(self.plan, i, True)
        self._step = make_stepper(self.plan, self.algorithm, self.extrapolation,
                                  compiled=self.compiled)

    def run(self, until: float | None = None,
            progress: Callable[[float], None] | None = None) -> RunResult:
        """Initialize (once), then step to ``until`` (s) or the stop time."""
        stop_ns = self.stop_ns if until is None else min(self.stop_ns, to_ns(until))
        wall0 = time.perf_counter()
        status, error, code = "completed", None, 0
        started = False
        t_begin = self.time_ns
        unexpected: BaseException | None = None
        try:
            if not hasattr(self, "_step"):
                try:
                    self.initialize()
                except (ComponentError, UserError):
                    raise
                except Exception as e:  # noqa: BLE001 - a component's own error: name it
                    raise ComponentError(f"initialization: {type(e).__name__}: {e}",
                                         _culprit(e), self.start_ns / 1e9) from e
            if not self._observing:
                # first run: observers start and see the initial values (also after an
                # initialize() called by the user)
                self._observing = True
                for obs in self.observers:
                    obs.start(self)
                started = True
                for obs in self.observers:
                    obs.observe(self.time_ns)
            else:
                started = True
            if not self.end_requests:
                self._loop(stop_ns, progress, wall0)
        except ComponentError as e:
            if _interrupted(e):     # Ctrl-C inside a component call: not its failure
                status, error, code = "interrupted", "interrupted by user", 130
            else:
                status, error = getattr(e, "status", "failed"), str(e)
                code = getattr(e, "exit_code", 3)
                log.error("%s", e)
        except KeyboardInterrupt:
            status, error, code = "interrupted", "interrupted by user", 130
        except BaseException as e:  # bad input found late, or a bug: clean up, then re-raise
            status, error = "failed", f"{type(e).__name__}: {e}"
            code = 2 if isinstance(e, UserError) else 70
            unexpected = e
        finally:
            wall = time.perf_counter() - wall0
            realtime = None
            if self.clock.real_time:
                self.clock.stop()
                realtime = self.clock.report()
            result = RunResult(status, self.steps, self.time_ns / 1e9, wall, error, code,
                               list(self.warnings), self.clock.overruns,
                               sim_time=(self.time_ns - t_begin) / 1e9,
                               faults=[f.as_dict() for f in self.supervisor.faults],
                               realtime=realtime, fused=bool(self._fused))
            for h in (realtime or {}).get("hardening", []):
                if not h["applied"]:
                    result.warnings.append(f"real-time hardening {h['item']} "
                                           f"{h['requested']} refused: {h['reason']}")
            if status == "completed" and self.end_requests:
                result.warnings.append(self._ended_by())
            if status != "completed" or self.time_ns >= self.stop_ns or self.end_requests:
                self._finish(result, started)
        if unexpected is not None:
            raise unexpected
        return result

    def close(self, result: RunResult) -> None:
        """End a run stopped early at ``until``: stop observers, terminate and free components."""
        if hasattr(self, "_step") and not self.finished:
            self._finish(result, True)

    def _loop(self, stop_ns: int, progress, wall0: float) -> None:
        base, start = self.base_ns, self.start_ns
        clock, supervisor, monitor = self.clock, self.supervisor, self.monitor
        n = (self.time_ns - start) // base
        n_stop = (stop_ns - start) // base
        if clock.real_time:
            clock.start(self.time_ns, base, supervisor)
        if monitor is not None:
            monitor.start(supervisor)
        next_report = wall0 + 0.2
        if self._fused is None:
            if self.fused:
                from .fused import fuse
                self._fused = fuse(self) or False
                if not self._fused:
                    log.info("stepping in Python, not fused: %s", self.fused_reason)
            else:
                self._fused, self.fused_reason = False, "switched off (fused=False)"
        if self._fused:
            self._fused_loop(n, n_stop, progress, next_report)
        else:
            self._steps(n, n_stop, progress, next_report)

    def _steps(self, n: int, n_end: int, progress, next_report: float) -> float | None:
        """Macro steps n .. n_end - 1 by the Python stepper; the next progress report's
        wall time, None if a component ended the run."""
        step, observers, events = self._step, self.observers, self.events
        ends = self.end_requests
        base, start = self.base_ns, self.start_ns
        clock, supervisor, monitor = self.clock, self.supervisor, self.monitor
        done = clock.step_done if clock.real_time else None
        while n < n_end:
            t_ns = start + n * base
            clock.wait_until(t_ns)
            if supervisor.pending:
                supervisor.check()
            if events:
                self._apply_events(t_ns)
            step(n, t_ns)
            if done is not None:
                done()
            n += 1
            self.time_ns = start + n * base
            self.steps += 1
            if ends:
                self._end_early(t_ns)
                return None
            for obs in observers:
                obs.observe(self.time_ns)
            if monitor is not None:
                monitor.check(n)
            if progress is not None and not n & 255:
                next_report = self._report(progress, next_report)
        return next_report

    def _fused_loop(self, n: int, n_stop: int, progress, next_report: float) -> None:
        """:meth:`_loop` in chunks of macro steps run by the fused plan (one C call each):
        a chunk ends before the next step at which an event may act
        (``Event.quiet_until``), at the stop, after ``fused.chunk`` steps, or after a
        step on which a limit would be judged broken. A macro step at which an event
        may act is the Python stepper's (:meth:`_steps`: the same C steps, the events
        applied as unfused)."""
        fused, events, ends = self._fused, self.events, self.end_requests
        base, start = self.base_ns, self.start_ns
        supervisor, monitor = self.supervisor, self.monitor
        while n < n_stop:
            n1 = min(n_stop, n + fused.chunk)
            if events:
                due = min(ev.quiet_until() if hasattr(ev, "quiet_until") else 0
                          for ev in events)
                if due < math.inf:      # the first step starting at or after it
                    n1 = min(n1, max(n + 1, -((start - int(due)) // base)))
            if n1 == n + 1:
                next_report = self._steps(n, n1, progress, next_report)
                if next_report is None:
                    return
                n = n1
                continue
            if supervisor.pending:
                supervisor.check()
            done, flagged = fused.run(n, n1)
            n += done
            self.time_ns = start + n * base
            self.steps += done
            if ends:
                return self._end_early(self.time_ns - base)
            if flagged:
                monitor.check(n)
            if progress is not None:
                next_report = self._report(progress, next_report)

    def _report(self, progress, next_report: float) -> float:
        """Call ``progress`` (the fraction of the run done) if the wall clock has reached
        ``next_report``; the next report's wall time (every 0.2 s)."""
        now = time.perf_counter()
        if now >= next_report:
            next_report = now + 0.2
            progress((self.time_ns - self.start_ns) / (self.stop_ns - self.start_ns))
        return next_report

    def _end_early(self, t_ns: int) -> None:
        """A component ended the run in the macro step from ``t_ns``: the run ends at the
        earliest requested time (clamped to that step), with a last sample there."""
        t_end = min(round(t * 1e9) for _, t in self.end_requests)
        self.time_ns = min(max(t_end, t_ns), self.time_ns)
        if self.time_ns > t_ns:
            for obs in self.observers:
                obs.observe(self.time_ns)

    def _ended_by(self) -> str:
        return "; ".join(f"component '{n}' ended the simulation at t = {t:.9g} s "
                         "(it asked to terminate)" for n, t in self.end_requests)

    def _apply_events(self, t_ns: int) -> None:
        for ev in self.events:
            try:
                ev.apply(t_ns)
            except ComponentError:
                raise
            except Exception as e:  # noqa: BLE001
                raise ComponentError(f"event {ev}: {e}", None, t_ns / 1e9) from e

    def _finish(self, result: RunResult, started: bool) -> None:
        self.finished = True
        if result.status != "completed":
            for e in self.system.entries.values():
                try:
                    e.component.enter_safe_state()
                except Exception as ex:  # noqa: BLE001 - the others must still get there
                    log.error("%s: safe state failed: %s", e.name, ex)
                    result.warnings.append(f"{e.name}: safe state failed: {ex}")
        if started:
            for obs in self.observers:
                try:
                    obs.stop(result)
                except Exception as e:  # noqa: BLE001 - keep stopping the others
                    log.error("observer %s failed to stop: %s", obs, e)
                    result.warnings.append(f"observer failed to stop: {e}")
        for e in self.system.entries.values():
            for call in (e.component.terminate, e.component.free):
                try:
                    call()
                except Exception as ex:  # noqa: BLE001
                    result.warnings.append(f"{e.name}: {call.__name__} failed: {ex}")
