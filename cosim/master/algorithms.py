"""Master algorithms: how one macro step moves every component from t to t + h.

Both algorithms work on a compiled :class:`Plan` (value references resolved,
connections grouped per destination, gains folded), so the hot loop makes one
batched get and one batched set per component and type. :func:`make_stepper`
returns a generated straight-line stepper for the plan (:mod:`.compiled`); the
generic loops here are the reference it is tested against.

* **Jacobi**: inputs of every due component come from the outputs all
  components had at t; then all due components step. Components that define
  ``do_step_begin``/``do_step_end`` (remote ones) are stepped concurrently.
* **Gauss-Seidel**: components step in order; each one's inputs are gathered
  right before its step, so it sees the t + h outputs of those before it.

Multi-rate: a component with step ``k h`` steps when ``n % k == 0`` (n = macro
step index) from t to t + k h; between its steps its outputs are held. The
outputs of a component with k > 1 are published when the master reaches the
component's time (read before its next step), so no component sees the future.
Extrapolation ``linear`` extrapolates held outputs of slower components from
their last two published values.

Sampled-data components (``delays``, a digital controller stepping every k base
steps) do not publish causally: at a sample instant (n % k == 0) they step
first, before the other components, with their inputs as they are at t; their
feed-through outputs (``Variable.depends_on`` not empty) are read before the
step (``Component.feedthrough_at_inputs``, FMUs) or after it (native) and are
seen by the others from t + m h (m = computation delay in base steps, 0..k),
held until the next sample's are; never extrapolated. Their other outputs
publish as a slower component's do. With sampled components, every slower
component's held outputs are published at the start of the macro step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from ..component import ComponentError, VarType
from .compiled import compile_stepper

ALGORITHMS = ("jacobi", "gauss-seidel")


@dataclass
class Plan:
    comps: list            # Component, in stepping order
    names: list[str]
    ratios: list[int]      # component step / base step
    dts: list[float]       # component step, s
    reads: list[list]      # per component: [(cache key, reader)]
    writes: list[list]     # per component: [(writer, gather)]
    cache: list            # cache key -> list of output values
    cache_time: list       # cache key -> time (ns) the values belong to
    cache_prev: list       # cache key -> previous values (linear extrapolation)
    base_ns: int
    async_mask: list[bool] = field(default_factory=list)
    # what the reads and writes were made from (for compiled steppers)
    sources: list = field(default_factory=list)  # cache key -> (component index, type, vrs)
    targets: list = field(default_factory=list)  # per component: [(type, vrs, srcs)],
    #   srcs: [(cache key, position in the key's values, gain, offset, source is held)]
    # sampled-data components
    delays: list = field(default_factory=list)   # per component: delay in base steps | None
    at_inputs: list = field(default_factory=list)  # per component: feedthrough_at_inputs
    early_reads: list = field(default_factory=list)  # per component: [(cache key, reader)]
    early: list = field(default_factory=list)    # cache key -> sampled feed-through outputs
    pending: list = field(default_factory=list)  # cache key -> values computed, not yet seen
    delayed: list = field(default_factory=list)  # [(cache key, m, k)]: released at n = m + j k


def compile_plan(system, order: list[str], base_ns: int, step_ns: dict[str, int],
                 extrapolation: str = "none", delays: dict[str, int] | None = None) -> Plan:
    """Resolve the system's connections into per-component batched reads and writes.

    ``delays``: the sampled-data components, name -> computation delay in base steps.
    """
    delays = delays or {}
    index = {n: i for i, n in enumerate(order)}
    comps = [system.entries[n].component for n in order]
    ratios = [step_ns[n] // base_ns for n in order]
    sampled = [delays.get(n) for n in order]

    def early(c) -> bool:   # a sampled component's feed-through output
        return sampled[index[c.src]] is not None and c.src_var.depends_on != ()

    # outputs each source must publish, grouped by type (and by early / held)
    published: dict[tuple[int, VarType, bool], list[int]] = {}
    for c in system.connections:
        key = (index[c.src], c.src_var.type, early(c))
        vrs = published.setdefault(key, [])
        if c.src_var.vr not in vrs:
            vrs.append(c.src_var.vr)
    keys = {k: i for i, k in enumerate(published)}
    cache: list = [None] * len(keys)
    reads: list[list] = [[] for _ in comps]
    early_reads: list[list] = [[] for _ in comps]
    for (ci, vtype, e), vrs in published.items():
        (early_reads if e else reads)[ci].append(
            (keys[(ci, vtype, e)], comps[ci].reader(vtype, tuple(vrs))))
    cache_time = [0] * len(keys)
    cache_prev: list = [None] * len(keys)

    writes: list[list] = [[] for _ in comps]
    targets: list[list] = [[] for _ in comps]
    grouped: dict[tuple[int, VarType], list] = {}
    for c in system.connections:
        grouped.setdefault((index[c.dst], c.dst_var.type), []).append(c)
    for (di, vtype), conns in grouped.items():
        vrs = tuple(c.dst_var.vr for c in conns)
        srcs = []
        for c in conns:
            src = (index[c.src], c.src_var.type, early(c))
            srcs.append((keys[src], published[src].index(c.src_var.vr), c.gain, c.offset,
                         ratios[src[0]] > 1 and sampled[src[0]] is None))
        gather = _make_gather(srcs, cache, cache_time, cache_prev, extrapolation)
        writes[di].append((comps[di].writer(vtype, vrs), gather))
        targets[di].append((vtype, vrs, srcs))
    return Plan(comps, list(order), ratios, [step_ns[n] / 1e9 for n in order], reads, writes,
                cache, cache_time, cache_prev, base_ns,
                [hasattr(c, "do_step_begin") and hasattr(c, "do_step_end") for c in comps],
                [(ci, vtype, tuple(vrs)) for (ci, vtype, _), vrs in published.items()], targets,
                sampled, [bool(c.feedthrough_at_inputs) for c in comps], early_reads,
                [e for (_, _, e) in published], [None] * len(keys),
                [(keys[(ci, vt, e)], sampled[ci], ratios[ci]) for (ci, vt, e) in published
                 if e and sampled[ci]])


def _make_gather(srcs, cache, cache_time, cache_prev, extrapolation):
    """A function (t_ns) -> input values for one destination group."""
    if extrapolation == "linear" and any(s[4] for s in srcs):
        def gather(t_ns):
            out = []
            for k, i, g, o, held in srcs:
                v = cache[k][i]
                prev = cache_prev[k]
                if held and prev is not None and cache_time[k] > prev[1]:
                    tc, tp = cache_time[k], prev[1]
                    v = v + (v - prev[0][i]) * (t_ns - tc) / (tc - tp)
                out.append(v * g + o)
            return out
        return gather
    if all(g == 1.0 and o == 0.0 for _, _, g, o, _ in srcs):
        pairs = [(k, i) for k, i, _, _, _ in srcs]
        return lambda t_ns: [cache[k][i] for k, i in pairs]
    quads = [(k, i, g, o) for k, i, g, o, _ in srcs]
    return lambda t_ns: [cache[k][i] * g + o for k, i, g, o in quads]


def _fail(plan: Plan, i: int, t_ns: int, exc: BaseException) -> ComponentError:
    if isinstance(exc, ComponentError):
        if exc.component is None:
            exc.component = plan.names[i]
        return exc
    return ComponentError(f"{type(exc).__name__}: {exc}", plan.names[i], t_ns / 1e9)


def publish(plan: Plan, i: int, t_ns: int, linear: bool) -> None:
    """Read component i's connected outputs into the cache (they belong to t_ns)."""
    cache = plan.cache
    for key, read in plan.reads[i]:
        if linear:
            plan.cache_prev[key] = (cache[key], plan.cache_time[key])
        cache[key] = read()
        plan.cache_time[key] = t_ns


