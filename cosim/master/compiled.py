"""Compiled steppers: one generated straight-line function per step plan.

:func:`compile_stepper` turns a :class:`~cosim.master.algorithms.Plan` into the
source of one function ``step(n, t_ns)`` doing exactly what the generic Jacobi
or Gauss-Seidel loops of :mod:`cosim.master.algorithms` do, in the same order,
with the loops unrolled and the indirections resolved:

* a connection from a single-rate component whose values live in a plain dict
  (:meth:`~cosim.component.Component.value_store`, native components) is read
  there directly, ``D1['u'] = D0['y']``, skipping the cache (it would hold the
  same value: between a source's step and the next read of its outputs nothing
  else writes them; events change only parameters and unconnected inputs);
* any other source (and a slower component's held outputs, published when the
  master reaches its time) goes through the plan's cache; any other destination
  is set through its prepared writer; an input group with linear extrapolation
  keeps the plan's gather;
* a component with step ``k h`` has its lines under ``if not n % k:``;
* sampled-data components (``plan.delays``) as in the generic loops: delayed
  outputs released first (``C[k] = PEND[k]`` under ``if n >= m and not (n - m) % k:``),
  every held output published, the due sampled components stepped, then the rest;
* Jacobi begins every concurrent step (``do_step_begin``, remote components)
  before the in-process components step, so remote physics overlaps local
  physics (the generic loop goes in component order; the results are the same,
  Jacobi steps being independent);
* gain and offset are applied only in groups that have one other than 1 and 0,
  with the same expression ``v * g + o`` as the generic gather;
* one ``try`` around the body: a failure in ``do_step`` (or
  ``do_step_begin``/``do_step_end``) is attributed to its component from the
  traceback's line, anything else propagates unchanged.

:func:`compile_sample` builds an observer's row the same way (one list display,
store lookups or one reader call per group).

The generated source is kept in :mod:`linecache` (tracebacks show it) and as
``step.source``.
"""

from __future__ import annotations

import itertools
import linecache
from typing import Callable

_serial = itertools.count(1)


