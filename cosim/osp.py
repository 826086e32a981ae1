"""OSP-IS system structures (``OspSystemStructure.xml``, the Open Simulation
Platform's format that libcosim reads) as scenario data.

Read, with libcosim's meaning:

* ``StartTime``, ``EndTime`` (the stop; the format allows none: ``--stop`` or a
  scenario's ``stop:``) and ``BaseStepSize`` (s).
* ``Algorithm`` ``fixedStep`` (any case): Jacobi. ``ecco`` (the adaptive-step
  power-bond algorithm) is not implemented: a warning, and fixed-step Jacobi at
  ``BaseStepSize`` (``EccoConfiguration`` and ``powerBond`` only matter to ECCO).
* ``Simulator`` (FMU ``source`` relative to the file; ``stepSize`` s, rounded
  down to a multiple of the base step as libcosim does, with a warning when it is
  not one) with ``InitialValues``.
* ``VariableConnection`` (output to input whichever is written first),
  ``VariableGroupConnection`` (groups of the FMUs' ``<modelName>_OspModelDescription.xml``,
  looked for next to the FMU, then next to the system file: connected variable by
  variable, nested groups pairwise, in file order), ``SignalConnection`` and
  ``SignalGroupConnection`` to ``Functions``: ``LinearTransformation`` (the
  connection's gain and offset), ``Sum`` and ``VectorSum`` (components of
  :mod:`cosim.functions`).
* Initialization iterations as libcosim (:func:`cosim.ssp.init_iterations`).

Anything else is an error naming file, line and element.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

from .errors import UserError
from .ssp import Element, FmuInfo, fmu_variables, init_iterations, parse_xml, typed_value
from .timebase import MAX_SECONDS, to_ns

ROOT = "ospis:OspSystemStructure"
MODEL_DESCRIPTION = "_OspModelDescription.xml"
log = logging.getLogger("cosim.osp")


def _text(el: Element) -> str:
    return "".join(el.text).strip()


def _number(el: Element) -> float:
    try:
        value = float(_text(el))
    except ValueError:
        value = math.nan
    if not abs(value) <= MAX_SECONDS:
        raise UserError(f"<{el.tag}> must be a time in s (finite, |t| <= {MAX_SECONDS:.4g}), "
                        f"got '{_text(el)}'", el.where)
    return value


@dataclass
class Group:
    """A variable group of an OspModelDescription: its variables and nested groups."""
    name: str
    where: str
    variables: list[str] = field(default_factory=list)
    groups: list["Group"] = field(default_factory=list)

    def flat(self) -> list[str]:
        """The variables, nested groups' first (in order), as libcosim connects them."""
        return [v for g in self.groups for v in g.flat()] + self.variables

    def find(self, name: str) -> "Group | None":
        for g in self.groups:
            if g.name == name:
                return g
        for g in self.groups:
            found = g.find(name)
            if found is not None:
                return found
        return None


MAX_GROUP_DEPTH = 100     # nested variable groups (the groups are walked recursively)


def _group(el: Element, fmu: FmuInfo, depth: int = 1) -> Group:
    if depth > MAX_GROUP_DEPTH:
        raise UserError(f"variable groups nested deeper than {MAX_GROUP_DEPTH} levels", el.where)
    g = Group(el.require("name"), el.where)
    for c in el.children:
        if c.tag.rpartition(":")[2] == "Variable":
            ref = c.require("ref")
            if ref not in fmu.causality:
                raise UserError(f"FMU '{fmu.path.name}' has no variable '{ref}'", c.where)
            g.variables.append(ref)
        else:
            g.groups.append(_group(c, fmu, depth + 1))
    return g


def _model_groups(fmu: FmuInfo, system_dir: Path) -> Group | None:
    """The variable groups (as the children of one root group) of ``fmu``'s
    OspModelDescription, or None when it has none."""
    for folder in (fmu.path.parent, system_dir):
        path = folder / (fmu.model_name + MODEL_DESCRIPTION)
        if path.is_file():
            break
    else:
        return None
    root = parse_xml(path)
    top = Group("", root.where)
    for el in root.children:
        kind = el.tag.rpartition(":")[2]
        if kind == "VariableGroups":
            top.groups += [_group(g, fmu) for g in el.children]
        elif kind != "UnitDefinitions":         # units: documentation, as for libcosim
            raise el.unsupported("in an OspModelDescription")
    return top