def sample(plan: Plan, i: int, now: bool = False) -> None:
    """Read sampled component i's feed-through outputs: seen at once if ``now`` or
    without computation delay, else kept until :func:`release`."""
    dest = plan.cache if now or not plan.delays[i] else plan.pending
    for key, read in plan.early_reads[i]:
        dest[key] = read()


def release(plan: Plan, n: int) -> None:
    """Make the delayed sampled outputs due at macro step n visible."""
    for key, m, k in plan.delayed:
        if n >= m and not (n - m) % k:
            plan.cache[key] = plan.pending[key]


def make_stepper(plan: Plan, algorithm: str, extrapolation: str = "none",
                 compiled: bool = True) -> Callable[[int, int], None]:
    """The function ``step(n, t_ns)`` doing macro step n from t_ns to t_ns + h.

    By default a generated straight-line stepper (:mod:`cosim.master.compiled`);
    with ``compiled=False`` the generic loops below, the reference the generated
    ones are tested against.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm '{algorithm}' (expected one of {', '.join(ALGORITHMS)})")
    if compiled:
        return compile_stepper(plan, algorithm, _fail, extrapolation)
    linear = extrapolation == "linear"
    multirate = any(k > 1 for k in plan.ratios)
    cache = plan.cache
    items = list(zip(range(len(plan.comps)), plan.comps, plan.ratios, plan.dts,
                     plan.writes, plan.reads))
    cache_time = plan.cache_time

    sampled = [it for it in items if plan.delays[it[0]] is not None]
    front = bool(sampled)      # held outputs published first, sampled components step first
    delayed = bool(plan.delayed)
    held = [it for it in items if it[2] > 1 or plan.delays[it[0]] is not None]
    rest = [it for it in items if plan.delays[it[0]] is None]

    def sample_phase(n: int, t_ns: int, t: float) -> None:
        """Release delayed outputs, publish held ones, step the due sampled components."""
        if delayed:
            release(plan, n)
        if n:
            for i, comp, k, dt, writes, reads in held:
                if not n % k:
                    publish(plan, i, t_ns, linear)
        due = [it for it in sampled if not n % it[2]]
        for i, comp, k, dt, writes, reads in due:
            for write, gather in writes:
                write(gather(t_ns))
            if algorithm == "gauss-seidel":
                _sample_step(plan, i, comp, t_ns, t, dt)
        if algorithm == "jacobi":
            for i, comp, k, dt, writes, reads in due:
                _sample_step(plan, i, comp, t_ns, t, dt)

    if algorithm == "gauss-seidel" and not multirate and not linear and not front:
        def step(n: int, t_ns: int) -> None:
            t = t_ns / 1e9
            t1 = t_ns + plan.base_ns
            for i, comp, _k, dt, writes, reads in items:
                for write, gather in writes:
                    write(gather(t_ns))
                try:
                    comp.do_step(t, dt)
                except BaseException as e:  # noqa: BLE001 - re-raised with context
                    raise _fail(plan, i, t_ns, e) from e
                for key, read in reads:
                    cache[key] = read()
                    cache_time[key] = t1
        return step

    if algorithm == "gauss-seidel":
        def step(n: int, t_ns: int) -> None:
            t = t_ns / 1e9
            if front:
                sample_phase(n, t_ns, t)
            for i, comp, k, dt, writes, reads in rest:
                if n % k:
                    continue
                if k > 1 and n and not front:
                    publish(plan, i, t_ns, linear)
                for write, gather in writes:
                    write(gather(t_ns))
                try:
                    comp.do_step(t, dt)
                except BaseException as e:  # noqa: BLE001
                    raise _fail(plan, i, t_ns, e) from e
                if k == 1:
                    publish(plan, i, t_ns + plan.base_ns, linear)
        return step

    asyncs = plan.async_mask

    def step(n: int, t_ns: int) -> None:  # Jacobi
        t = t_ns / 1e9
        if front:
            sample_phase(n, t_ns, t)
        due = [it for it in rest if not n % it[2]]
        for i, comp, k, dt, writes, reads in due:
            if k > 1 and n and not front:
                publish(plan, i, t_ns, linear)
        for i, comp, k, dt, writes, reads in due:
            for write, gather in writes:
                write(gather(t_ns))
        for i, comp, k, dt, writes, reads in due:
            try:
                if asyncs[i]:
                    comp.do_step_begin(t, dt)
                else:
                    comp.do_step(t, dt)
            except BaseException as e:  # noqa: BLE001
                raise _fail(plan, i, t_ns, e) from e
        for i, comp, k, dt, writes, reads in due:
            if asyncs[i]:
                try:
                    comp.do_step_end()
                except BaseException as e:  # noqa: BLE001
                    raise _fail(plan, i, t_ns, e) from e
        for i, comp, k, dt, writes, reads in due:
            if k == 1:
                publish(plan, i, t_ns + plan.base_ns, linear)
    return step


def _sample_step(plan: Plan, i: int, comp, t_ns: int, t: float, dt: float) -> None:
    """Step sampled component i (inputs already set), reading its feed-through outputs
    before the step if they reflect the inputs at once, else after it."""
    if plan.at_inputs[i]:
        sample(plan, i)
    try:
        comp.do_step(t, dt)
    except BaseException as e:  # noqa: BLE001
        raise _fail(plan, i, t_ns, e) from e
    if not plan.at_inputs[i]:
        sample(plan, i)
