"""SSP system structures (``.ssd`` files and ``.ssp`` archives) as scenarios.

The Modelica Association's System Structure and Parameterization 1.0: FMU
components, connections (optionally through an ``ssc:LinearTransformation``,
``end = factor * start + offset``), parameter sets (``ssv:ParameterSet`` inline or
in an ``.ssv`` file) as start values, ``ssd:DefaultExperiment`` start/stop time and
the OSP annotation ``osp:FixedStepAlgorithm baseStepSize`` (s) as the step, a
component's ``osp:StepSizeHint`` as its own step (and cosim's sampling annotation), and
units: ``ssd:Units`` (``SI = factor * value + offset``), connector units converted on
a connection before its transformation (unless ``suppressUnitConversion``) and
parameter values in a unit converted to the FMU variable's unit. Nested systems are
flattened: components ``system__component``, connections through system connectors
joined; parameter bindings on systems take hierarchical names (``element.variable``,
a binding's ``prefix`` prepended), higher levels and later bindings winning.
:func:`scenario_data` turns a file into the data of a scenario (FMU paths
absolute), so ``cosim run SYSTEM.ssd`` is a scenario run with libcosim's fixed-step
semantics (Jacobi). Any element cosim does not read is an error naming file, line
and element, never ignored (geometry, which only draws the system, excepted).
"""

from __future__ import annotations

import atexit
import math
import shutil
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

from .errors import UserError
from .ssp_units import Unit, connection_conversion, converted, fmu_unit, unit_of, units_of

NS = {"http://ssp-standard.org/SSP1/SystemStructureDescription": "ssd",
      "http://ssp-standard.org/SSP1/SystemStructureCommon": "ssc",
      "http://ssp-standard.org/SSP1/SystemStructureParameterValues": "ssv",
      "http://opensimulationplatform.com/SSP/OSPAnnotations": "osp",
      "http://opensimulationplatform.com/MSMI/OSPSystemStructure": "ospis",
      "https://github.com/cosim/cosim/ssp": "cosim"}
FMU_TYPE = "application/x-fmu-sharedlibrary"
GEOMETRY = {"ssd:ElementGeometry", "ssd:ConnectorGeometry", "ssd:ConnectionGeometry",
            "ssd:SystemGeometry", "ssd:GraphicalElements"}
OSP_ANNOTATION = "com.opensimulationplatform"
COSIM_ANNOTATION = "org.cosim"     # cosim's master settings (written by cosim.ssp_export)


@dataclass
class Element:
    """An XML element with its line (1-based) in ``file``."""
    tag: str
    attrib: dict[str, str]
    line: int
    file: Path
    children: list["Element"] = field(default_factory=list)
    text: list[str] = field(default_factory=list)     # character data, in pieces

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"

    def unsupported(self, why: str = "") -> UserError:
        return UserError(f"unsupported element <{self.tag}>{': ' + why if why else ''} "
                         "(cosim does not read it)", self.where)

    def require(self, name: str) -> str:
        try:
            return self.attrib[name]
        except KeyError:
            raise UserError(f"<{self.tag}> needs the attribute '{name}'", self.where) from None

    def only(self, allowed: set[str]) -> list["Element"]:
        """The children, each of a tag in ``allowed`` (geometry skipped)."""
        out = []
        for c in self.children:
            if c.tag in GEOMETRY:
                continue
            if c.tag not in allowed:
                raise c.unsupported(f"in <{self.tag}>")
            out.append(c)
        return out

    def number(self, name: str, default: float | None = None) -> float:
        text = self.attrib.get(name)
        if text is None:
            if default is None:
                self.require(name)
            return default
        try:
            value = float(text)
        except ValueError:
            raise UserError(f"{name}='{text}' is not a number", self.where) from None
        if not math.isfinite(value):
            raise UserError(f"{name}='{text}' must be a finite number", self.where)
        return value


