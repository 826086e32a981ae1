"""A system: named components and the connections between them.

Connections are checked when made: the source must be an output, the
destination an input, types must agree, units must be compatible (a compatible
unit is converted by folding the factor into the connection's gain and offset),
and an input takes at most one connection. ``u = gain * convert(y) + offset``.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass

from .. import units
from ..component import Causality, Component, Variable, VarType
from ..errors import UserError
from .graph import algebraic_loops, topological_order

log = logging.getLogger("cosim.master")

_REF = re.compile(r"^\s*([A-Za-z_][\w]*)\.([\w.\[\]]+)\s*$")


def split_ref(ref: str) -> tuple[str, str]:
    """``"comp.var"`` -> ``("comp", "var")``; the variable part may contain dots."""
    m = _REF.match(ref)
    if not m:
        raise UserError(f"'{ref}' is not a reference of the form component.variable")
    return m.group(1), m.group(2)


@dataclass(frozen=True)
class Connection:
    """``dst = gain * src + offset``, with any unit conversion already folded in."""

    src: str
    src_var: Variable
    dst: str
    dst_var: Variable
    gain: float = 1.0
    offset: float = 0.0

    def __str__(self) -> str:
        return f"{self.src}.{self.src_var.name} -> {self.dst}.{self.dst_var.name}"


@dataclass
class Entry:
    name: str
    component: Component
    step: float | None  # s; None = the base step
    sampled: bool = False       # sample-and-hold at its own step (docs/design.md)
    computation_delay: float | str = 0.0   # s, or "sample" (one of its steps); sampled only


class System:
    """Components by name and their connections (libcosim: the *execution*'s simulators)."""

    def __init__(self) -> None:
        self.entries: dict[str, Entry] = {}
        self.connections: list[Connection] = []
        self._by_dst: dict[tuple[str, str], Connection] = {}

    # building --------------------------------------------------------------
    def add(self, name: str, component: Component, step: float | None = None, *,
            sampled: bool = False, computation_delay: float | str = 0.0) -> Component:
        """Add a component under ``name``; ``step`` (s) is its own step, a multiple of the base step.

        ``sampled``: a sampled-data component (a digital controller): it reads its
        inputs at its sample instant t and its feed-through outputs are seen from
        t + ``computation_delay`` (s, a multiple of the base step, at most its step;
        or ``"sample"``: one of its steps), held until the next sample's are.
        """
        if not name.isidentifier():
            raise UserError(f"component name '{name}' must be an identifier (letters, digits, _)")
        if name in self.entries:
            raise UserError(f"component '{name}' added twice")
        if step is not None and not step > 0:
            raise UserError(f"step of '{name}' must be > 0 s, got {step}")
        if computation_delay != 0.0 and not sampled:
            raise UserError(f"'{name}': a computation delay needs a sampled component")
        if computation_delay != "sample" and (
                isinstance(computation_delay, (str, bool)) or not 0 <= computation_delay < 1e9):
            raise UserError(f"computation delay of '{name}' must be a time >= 0 s or "
                            f"'sample', got {computation_delay!r}")
        component.name = name
        self.entries[name] = Entry(name, component, step, bool(sampled), computation_delay)
        return component

    def component(self, name: str) -> Component:
        try:
            return self.entries[name].component
        except KeyError:
            raise UserError(f"no component '{name}' (have: {', '.join(self.entries)})") from None

    def variable(self, ref: str) -> tuple[str, Variable]:
        comp, var = split_ref(ref)
        try:
            return comp, self.component(comp).description.variable(var)
        except KeyError as e:
            raise UserError(e.args[0]) from None

    def connect(self, src: str, dst: str, gain: float = 1.0, offset: float = 0.0) -> Connection:
        """Connect output ``src`` ("a.y") to input ``dst`` ("b.u")."""
        sname, svar = self.variable(src)
        dname, dvar = self.variable(dst)
        if svar.causality != Causality.OUTPUT:
            raise UserError(f"{src} is {svar.causality.value}, a connection must start at an output")
        if dvar.causality != Causality.INPUT:
            raise UserError(f"{dst} is {dvar.causality.value}, a connection must end at an input")
        if svar.type != dvar.type:
            raise UserError(f"{src} is {svar.type.value} but {dst} is {dvar.type.value}")
        key = (dname, dvar.name)
        if key in self._by_dst:
            raise UserError(f"{dst} is already connected from "
                            f"{self._by_dst[key].src}.{self._by_dst[key].src_var.name}; "
                            "an input takes one connection")
        if (gain != 1.0 or offset != 0.0) and svar.type != VarType.REAL:
            raise UserError(f"{src} -> {dst}: gain/offset need Real variables")
        try:
            a, b = units.conversion(svar.unit, dvar.unit)
        except units.UnitError as e:
            raise UserError(f"{src} -> {dst}: {e}") from None
        if (a, b) != (1.0, 0.0):
            log.info("%s -> %s: converting %s to %s", src, dst, svar.unit, dvar.unit)
        conn = Connection(sname, svar, dname, dvar, gain * a, gain * b + offset)
        self.connections.append(conn)
        self._by_dst[key] = conn
        return conn

    def source_of(self, comp: str, var: str) -> Connection | None:
        return self._by_dst.get((comp, var))

    # analysis ----------------------------------------------------------------
    def unconnected_inputs(self) -> list[str]:
        return [f"{n}.{v.name}" for n, e in self.entries.items()
                for v in e.component.description.inputs if (n, v.name) not in self._by_dst]

    def variable_graph(self) -> tuple[list, dict]:
        """Variable-level graph (see :mod:`cosim.master.graph`)."""
        nodes: list = []
        edges: dict = {}
        for n, e in self.entries.items():
            md = e.component.description
            ins = [v.name for v in md.inputs]
            for v in md.inputs + md.outputs:
                nodes.append((n, v.name))
            for v in md.outputs:
                deps = ins if v.depends_on is None else [d for d in v.depends_on if d in md.by_name]
                for d in deps:
                    edges.setdefault((n, d), []).append((n, v.name))
        for c in self.connections:
            edges.setdefault((c.src, c.src_var.name), []).append((c.dst, c.dst_var.name))
        return nodes, edges

    def algebraic_loops(self) -> list[list[str]]:
        """Each loop as a list of "comp.var" names in cycle order."""
        nodes, edges = self.variable_graph()
        return [[f"{c}.{v}" for c, v in loop] for loop in algebraic_loops(nodes, edges)]

    def step_order(self) -> list[str]:
        """Gauss-Seidel order: sources before the components they feed.

        Feedback cycles (which are normal: vessel <-> winch) are broken at the
        component declared first.
        """
        names = list(self.entries)
        edges: dict = {}
        for c in self.connections:
            if c.src != c.dst:
                edges.setdefault(c.src, []).append(c.dst)
        return topological_order(names, edges)

    def init_order(self) -> list[Connection]:
        """Connections sorted so that feed-through chains propagate in one pass."""
        nodes, edges = self.variable_graph()
        rank = {n: i for i, n in enumerate(topological_order(nodes, edges))}
        return sorted(self.connections, key=lambda c: rank[(c.src, c.src_var.name)])