@dataclass
class Function:
    """A ``<Functions>`` entry: its signals (OSP-IS name -> component variable)."""
    kind: str
    el: Element
    inputs: dict[str, str | None]
    outputs: dict[str, str | None]
    groups: dict[str, list[str]] = field(default_factory=dict)     # VectorSum: in[i]/out
    connected: set[str] = field(default_factory=set)                # signals connected
    source: str | None = None       # LinearTransformation: the variable into "in"
    targets: list[str] = field(default_factory=list)    # ... and those "out" feeds


def _count(el: Element, name: str) -> int:
    text = el.require(name)
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= 1000:
        raise UserError(f"{name}='{text}' must be an integer 1 .. 1000", el.where)
    return n


def _function(el: Element) -> tuple[str, Function, dict | None]:
    """(name, function, component spec or None)."""
    name = el.require("name")
    kind = el.tag.rpartition(":")[2]
    if kind == "LinearTransformation":
        el.number("factor", 1.0), el.number("offset", 0.0)     # checked here, used later
        return name, Function(kind, el, {"in": "in"}, {"out": "out"}), None
    if kind == "Sum":
        n = _count(el, "inputCount")
        f = Function(kind, el, {f"in[{i}]": f"u{i}" for i in range(n)}, {"out": "y"})
        return name, f, {"type": f"cosim.functions:Sum_{n}"}
    if kind == "VectorSum":
        n, d = _count(el, "inputCount"), _count(el, "dimension")
        f = Function(kind, el, {}, {})
        for i in range(n):
            f.groups[f"in[{i}]"] = [f"u{i}_{j}" for j in range(d)]
        f.groups["out"] = [f"y{j}" for j in range(d)]
        return name, f, {"type": f"cosim.functions:VectorSum_{n}x{d}"}
    raise el.unsupported("function type (LinearTransformation, Sum, VectorSum)")