def parse_xml(path: Path) -> Element:
    """The root of XML file ``path``, with line numbers and prefixed tags (``ssd:System``)."""
    try:
        data = path.read_bytes()
    except OSError as e:
        raise UserError(f"cannot read {path}: {e.strerror or e}") from None
    parser = expat.ParserCreate(namespace_separator=" ")
    stack: list[Element] = []
    root: list[Element] = []

    def name(raw: str) -> str:
        uri, _, local = raw.rpartition(" ")
        return f"{NS.get(uri, uri)}:{local}" if uri else local

    def start(tag, attrs):
        el = Element(name(tag), {name(k): v for k, v in attrs.items()},
                     parser.CurrentLineNumber, path)
        (stack[-1].children if stack else root).append(el)
        stack.append(el)

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda tag: stack.pop()
    parser.CharacterDataHandler = lambda data: stack[-1].text.append(data) if stack else None
    try:
        parser.Parse(data, True)
    except expat.ExpatError as e:
        raise UserError(f"not well-formed XML: {expat.ErrorString(e.code)}",
                        f"{path}:{e.lineno}") from None
    return root[0]


_archives: list[str] = []


def _unpack(archive: Path) -> Path:
    """The SystemStructure.ssd of an .ssp archive unpacked in a temporary directory
    (removed at exit)."""
    tmp = tempfile.mkdtemp(prefix="cosim_ssp_")
    _archives.append(tmp)
    try:
        with zipfile.ZipFile(archive) as z:
            for info in z.infolist():   # no member may leave the directory
                target = (Path(tmp) / info.filename).resolve()
                if not target.is_relative_to(Path(tmp).resolve()):
                    raise UserError(f"archive member '{info.filename}' points outside it",
                                    str(archive))
            z.extractall(tmp)
    except (zipfile.BadZipFile, OSError) as e:
        raise UserError(f"not a readable .ssp (zip) archive: {e}", str(archive)) from None
    ssd = Path(tmp) / "SystemStructure.ssd"
    if not ssd.is_file():
        raise UserError("the archive has no SystemStructure.ssd at its top level", str(archive))
    return ssd


@atexit.register
def _remove_archives() -> None:
    for d in _archives:
        shutil.rmtree(d, ignore_errors=True)


def _parameter_set(el: Element, units: dict[str, Unit]) -> dict[str, tuple]:
    """name -> (value, where, Unit of the value or None) of an ``ssv:ParameterSet``
    (a unit is one of the set's own ``ssv:Units``, else of ``units``)."""
    if el.tag != "ssv:ParameterSet":
        raise el.unsupported("expected <ssv:ParameterSet>")
    parts = el.only({"ssv:Parameters", "ssv:Units", "ssc:Annotations"})
    for part in parts:
        if part.tag == "ssc:Annotations":
            raise part.unsupported()
        if part.tag == "ssv:Units":
            units = {**units, **units_of(part)}
    values: dict[str, tuple] = {}
    for params in (p for p in parts if p.tag == "ssv:Parameters"):
        for p in params.only({"ssv:Parameter"}):
            kinds = p.only({"ssv:Real", "ssv:Integer", "ssv:Boolean", "ssv:String"})
            if len(kinds) != 1:
                raise UserError(f"parameter '{p.require('name')}' needs exactly one value",
                                p.where)
            values[p.require("name")] = (typed_value(kinds[0], unit_ok=True), p.where,
                                         unit_of(kinds[0], units))
    return values


_KINDS = {"Real": float, "Integer": int, "String": str,
          "Boolean": lambda s: {"true": True, "false": False, "1": True, "0": False}[s]}


def typed_value(v: Element, unit_ok: bool = False) -> object:
    """The ``value`` of a ``<Real|Integer|Boolean|String value=...>`` element (any prefix)."""
    kind = v.tag.rpartition(":")[2]
    if "unit" in v.attrib and not (unit_ok and kind == "Real"):
        raise v.unsupported("a value with a unit (give it in the FMU's unit)")
    text = v.require("value")
    try:
        return _KINDS[kind](text)
    except (ValueError, KeyError):
        raise UserError(f"'{text}' is not a valid {kind}", v.where) from None