def compile_stepper(plan, algorithm: str, fail: Callable,
                    extrapolation: str = "none") -> Callable[[int, int], None]:
    """The generated ``step(n, t_ns)`` for ``plan``.

    ``fail(plan, i, t_ns, exc)`` makes the error raised when component i fails.
    """
    if algorithm not in ("jacobi", "gauss-seidel"):
        raise ValueError(f"unknown algorithm '{algorithm}'")
    comps, ratios = plan.comps, plan.ratios
    linear = extrapolation == "linear"
    ns: dict = {"C": plan.cache, "CT": plan.cache_time, "P": plan.cache_prev,
                "plan": plan, "_fail": fail}
    store = _Stores(ns).find
    # a destination group whose inputs are extrapolated keeps the plan's gather
    extrapolated = [[linear and any(src[4] for src in srcs) for _, _, srcs in plan.targets[i]]
                    for i in range(len(comps))]
    through_gather = {src[0] for i in range(len(comps)) for (_, _, srcs), x in
                      zip(plan.targets[i], extrapolated[i]) if x for src in srcs}
    # sources: a store read directly (single-rate sources only: a held output must
    # not be seen before the master reaches its time) or the cache
    readers = {k: read for reads in plan.reads + plan.early_reads for k, read in reads}
    direct_src: dict[int, tuple[str, tuple[str, ...]]] = {}
    publish: list[list[int]] = [[] for _ in comps]
    delays = plan.delays
    early: list[list[int]] = [[] for _ in comps]
    for k, (ci, vtype, vrs) in enumerate(plan.sources):
        if plan.early[k]:
            early[ci].append(k)
            ns[f"R{k}"] = readers[k]
            continue
        s = (None if ratios[ci] > 1 or delays[ci] is not None or k in through_gather
             else store(comps[ci], vtype, vrs))
        if s is None:
            publish[ci].append(k)
            ns[f"R{k}"] = readers[k]
        else:
            direct_src[k] = s

    def value(k: int, pos: int) -> str:
        if k in direct_src:
            mapping, names = direct_src[k]
            return f"{mapping}[{names[pos]!r}]"
        return f"C[{k}][{pos}]"

    def writes(i: int) -> list[str]:
        out = []
        for j, ((vtype, vrs, srcs), (writer, gather)) in enumerate(
                zip(plan.targets[i], plan.writes[i])):
            s = store(comps[i], vtype, vrs)
            if extrapolated[i][j]:
                ns[f"Q{i}_{j}"] = gather
                if s is not None:
                    keys = "".join(f"{s[0]}[{key!r}], " for key in s[1])
                    out.append(f"{keys}= Q{i}_{j}(t_ns)")
                else:
                    ns[f"W{i}_{j}"] = writer
                    out.append(f"W{i}_{j}(Q{i}_{j}(t_ns))")
                continue
            unit = all(g == 1.0 and o == 0.0 for _, _, g, o, _ in srcs)
            exprs = []
            for m, (k, pos, g, o, _held) in enumerate(srcs):
                v = value(k, pos)
                if not unit:
                    ns[f"G{i}_{j}_{m}"], ns[f"F{i}_{j}_{m}"] = g, o
                    v = f"{v} * G{i}_{j}_{m} + F{i}_{j}_{m}"
                exprs.append(v)
            if s is not None:
                out += [f"{s[0]}[{key!r}] = {e}" for key, e in zip(s[1], exprs)]
            else:
                ns[f"W{i}_{j}"] = writer
                out.append(f"W{i}_{j}(({', '.join(exprs)},))")
        return out

    def publishes(i: int, when: str) -> list[str]:
        """Read component i's cached outputs; they belong to ``when`` (an expression)."""
        out = []
        for k in publish[i]:
            if linear:   # as algorithms.publish: the previous values and times too
                out += [f"P[{k}] = (C[{k}], CT[{k}])", f"C[{k}] = R{k}()", f"CT[{k}] = {when}"]
            else:
                out += [f"C[{k}] = R{k}()"] + ([f"CT[{k}] = {when}"] if ratios[i] > 1 else [])
        return out

    body: list[str] = []
    blame: dict[int, int] = {}     # body line -> component index

    def held_publish(i: int) -> list[str]:
        """A slower component's outputs, published when the master reaches its time."""
        if (ratios[i] == 1 and delays[i] is None) or not publish[i]:
            return []
        return ["if n:"] + ["    " + x for x in publishes(i, "t_ns")]

    def due(i: int, lines: list[str], call: str | None = None) -> None:
        """``lines`` (and the component's ``call``) where component i is due."""
        pad = ""
        if ratios[i] > 1 and (lines or call):
            body.append(f"if not n % K{i}:")
            pad = "    "
        body.extend(pad + x for x in lines)
        if call is not None:
            blame[len(body)] = i
            body.append(pad + call)

    def sample_step(i: int) -> None:
        """Step sampled component i, reading its feed-through outputs (before or after)."""
        dest = "PEND" if delays[i] else "C"
        reads = [f"{dest}[{k}] = R{k}()" for k in early[i]]
        due(i, reads if plan.at_inputs[i] else [], f"O{i}.do_step(t, DT{i})")
        if not plan.at_inputs[i]:
            due(i, reads)

    n_comps = range(len(comps))
    for i in n_comps:
        ns[f"O{i}"], ns[f"DT{i}"], ns[f"K{i}"] = comps[i], plan.dts[i], ratios[i]
    after = "t_ns + BASE"
    ns["BASE"], ns["PEND"] = plan.base_ns, plan.pending
    sampled = [i for i in n_comps if delays[i] is not None]
    rest = [i for i in n_comps if delays[i] is None]
    if sampled:    # as algorithms.make_stepper's sample_phase
        for key, m, k in plan.delayed:
            body.append(f"if n >= {m} and not (n - {m}) % {k}:")
            body.append(f"    C[{key}] = PEND[{key}]")
        for i in n_comps:
            due(i, held_publish(i))
        for i in sampled:
            due(i, writes(i))
            if algorithm == "gauss-seidel":
                sample_step(i)
        if algorithm == "jacobi":
            for i in sampled:
                sample_step(i)

    def own_held(i: int) -> list[str]:
        return [] if sampled else held_publish(i)

    if algorithm == "gauss-seidel":
        for i in rest:
            due(i, own_held(i) + writes(i), f"O{i}.do_step(t, DT{i})")
            if ratios[i] == 1:
                body.extend(publishes(i, after))
    else:
        for i in rest:
            due(i, own_held(i))
        for i in rest:
            due(i, writes(i))
        # every concurrent (remote) step is in flight before the in-process ones run
        for i in rest:
            if plan.async_mask[i]:
                due(i, [], f"O{i}.do_step_begin(t, DT{i})")
        for i in rest:
            if not plan.async_mask[i]:
                due(i, [], f"O{i}.do_step(t, DT{i})")
        for i in rest:
            if plan.async_mask[i]:
                due(i, [], f"O{i}.do_step_end()")
        for i in rest:
            if ratios[i] == 1:
                body.extend(publishes(i, after))

    head = ["def step(n, t_ns):", "    t = t_ns / 1e9", "    try:"]
    first = len(head) + 1          # line number of body[0]
    ns["BLAME"] = {first + b: i for b, i in blame.items()}
    lines = head + [f"        {b}" for b in body or ["pass"]] + [
        "    except BaseException as e:",
        "        i = BLAME.get(e.__traceback__.tb_lineno)",
        "        if i is None:",
        "            raise",
        "        raise _fail(plan, i, t_ns, e) from e",
    ]
    return _define(lines, ns, f"{algorithm} plan")