class _Builder:
    """Collects the components and connections of one file."""

    def __init__(self, path: Path):
        self.path = path
        self.fmus: dict[str, FmuInfo] = {}
        self.components: dict[str, dict] = {}
        self.functions: dict[str, Function] = {}
        self.groups: dict[str, Group | None] = {}
        self.connections: list[dict] = []
        self.warnings: list[tuple[str, str]] = []

    def simulator(self, el: Element, base_ns: int) -> None:
        name = el.require("name")
        source = el.require("source")
        if name in self.components:
            raise UserError(f"simulator '{name}' defined twice", el.where)
        fmu = fmu_variables(el, self.path.parent / source, source)
        spec: dict = {"fmu": str(fmu.path), "parameters": {}}
        if "stepSize" in el.attrib:
            ns = to_ns(el.number("stepSize"))
            if not 0 < ns <= to_ns(MAX_SECONDS):
                raise UserError(f"stepSize='{el.attrib['stepSize']}' must be a time > 0 s "
                                f"(at most {MAX_SECONDS:.4g})", el.where)
            k = max(1, ns // base_ns)
            if ns != k * base_ns:
                self.warnings.append((f"simulator '{name}': stepSize {el.attrib['stepSize']} s "
                                      f"is not a multiple of BaseStepSize; it steps every {k} "
                                      f"base steps ({k * base_ns / 1e9} s), as libcosim does",
                                      el.where))
            spec["step"] = k * base_ns / 1e9
        for iv in el.only({"ospis:InitialValues"}):
            for v in iv.only({"ospis:InitialValue"}):
                var = v.require("variable")
                if var not in fmu.causality:
                    raise UserError(f"FMU '{source}' has no variable '{var}'", v.where)
                kinds = v.only({"ospis:Real", "ospis:Integer", "ospis:Boolean", "ospis:String"})
                if len(kinds) != 1:
                    raise UserError(f"initial value of '{var}' needs exactly one value", v.where)
                spec["parameters"][var] = typed_value(kinds[0])
        self.fmus[name] = fmu
        self.components[name] = spec

    def function(self, el: Element) -> None:
        name, f, spec = _function(el)
        if name in self.components or name in self.functions:
            raise UserError(f"name '{name}' is already a simulator or function", el.where)
        self.functions[name] = f
        if spec is not None:
            self.components[name] = {**spec, "sampled": True}

    # connection ends ------------------------------------------------------
    def variable(self, v: Element) -> tuple[str, str]:
        comp, var = v.require("simulator"), v.require("name")
        if comp not in self.fmus:
            raise UserError(f"no simulator '{comp}'", v.where)
        if var not in self.fmus[comp].causality:
            raise UserError(f"simulator '{comp}' has no variable '{var}'", v.where)
        return comp, var

    def group(self, v: Element) -> Group:
        comp, name = v.require("simulator"), v.require("name")
        if comp not in self.fmus:
            raise UserError(f"no simulator '{comp}'", v.where)
        if comp not in self.groups:
            self.groups[comp] = _model_groups(self.fmus[comp], self.path.parent)
        top = self.groups[comp]
        if top is None:
            raise UserError(f"simulator '{comp}' has no variable groups: no "
                            f"{self.fmus[comp].model_name}{MODEL_DESCRIPTION} next to its "
                            "FMU or to this file", v.where)
        found = top.find(name)
        if found is None:
            raise UserError(f"simulator '{comp}' has no variable group '{name}' (have: "
                            f"{', '.join(g.name for g in top.groups)})", v.where)
        return found

    def signal(self, s: Element) -> tuple[str, Function]:
        fname = s.require("function")
        if fname not in self.functions:
            raise UserError(f"no function '{fname}'", s.where)
        return fname, self.functions[fname]

    # connections ---------------------------------------------------------
    def connect(self, a: tuple[str, str], b: tuple[str, str]) -> None:
        """Output to input, whichever of ``a``, ``b`` is the output (libcosim's rule:
        ``a`` if it is an output or calculated parameter, else ``b``)."""
        if self.fmus[a[0]].causality[a[1]] not in ("output", "calculatedParameter"):
            a, b = b, a
        self.connections.append({"from": ".".join(a), "to": ".".join(b)})

    def connect_groups(self, a: Group, b: Group, ca: str, cb: str, where: str) -> None:
        for what, x, y in (("nested groups", a.groups, b.groups),
                           ("variables", a.variables, b.variables)):
            if len(x) != len(y):
                raise UserError(f"variable groups '{ca}:{a.name}' and '{cb}:{b.name}' do not "
                                f"match: {len(x)} and {len(y)} {what}", where)
        for ga, gb in zip(a.groups, b.groups):
            self.connect_groups(ga, gb, ca, cb, where)
        for va, vb in zip(a.variables, b.variables):
            self.connect((ca, va), (cb, vb))

    def connection(self, con: Element) -> None:
        kind = con.tag.rpartition(":")[2]
        if kind == "VariableConnection":
            vs = con.only({"ospis:Variable"})
            if len(vs) != 2:
                raise UserError("a VariableConnection joins exactly two variables", con.where)
            self.connect(self.variable(vs[0]), self.variable(vs[1]))
        elif kind == "VariableGroupConnection":
            gs = con.only({"ospis:VariableGroup"})
            if len(gs) != 2:
                raise UserError("a VariableGroupConnection joins exactly two groups", con.where)
            self.connect_groups(self.group(gs[0]), self.group(gs[1]),
                                gs[0].attrib["simulator"], gs[1].attrib["simulator"], con.where)
        elif kind in ("SignalConnection", "SignalGroupConnection"):
            var, sig = (("ospis:Variable", "ospis:Signal") if kind == "SignalConnection"
                        else ("ospis:VariableGroup", "ospis:SignalGroup"))
            ends = con.only({var, sig})
            v = [e for e in ends if e.tag == var]
            s = [e for e in ends if e.tag == sig]
            if len(v) != 1 or len(s) != 1:
                raise UserError(f"a {kind} joins one <{var[6:]}> and one <{sig[6:]}>",
                                con.where)
            self.signal_connection(con, v[0], s[0], kind == "SignalGroupConnection")
        else:
            raise con.unsupported("in <ospis:Connections>")

    def signal_connection(self, con: Element, v: Element, s: Element, grouped: bool) -> None:
        fname, f = self.signal(s)
        sname = s.require("name")
        if grouped != (f.kind == "VectorSum"):
            raise UserError(f"function '{fname}' ({f.kind}) is connected by "
                            + ("SignalGroupConnection" if f.kind == "VectorSum"
                               else "SignalConnection"), con.where)
        known = f.groups if grouped else {**f.inputs, **f.outputs}
        if sname not in known:
            raise UserError(f"function '{fname}' ({f.kind}) has no signal '{sname}' (have: "
                            f"{', '.join(known)})", s.where)
        is_out = sname == "out"
        if sname in f.connected and not is_out:
            raise UserError(f"input '{fname}:{sname}' is connected twice", con.where)
        f.connected.add(sname)
        if grouped:
            comp = v.require("simulator")
            variables = self.group(v).flat()
            if len(variables) != len(f.groups[sname]):
                raise UserError(f"variable group '{comp}:{v.attrib['name']}' has "
                                f"{len(variables)} variables, function '{fname}' has "
                                f"dimension {len(f.groups[sname])}", con.where)
            pairs = [(f"{comp}.{x}", y) for x, y in zip(variables, f.groups[sname])]
        else:
            pairs = [(".".join(self.variable(v)), known[sname])]
        for here, fvar in pairs:
            if f.kind == "LinearTransformation":     # folded into a connection in finish()
                if is_out:
                    f.targets.append(here)
                else:
                    f.source = here
            elif is_out:
                self.connections.append({"from": f"{fname}.{fvar}", "to": here})
            else:
                self.connections.append({"from": here, "to": f"{fname}.{fvar}"})

    def finish(self) -> None:
        """Every function signal connected (libcosim refuses a missing one);
        LinearTransformations folded into connections."""
        for fname, f in self.functions.items():
            need = list(f.groups) if f.kind == "VectorSum" else [*f.inputs, *f.outputs]
            missing = [n for n in need if n not in f.connected]
            if missing:
                raise UserError(f"function '{fname}': no connection to {', '.join(missing)}",
                                f.el.where)
            if f.kind == "LinearTransformation":
                for target in f.targets:
                    self.connections.append({"from": f.source, "to": target,
                                             "gain": f.el.number("factor", 1.0),
                                             "offset": f.el.number("offset", 0.0)})


def scenario_data(path: str | Path) -> dict:
    """The scenario data of OSP-IS file ``path``; ``missing`` as :func:`cosim.ssp.scenario_data`'s."""
    path = Path(path)
    if not path.exists():
        raise UserError("system file does not exist", str(path))
    root = parse_xml(path)
    if root.tag != ROOT:
        raise root.unsupported("expected <OspSystemStructure> in namespace "
                               "http://opensimulationplatform.com/MSMI/OSPSystemStructure")
    parts: dict[str, Element] = {}
    for el in root.only({"ospis:StartTime", "ospis:EndTime", "ospis:BaseStepSize",
                         "ospis:Algorithm", "ospis:Simulators", "ospis:Functions",
                         "ospis:Connections", "ospis:EccoConfiguration"}):
        if el.tag in parts:
            raise UserError(f"<{el.tag}> given twice", el.where)
        parts[el.tag] = el
    if "ospis:BaseStepSize" not in parts:
        raise UserError("give <BaseStepSize> (s)", root.where)
    base = _number(parts["ospis:BaseStepSize"])
    if not to_ns(base) > 0:
        raise UserError("<BaseStepSize> must be > 0 s", parts["ospis:BaseStepSize"].where)
    data: dict = {"name": path.parent.name or path.stem, "base_step": base,
                  "algorithm": "jacobi", "missing": {}}
    data["start"] = _number(parts["ospis:StartTime"]) if "ospis:StartTime" in parts else 0.0
    if "ospis:EndTime" in parts:
        data["stop"] = _number(parts["ospis:EndTime"])
    else:
        data["missing"]["stop"] = ("an OspSystemStructure without <EndTime> has no stop time",
                                   str(path))
    b = _Builder(path)
    alg = parts.get("ospis:Algorithm")
    algorithm = _text(alg).lower() if alg is not None else "fixedstep"
    if algorithm == "ecco":
        ecco = parts.get("ospis:EccoConfiguration")
        if ecco is None:
            raise UserError("algorithm ecco needs <EccoConfiguration>", alg.where)
        b.warnings.append(("algorithm ecco (adaptive step) is not implemented: running "
                           f"fixed-step Jacobi at BaseStepSize {base} s", alg.where))
    elif algorithm != "fixedstep":
        raise alg.unsupported(f"algorithm '{_text(alg)}' (fixedStep, or ecco run as fixedStep)")
    elif "ospis:EccoConfiguration" in parts:
        b.warnings.append(("<EccoConfiguration> without <Algorithm>ecco</Algorithm>: not used "
                           "(as by libcosim)", parts["ospis:EccoConfiguration"].where))
    base_ns = to_ns(base)
    lines = {(): root.line}
    if "ospis:Simulators" in parts:
        for sim in parts["ospis:Simulators"].only({"ospis:Simulator"}):
            b.simulator(sim, base_ns)
            lines[("components", sim.attrib["name"])] = sim.line
    if "ospis:Functions" in parts:
        for fn in parts["ospis:Functions"].children:
            b.function(fn)
            lines[("components", fn.attrib["name"])] = fn.line
    if "ospis:Connections" in parts:
        lines[("connections",)] = parts["ospis:Connections"].line
        for con in parts["ospis:Connections"].children:
            first = len(b.connections)
            b.connection(con)
            lines.update({("connections", i): con.line for i in range(first, len(b.connections))})
    b.finish()
    data["lines"] = lines
    for message, where in b.warnings:
        log.warning("%s: %s", where, message)
    return {**data, "init_iterations": init_iterations(len(b.fmus) + len(b.functions)),
            "components": b.components, "connections": b.connections}