def _bindings(el: Element, base: Path, units: dict[str, Unit]) -> dict[str, tuple]:
    """name -> (value, where, unit) of an ``ssd:ParameterBindings`` element, later
    bindings over earlier ones, each binding's ``prefix`` prepended to its names."""
    values: dict[str, tuple] = {}
    for b in el.only({"ssd:ParameterBinding"}):
        for attr in b.attrib:
            if attr not in ("source", "type", "prefix"):
                raise UserError(f"unsupported SSP attribute '{attr}' of <{b.tag}> "
                                "(cosim does not read it)", b.where)
        if b.attrib.get("type", "application/x-ssp-parameter-set") != \
                "application/x-ssp-parameter-set":
            raise b.unsupported(f"type '{b.attrib['type']}'")
        inline = b.only({"ssd:ParameterValues"})
        found: dict[str, tuple] = {}
        if "source" in b.attrib:
            if inline:
                raise UserError("give either source= or <ssd:ParameterValues>", b.where)
            src = base / b.attrib["source"]
            if not is_file(src):
                raise UserError(f"parameter set file '{b.attrib['source']}' does not exist",
                                b.where)
            found.update(_parameter_set(parse_xml(src), {}))
        for pv in inline:
            for ps in pv.children:
                found.update(_parameter_set(ps, units))
        prefix = b.attrib.get("prefix", "")
        values.update({prefix + name: v for name, v in found.items()})
    return values


def is_file(path: Path) -> bool:
    """Whether ``path`` is a file; False also for a name the system cannot look up
    (too long, a loop of links)."""
    try:
        return path.is_file()
    except OSError:
        return False


@dataclass
class FmuInfo:
    """An FMU a system file names: resolved path, model name, variable -> causality,
    and variable -> unit ("" without one, as cosim's FMU import reads them)."""
    path: Path
    model_name: str
    causality: dict[str, str]
    units: dict[str, str]


def fmu_variables(el: Element, fmu: Path, source: str) -> FmuInfo:
    """The FMU ``el`` names (as ``source``): path, model name, causalities and units."""
    from fmpy import read_model_description
    if "://" in source:
        raise UserError(f"source '{source}': only FMU files (no {source.split('://')[0]}:// "
                        "URIs such as libcosim's proxyfmu)", el.where)
    if not is_file(fmu):
        raise UserError(f"FMU '{source}' does not exist", el.where)
    fmu = fmu.resolve()
    try:
        md = read_model_description(str(fmu), validate=False)
    except Exception as e:  # noqa: BLE001 - fmpy raises many kinds
        raise UserError(f"cannot read FMU '{source}': {e}", el.where) from None
    return FmuInfo(fmu, md.modelName, {v.name: v.causality for v in md.modelVariables},
                   {v.name: v.unit or (v.declaredType.unit if v.declaredType is not None
                                       else None) or "" for v in md.modelVariables})


def init_iterations(simulators: int) -> int:
    """Initialization iterations of a system file: libcosim's fixed-step algorithm
    exchanges values as many times as the system has simulators and functions, so
    an algebraic loop is resolved (or not) as far as that many iterations go."""
    return max(1, simulators)