def compile_sample(groups: list, order: list[int]) -> Callable[[int], list]:
    """``sample(t_ns) -> [t_s, values...]`` for an observer.

    ``groups``: ``[(component, type, vrs)]``, each read as one batch (one reader
    call, or plain lookups in a value store); ``order[j]`` is the position, in the
    concatenation of the groups' values, of the j-th value of the row.
    """
    ns: dict = {}
    store = _Stores(ns).find
    flat: list[str] = []
    pre: list[str] = []
    for g, (comp, vtype, vrs) in enumerate(groups):
        s = store(comp, vtype, vrs)
        if s is None:
            ns[f"R{g}"] = comp.reader(vtype, tuple(vrs))
            pre.append(f"r{g} = R{g}()")
            flat += [f"r{g}[{m}]" for m in range(len(vrs))]
        else:
            flat += [f"{s[0]}[{key!r}]" for key in s[1]]
    row = ", ".join(["t_ns / 1e9"] + [flat[j] for j in order])
    lines = ["def sample(t_ns):"] + [f"    {p}" for p in pre] + [f"    return [{row}]"]
    return _define(lines, ns, "sampler")


class _Stores:
    """Names the value stores (:meth:`Component.value_store`) in a generated namespace."""

    def __init__(self, ns: dict):
        self.ns = ns
        self.names: dict[int, str] = {}    # id(mapping) -> its name

    def find(self, comp, vtype, vrs) -> tuple[str, tuple[str, ...]] | None:
        """(name of the mapping, its keys for ``vrs``), or None without a store."""
        found = comp.value_store(vtype, tuple(vrs))
        if found is None:
            return None
        mapping, keys = found
        name = self.names.get(id(mapping))
        if name is None:
            name = self.names[id(mapping)] = f"D{len(self.names)}"
            self.ns[name] = mapping
        return name, tuple(keys)


def _define(lines: list[str], ns: dict, what: str) -> Callable:
    """Compile the function in ``lines`` into ``ns``; its source stays visible to
    tracebacks (:mod:`linecache`) and as ``.source``."""
    source = "\n".join(lines) + "\n"
    filename = f"<cosim compiled {what} {next(_serial)}>"
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    code = compile(source, filename, "exec")
    before = set(ns)
    exec(code, ns)
    (name,) = set(ns) - before - {"__builtins__"}
    fn = ns[name]
    fn.source = source
    return fn
