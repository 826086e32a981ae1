"""Compiled steppers: one generated straight-line function per step plan.

:func:`compile_stepper` turns a single-rate :class:`~cosim.master.algorithms.Plan`
(no extrapolation) into the source of one function ``step(n, t_ns)`` doing
exactly what the generic Jacobi or Gauss-Seidel stepper does, in the same
order, with the loops unrolled and the indirections resolved:

* a connection between two components whose values live in plain dicts
  (:meth:`~cosim.component.Component.value_store`, native components) is one
  dict-to-dict copy, ``D1['u'] = D0['y']``; the cache in between is skipped
  (it would hold the same value: between a source's step and the next read of
  its outputs nothing else writes them; events change only parameters and
  unconnected inputs);
* any other source is published into the plan's cache after its step and any
  other destination is set through its prepared writer, as in the generic path;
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


def compile_stepper(plan, algorithm: str, fail: Callable) -> Callable[[int, int], None]:
    """The generated ``step(n, t_ns)`` for ``plan`` (all ratios 1, no extrapolation).

    ``fail(plan, i, t_ns, exc)`` makes the error raised when component i fails.
    """
    if any(k != 1 for k in plan.ratios):
        raise ValueError("compiled steppers are single-rate")
    comps = plan.comps
    ns: dict = {"C": plan.cache, "plan": plan, "_fail": fail, "BASE": plan.base_ns}
    store = _Stores(ns).find
    # sources: a store (direct read) or the cache (published after the step)
    readers = {k: read for reads in plan.reads for k, read in reads}
    direct_src: dict[int, tuple[str, tuple[str, ...]]] = {}
    publish: list[list[int]] = [[] for _ in comps]
    for k, (ci, vtype, vrs) in enumerate(plan.sources):
        s = store(comps[ci], vtype, vrs)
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
        for j, ((vtype, vrs, srcs), (writer, _gather)) in enumerate(
                zip(plan.targets[i], plan.writes[i])):
            unit = all(g == 1.0 and o == 0.0 for _, _, g, o, _ in srcs)
            exprs = []
            for m, (k, pos, g, o, _held) in enumerate(srcs):
                v = value(k, pos)
                if not unit:
                    ns[f"G{i}_{j}_{m}"], ns[f"F{i}_{j}_{m}"] = g, o
                    v = f"{v} * G{i}_{j}_{m} + F{i}_{j}_{m}"
                exprs.append(v)
            s = store(comps[i], vtype, vrs)
            if s is not None:
                out += [f"{s[0]}[{key!r}] = {e}" for key, e in zip(s[1], exprs)]
            else:
                ns[f"W{i}_{j}"] = writer
                out.append(f"W{i}_{j}(({', '.join(exprs)},))")
        return out

    def publishes(i: int) -> list[str]:
        return [f"C[{k}] = R{k}()" for k in publish[i]]

    body: list[str] = []
    blame: dict[int, int] = {}     # body line -> component index

    def call(i: int, text: str) -> None:
        blame[len(body)] = i
        body.append(text)

    for i in range(len(comps)):
        ns[f"O{i}"], ns[f"DT{i}"] = comps[i], plan.dts[i]
    if algorithm == "gauss-seidel":
        for i in range(len(comps)):
            body += writes(i)
            call(i, f"O{i}.do_step(t, DT{i})")
            body += publishes(i)
    elif algorithm == "jacobi":
        for i in range(len(comps)):
            body += writes(i)
        for i in range(len(comps)):
            call(i, f"O{i}.do_step_begin(t, DT{i})" if plan.async_mask[i]
                 else f"O{i}.do_step(t, DT{i})")
        for i in range(len(comps)):
            if plan.async_mask[i]:
                call(i, f"O{i}.do_step_end()")
        for i in range(len(comps)):
            body += publishes(i)
    else:
        raise ValueError(f"unknown algorithm '{algorithm}'")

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