def _component(el: Element, base: Path, units: dict[str, Unit]) -> tuple[str, dict]:
    name = el.require("name")
    if el.attrib.get("type", FMU_TYPE) != FMU_TYPE:
        raise el.unsupported(f"component type '{el.attrib['type']}' (only FMUs)")
    if el.attrib.get("implementation", "CoSimulation") not in ("CoSimulation", "any"):
        raise el.unsupported(f"implementation '{el.attrib['implementation']}'")
    info = fmu_variables(el, base / el.require("source"), el.require("source"))
    fmu, variables = info.path, info.units
    params: dict[str, object] = {}
    connectors: dict[str, Unit | None] = {}
    timing: dict[str, object] = {}
    for c in el.only({"ssd:Connectors", "ssd:ParameterBindings", "ssd:Annotations"}):
        if c.tag == "ssd:Annotations":
            timing.update(_component_annotations(c))
        elif c.tag == "ssd:Connectors":
            for con in c.only({"ssd:Connector"}):
                cname = con.require("name")
                if cname not in variables:
                    raise UserError(f"FMU '{el.attrib['source']}' has no variable '{cname}'",
                                    con.where)
                unit = None
                for t in con.only({"ssc:Real", "ssc:Integer", "ssc:Boolean", "ssc:String"}):
                    unit = unit_of(t, units)
                    own = fmu_unit(variables[cname])
                    if unit is not None and variables[cname] and unit.name != variables[cname] \
                            and not (own is not None and own.same(unit)):
                        raise UserError(f"connector unit '{unit.name}' is not the unit of FMU "
                                        f"variable '{cname}' ('{variables[cname]}')", t.where)
                connectors[cname] = unit
        else:
            for key, (value, where, unit) in _bindings(c, base, units).items():
                if key not in variables:
                    raise UserError(f"parameter '{key}': FMU '{el.attrib['source']}' has no "
                                    "such variable", where)
                params[key] = converted(value, unit, variables[key], f"parameter '{key}'",
                                         where)
    from .scenario.builder import resolve_paths
    params = resolve_paths(params, base)       # data files are relative to the .ssd
    return name, {"fmu": str(fmu), "parameters": params, **timing,
                  "_connectors": connectors, "_variables": variables}


def _component_annotations(el: Element) -> dict[str, object]:
    """``step`` from the OSP ``osp:StepSizeHint value`` (s), ``sampled`` and
    ``computation_delay`` from cosim's ``cosim:Component`` annotation."""
    out: dict[str, object] = {}
    for a in el.only({"ssc:Annotation"}):
        kind = a.attrib.get("type")
        if kind == OSP_ANNOTATION:
            for hint in a.only({"osp:StepSizeHint"}):
                out["step"] = hint.number("value")
        elif kind == COSIM_ANNOTATION:
            for m in a.only({"cosim:Component"}):
                out["sampled"] = m.attrib.get("sampled", "false") == "true"
                if "computationDelay" in m.attrib:
                    d = m.attrib["computationDelay"]
                    out["computation_delay"] = d if d == "sample" else m.number(
                        "computationDelay")
        else:
            raise a.unsupported(f"annotation type '{kind}'")
    return out


SEP = "__"      # a nested system's component: system__component (names are identifiers)
_TYPES = {"ssc:Real", "ssc:Integer", "ssc:Boolean", "ssc:String"}


@dataclass
class _Hop:
    """One ``ssd:Connection``: from ``start`` to ``end``, each ("c", flat component,
    variable) or ("s", system path, system connector)."""
    start: tuple
    end: tuple
    gain: float
    offset: float
    suppress: bool
    el: Element


