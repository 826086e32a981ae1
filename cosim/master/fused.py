"""The fused plan: a chunk of macro steps of compiled components in ONE C call.

When every component of a run can be stepped from C (``compiled_step()`` returns a
:class:`~cosim.models.kernels.CStep`, the contract of ``cosim/models/kernels/cstep.h``),
:func:`fuse` turns the execution's :class:`~cosim.master.algorithms.Plan` into a
``cosim_fused_plan`` (``fused.h``) and the execution steps chunks of macro steps
``n0 .. n1`` with one call of ``cosim_fused_run`` (``fused.c``) each. Per macro step n
(``t_ns = start + n h``, ``t = t_ns / 1e9`` as in the Python steppers, the same double):

* Gauss-Seidel: in plan order, each component's input connections are copied from
  the sources' value blocks (``dst = src``, or ``src * g + o`` in an input group with
  a gain or offset other than 1 and 0, as the generated steppers do), then its step
  ``fn(ctx, v, t, dt)`` runs; Jacobi: every component's inputs first, then every step;
* the recorded slots are written into a row of a numpy buffer (rows x signals);
* the safety limits (:class:`~cosim.safety.Limit`: not finite, ``min``, ``max``,
  ``max_rate`` over the step, a tripped limit never again) are checked on their slots;
  on the first step where one would be judged broken the chunk ends after that step.

Around each chunk, in Python: ``load(n)`` every component, the C call, ``store()``
every component (and its ``time`` attribute, as ``do_step`` sets it), the plan's
cache refreshed, the rows handed to the observers (``observe_rows``), and the flagged
step judged by the :class:`~cosim.safety.LimitMonitor` itself, so a limit trips with
the same fault, time and recording as unfused. The execution ends a chunk before
every macro step at which an event may act (:meth:`cosim.events.Event.quiet_until`),
at the stop and after :data:`CHUNK` steps; a step at which an event may act runs
through the Python stepper (the same C steps, through ``do_step``); supervisor
trips from other threads and progress are handled between chunks (so a trip is
acted on up to a chunk later than unfused).

Eligible (else the execution steps in Python as before, ``Execution.fused_reason``
says why): no real-time clock, no extrapolation, every component single-rate,
not sampled and compiled, every connection Real between slots in the blocks, every
recorded or limited signal a slot, every observer with ``bulk_signals`` and
``observe_rows``. Compiled steps cannot fail (``cosim_cstep_fn`` returns nothing; a
NaN they produce is caught by the limits); an exception in ``load``/``store`` fails
the run as a failing ``do_step`` does, attributed to its component.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..component import VarType
from .algorithms import _fail, publish

HERE = Path(__file__).resolve().parent
#: macro steps per C call at most (the row buffer holds that many rows)
CHUNK = 4096

_lib = None


def load():
    """(ffi, lib) of the fused executor, compiled on first use (as the kernels are)."""
    global _lib
    if _lib is None:
        import cffi
        from ..models import kernels
        path = kernels.shared_library("cosim_fused", HERE, ("fused.c",),
                                      ("fused.h", kernels.HERE / "cstep.h"),
                                      includes=(kernels.HERE,), what="the fused executor")
        ffi = cffi.FFI()
        text = (HERE / "fused.h").read_text()
        ffi.cdef("\n".join(line for line in text.splitlines()
                           if not line.lstrip().startswith("#")))
        _lib = ffi, ffi.dlopen(str(path))
    return _lib


class NotFusable(Exception):
    """Why an execution cannot be fused (it then steps in Python)."""


def _names(comp) -> dict:
    """(type, vr) -> variable name of a component."""
    return {(v.type, v.vr): v.name for v in comp.description.variables}


class FusedPlan:
    """The C plan of one execution (see the module docstring); build with :func:`fuse`.
    ``chunk``: the most macro steps one :meth:`run` takes (:data:`CHUNK` when built)."""

    def __init__(self, ex):
        plan = ex.plan
        self.ex, self.plan = ex, plan
        if ex.clock.real_time:
            raise NotFusable("a real-time clock paces every step")
        if ex.extrapolation != "none":
            raise NotFusable("extrapolation")
        for i, name in enumerate(plan.names):
            if plan.ratios[i] != 1 or plan.delays[i] is not None:
                raise NotFusable(f"'{name}' is multi-rate or sampled")
        for obs in ex.observers:
            if not hasattr(obs, "observe_rows") or not hasattr(obs, "bulk_signals"):
                raise NotFusable(f"observer {type(obs).__name__} has no observe_rows")
        steps = []
        for name, comp in zip(plan.names, plan.comps):
            get = getattr(comp, "compiled_step", None)
            cs = get() if get is not None else None
            if cs is None:
                raise NotFusable(f"'{name}' has no compiled step")
            steps.append(cs)
        self.steps = steps
        index = {n: i for i, n in enumerate(plan.names)}
        names = [_names(c) for c in plan.comps]
        ffi, self.lib = load()
        self.ffi = ffi

        def slot(i: int, vtype, vr: int, what: str):
            var = names[i].get((vtype, vr))
            if vtype != VarType.REAL or var not in steps[i].index:
                raise NotFusable(f"{what} {plan.names[i]}.{var} is not a Real slot of its "
                                 "compiled step")
            return steps[i].block_address + 8 * steps[i].index[var]   # a double's address

        def ref_slot(ref: str, what: str):
            comp, var = ex.system.variable(ref)
            return slot(index[comp], var.type, var.vr, what)

        comps = ffi.new("cosim_fused_comp[]", len(steps))
        conns = []
        for i, cs in enumerate(steps):
            c = comps[i]
            c.fn = ffi.cast("void *", cs.fn_address)
            c.ctx = ffi.cast("void *", cs.ctx_address)
            c.v = ffi.cast("double *", cs.block_address)
            c.dt = plan.dts[i]
            c.in0 = len(conns)
            for vtype, vrs, srcs in plan.targets[i]:
                scaled = not all(g == 1.0 and o == 0.0 for _, _, g, o, _ in srcs)
                for vr, (k, pos, g, o, _held) in zip(vrs, srcs):
                    si, stype, svrs = plan.sources[k]
                    conns.append((slot(si, stype, svrs[pos], "connection from"),
                                  slot(i, vtype, vr, "connection to"), g, o, scaled))
            c.in1 = len(conns)
        cc = ffi.new("cosim_fused_conn[]", max(1, len(conns)))
        for m, (src, dst, g, o, scaled) in enumerate(conns):
            cc[m].src, cc[m].dst = self._ptr(src), self._ptr(dst)
            cc[m].g, cc[m].o, cc[m].scaled = g, o, int(scaled)
        # recorded signals: the union of the observers', in first-seen order
        self.signals = list(dict.fromkeys(s for obs in ex.observers for s in obs.bulk_signals))
        col = {s: j for j, s in enumerate(self.signals)}
        self.columns = [np.array([col[s] for s in obs.bulk_signals], dtype=np.intp)
                        for obs in ex.observers]
        rec = ffi.new("const double *[]", max(1, len(self.signals)))
        for j, s in enumerate(self.signals):
            rec[j] = self._ptr(ref_slot(s, "recorded signal"))
        monitor = ex.monitor
        items = monitor.items if monitor is not None else []
        lims = ffi.new("cosim_fused_limit[]", max(1, len(items)))
        for m, (lim, comp, _read, _stride, dt, _prev) in enumerate(items):
            lims[m].v = self._ptr(ref_slot(lim.signal, "limited signal"))
            lims[m].lo = -math.inf if lim.min is None else lim.min
            lims[m].hi = math.inf if lim.max is None else lim.max
            lims[m].rated = int(lim.max_rate is not None)
            lims[m].max_rate = lim.max_rate if lim.max_rate is not None else math.inf
            lims[m].dt = dt
        self.chunk = CHUNK
        self.rows = np.zeros((self.chunk, max(1, len(self.signals))))
        p = ffi.new("cosim_fused_plan *")
        p.n_comps, p.jacobi = len(steps), int(ex.algorithm == "jacobi")
        p.n_rec, p.n_lim = len(self.signals), len(items)
        p.comps, p.conns, p.rec, p.lims = comps, cc, rec, lims
        p.start_ns, p.base_ns = ex.start_ns, ex.base_ns
        self.c = p
        self._keep = (comps, cc, rec, lims)
        self._rows_ptr = ffi.cast("double *", ffi.from_buffer(self.rows))
        self._flag = ffi.new("int32_t *")
        self._times = [(c, dt) for c, dt in zip(plan.comps, plan.dts) if "time" in c.__dict__]

    def profile(self) -> None:
        """From now on, time each component's C steps (:meth:`component_seconds`)."""
        self._prof = self.ffi.new("double[]", len(self.steps))
        self.c.prof = self._prof

    def component_seconds(self) -> dict[str, float]:
        """Wall seconds spent in each component's C steps since :meth:`profile`."""
        return {n: self._prof[i] / 1e9 for i, n in enumerate(self.plan.names)}

    def _ptr(self, address: int):
        return self.ffi.cast("double *", address)

    def run(self, n0: int, n1: int) -> tuple[int, bool]:
        """Macro steps n0 .. n1 - 1 (at most :attr:`chunk`): (steps done, a limit flagged
        the last of them). The components are stored and the observers have the rows."""
        if not 0 < n1 - n0 <= self.chunk:
            raise ValueError(f"a chunk of {n1 - n0} steps (1 .. {self.chunk})")
        ex, plan = self.ex, self.plan
        t0_ns = ex.start_ns + n0 * ex.base_ns
        i = 0
        try:
            for i, cs in enumerate(self.steps):
                cs.load(n1 - n0)
        except BaseException as e:  # noqa: BLE001 - re-raised with context
            raise _fail(plan, i, t0_ns, e) from e
        monitor, lims = ex.monitor, self.c.lims
        if monitor is not None:
            for m, item in enumerate(monitor.items):
                lims[m].prev = item[5]
                lims[m].off = int(m in monitor.tripped)
        done = self.lib.cosim_fused_run(self.c, n0, n1, self._rows_ptr, self._flag)
        t_last_ns = ex.start_ns + (n0 + done - 1) * ex.base_ns
        try:
            for i, cs in enumerate(self.steps):
                cs.store()
        except BaseException as e:  # noqa: BLE001
            raise _fail(plan, i, t_last_ns, e) from e
        t_last = t_last_ns / 1e9
        for comp, dt in self._times:
            comp.time = t_last + dt
        for i in range(len(plan.comps)):
            publish(plan, i, t_last_ns + ex.base_ns, False)
        if monitor is not None:
            for m, item in enumerate(monitor.items):
                if item[0].max_rate is not None:
                    item[5] = lims[m].prev
        times = ex.start_ns + ex.base_ns * np.arange(n0 + 1, n0 + done + 1, dtype=np.int64)
        rows = self.rows[:done]
        for obs, cols in zip(ex.observers, self.columns):
            obs.observe_rows(times, rows[:, cols])
        return done, bool(self._flag[0])


def fuse(ex) -> FusedPlan | None:
    """The execution's fused plan, or None (``ex.fused_reason`` says why not)."""
    try:
        return FusedPlan(ex)
    except NotFusable as e:
        ex.fused_reason = str(e)
        return None