class _Flat:
    """A system and its nested systems as one flat system: components named
    ``outer__inner__component``, connections through system connectors joined."""

    def __init__(self, base: Path, units: dict[str, Unit]):
        self.base, self.units = base, units
        self.components: dict[str, dict] = {}
        self.hops: list[_Hop] = []
        self.nodes: set[tuple] = set()          # system connectors ("s", path, name)
        self.lines: dict[tuple, int] = {}       # scenario key path -> line in the file

    def read(self, system: Element, path: tuple = ()) -> None:
        local: dict[str, str] = {}              # element name -> "c" or "s"
        allowed = {"ssd:Elements", "ssd:Connections", "ssd:ParameterBindings"} | (
            {"ssd:Connectors"} if path else set())
        bound: dict[str, tuple] = {}
        for part in system.only(allowed):
            if part.tag == "ssd:ParameterBindings":
                bound.update(_bindings(part, self.base, self.units))
            elif part.tag == "ssd:Connectors":
                for con in part.only({"ssd:Connector"}):
                    for t in con.only(_TYPES):
                        if "unit" in t.attrib:
                            raise t.unsupported("a unit on a system connector")
                    self.nodes.add(("s", path, con.require("name")))
            elif part.tag == "ssd:Elements":
                for c in part.only({"ssd:Component", "ssd:System"}):
                    name = c.require("name")
                    if name in local:
                        raise UserError(f"element '{name}' defined twice", c.where)
                    if c.tag == "ssd:System":
                        local[name] = "s"
                        self.read(c, path + (name,))
                        continue
                    local[name] = "c"
                    flat = SEP.join(path + (name,))
                    if flat in self.components:
                        raise UserError(f"component '{flat}' (nested names joined by "
                                        f"'{SEP}') defined twice", c.where)
                    self.components[flat] = _component(c, self.base, self.units)[1]
                    self.lines[("components", flat)] = c.line
            else:
                for con in part.only({"ssd:Connection"}):
                    self.hops.append(self._hop(con, path, local))
        for name, value in bound.items():   # after the inner systems': higher levels win
            self._bind(path, name, value)

    def _bind(self, path: tuple, name: str, value: tuple) -> None:
        """Set the system-level parameter ``name`` (hierarchical: ``element.variable``,
        ``system.element.variable``) of the system at ``path``."""
        v, where, unit = value
        parts = name.split(".")
        for i in range(1, len(parts)):          # the longest element path that exists
            flat = SEP.join(path + tuple(parts[:i]))
            var = ".".join(parts[i:])
            spec = self.components.get(flat)
            if spec is not None and var in spec["_variables"]:
                spec["parameters"][var] = converted(v, unit, spec["_variables"][var],
                                                     f"parameter '{name}'", where)
                return
        raise UserError(f"parameter '{name}': no component variable of that hierarchical "
                        "name in the system (element.variable)", where)

    def _hop(self, con: Element, path: tuple, local: dict) -> _Hop:
        ends = []
        for e, k in (("startElement", "startConnector"), ("endElement", "endConnector")):
            var = con.require(k)
            if e not in con.attrib:             # the system's own connector
                if not path:
                    raise con.unsupported("a connection to the top system's own connectors")
                end = ("s", path, var)
            elif local.get(con.attrib[e]) == "s":
                end = ("s", path + (con.attrib[e],), var)
            elif local.get(con.attrib[e]) == "c":
                flat = SEP.join(path + (con.attrib[e],))
                if var not in self.components[flat]["_variables"]:
                    raise UserError(f"component '{con.attrib[e]}' has no variable '{var}'",
                                    con.where)
                end = ("c", flat, var)
            else:
                raise UserError(f"no component '{con.attrib[e]}'", con.where)
            if end[0] == "s" and end not in self.nodes:
                raise UserError(f"system '{end[1][-1]}' has no connector '{var}'", con.where)
            ends.append(end)
        gain, offset = 1.0, 0.0
        for t in con.only({"ssc:LinearTransformation"}):
            gain, offset = t.number("factor", 1.0), t.number("offset", 0.0)
        suppress = con.attrib.get("suppressUnitConversion", "false")
        if suppress not in ("true", "false", "1", "0"):
            raise UserError(f"suppressUnitConversion='{suppress}' is not a boolean", con.where)
        return _Hop(ends[0], ends[1], gain, offset, suppress in ("true", "1"), con)

    def connections(self) -> list[dict]:
        """Component-to-component connections, each hop chain through system connectors
        joined: units converted first, then the chain's transformations in order."""
        by_start: dict[tuple, list[_Hop]] = {}
        for h in self.hops:
            by_start.setdefault(h.start, []).append(h)
        out: list[dict] = []

        def walk(chain: list[_Hop]) -> None:
            last = chain[-1]
            if last.end[0] == "c":
                self.lines[("connections", len(out))] = chain[0].el.line
                out.append(self._connection(chain))
                return
            if len(chain) > len(self.hops):
                raise UserError("connections through system connectors form a loop",
                                last.el.where)
            for h in by_start.get(last.end, []):    # none: a system output nobody reads
                walk(chain + [h])

        for h in self.hops:
            if h.start[0] == "c":
                walk([h])
        return out

    def _connection(self, chain: list[_Hop]) -> dict:
        (_, sc, sv), (_, ec, ev) = chain[0].start, chain[-1].end
        gain, offset = connection_conversion((self.components[sc], sv),
                                             (self.components[ec], ev), chain)
        for h in chain:
            gain, offset = h.gain * gain, h.gain * offset + h.offset
        spec = {"from": f"{sc}.{sv}", "to": f"{ec}.{ev}"}
        if (gain, offset) != (1.0, 0.0):
            spec["gain"], spec["offset"] = gain, offset
        return spec


def scenario_data(path: str | Path) -> dict:
    """The scenario (as plain data) of SSP file ``path`` (.ssd or .ssp). ``missing``:
    {"stop"|"base_step": (message, where)} for what the file does not give (the
    command line or a scenario may); ``lines``: {key path: line in the file} of the
    components and connections, for the errors the scenario's checks give."""
    path = Path(path)
    if not path.exists():
        raise UserError("system file does not exist", str(path))
    if path.suffix.lower() != ".ssp":
        return _system_data(path, path)
    ssd = _unpack(path)
    try:
        return _system_data(path, ssd)
    except UserError as e:    # named inside the archive, not in its temporary copy
        where = (e.where or str(ssd)).replace(str(ssd.parent), f"{path}!", 1)
        raise UserError(e.message, where) from None


def _system_data(path: Path, ssd: Path) -> dict:
    root = parse_xml(ssd)
    if root.tag != "ssd:SystemStructureDescription":
        raise root.unsupported("expected <ssd:SystemStructureDescription>")
    base = ssd.parent
    start, stop, step = 0.0, None, None
    master = {"algorithm": "jacobi"}
    system = None
    units: dict[str, Unit] = {}
    for el in root.only({"ssd:System", "ssd:DefaultExperiment", "ssd:Units"}):
        if el.tag == "ssd:System":
            system = el
            continue
        if el.tag == "ssd:Units":
            units = units_of(el)
            continue
        start = el.number("startTime", 0.0)
        stop = el.number("stopTime", -1.0)
        for ann in el.only({"ssd:Annotations"}):
            for a in ann.only({"ssc:Annotation"}):
                if a.attrib.get("type") == COSIM_ANNOTATION:
                    for m in a.only({"cosim:Master"}):
                        master["algorithm"] = m.attrib.get("algorithm", "jacobi")
                        master["extrapolation"] = m.attrib.get("extrapolation", "none")
                        if m.attrib.get("order"):
                            master["order"] = m.attrib["order"].split()
                    continue
                if a.attrib.get("type") != OSP_ANNOTATION:
                    raise a.unsupported(f"annotation type '{a.attrib.get('type')}'")
                for alg in a.only({"osp:Algorithm"}):
                    for fixed in alg.only({"osp:FixedStepAlgorithm"}):
                        step = fixed.number("baseStepSize")
    if system is None:
        raise UserError("no <ssd:System> in the file", root.where)
    missing = {}
    if stop is None or stop < 0:
        missing["stop"] = ("give <ssd:DefaultExperiment stopTime=...> (s)", root.where)
    if step is None:
        missing["base_step"] = ("no step size: add <ssc:Annotation type=\"com.opensimulation"
                                "platform\"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="
                                "\"0.001\"/> to <ssd:DefaultExperiment>", root.where)
    flat = _Flat(base, units)
    flat.read(system)
    components, connections = flat.components, flat.connections()
    for spec in components.values():
        del spec["_connectors"], spec["_variables"]
    described = {k: root.attrib[k] for k in ("description",) if k in root.attrib}
    data = {"name": root.attrib.get("name") or path.stem, **described, "start": start,
            **master, "init_iterations": init_iterations(len(components)),
            "components": components, "connections": connections, "missing": missing,
            "lines": {(): root.line, ("components",): system.line,
                      ("connections",): system.line, **flat.lines}}
    if "stop" not in missing:
        data["stop"] = stop
    if "base_step" not in missing:
        data["base_step"] = step
    return data

