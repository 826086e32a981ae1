"""SSP system structures (``.ssd`` files and ``.ssp`` archives) as scenarios.

The Modelica Association's System Structure and Parameterization 1.0: FMU
components, connections (optionally through an ``ssc:LinearTransformation``,
``end = factor * start + offset``), parameter sets (``ssv:ParameterSet`` inline or
in an ``.ssv`` file) as start values, ``ssd:DefaultExperiment`` start/stop time and
the OSP annotation ``osp:FixedStepAlgorithm baseStepSize`` (s) as the step.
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


def _parameter_set(el: Element) -> dict[str, tuple[object, str]]:
    """name -> (value, where) of an ``ssv:ParameterSet``."""
    if el.tag != "ssv:ParameterSet":
        raise el.unsupported("expected <ssv:ParameterSet>")
    values: dict[str, tuple[object, str]] = {}
    for params in el.only({"ssv:Parameters", "ssc:Annotations"}):
        if params.tag == "ssc:Annotations":
            raise params.unsupported()
        for p in params.only({"ssv:Parameter"}):
            kinds = p.only({"ssv:Real", "ssv:Integer", "ssv:Boolean", "ssv:String"})
            if len(kinds) != 1:
                raise UserError(f"parameter '{p.require('name')}' needs exactly one value",
                                p.where)
            values[p.require("name")] = (typed_value(kinds[0]), p.where)
    return values


_KINDS = {"Real": float, "Integer": int, "String": str,
          "Boolean": lambda s: {"true": True, "false": False, "1": True, "0": False}[s]}


def typed_value(v: Element) -> object:
    """The ``value`` of a ``<Real|Integer|Boolean|String value=...>`` element (any prefix)."""
    kind = v.tag.rpartition(":")[2]
    if "unit" in v.attrib:
        raise v.unsupported("a value with a unit (give it in the FMU's unit)")
    text = v.require("value")
    try:
        return _KINDS[kind](text)
    except (ValueError, KeyError):
        raise UserError(f"'{text}' is not a valid {kind}", v.where) from None


def _bindings(el: Element, base: Path) -> dict[str, tuple[object, str]]:
    values: dict[str, tuple[object, str]] = {}
    for b in el.only({"ssd:ParameterBinding"}):
        for attr in b.attrib:
            if attr not in ("source", "type"):
                raise UserError(f"unsupported SSP attribute '{attr}' of <{b.tag}> "
                                "(cosim does not read it)", b.where)
        if b.attrib.get("type", "application/x-ssp-parameter-set") != \
                "application/x-ssp-parameter-set":
            raise b.unsupported(f"type '{b.attrib['type']}'")
        inline = b.only({"ssd:ParameterValues"})
        if "source" in b.attrib:
            if inline:
                raise UserError("give either source= or <ssd:ParameterValues>", b.where)
            src = base / b.attrib["source"]
            if not is_file(src):
                raise UserError(f"parameter set file '{b.attrib['source']}' does not exist",
                                b.where)
            values.update(_parameter_set(parse_xml(src)))
        for pv in inline:
            for ps in pv.children:
                values.update(_parameter_set(ps))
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
    """An FMU a system file names: resolved path, model name, variable -> causality."""
    path: Path
    model_name: str
    causality: dict[str, str]


def fmu_variables(el: Element, fmu: Path, source: str) -> FmuInfo:
    """The FMU ``el`` names (as ``source``): path, model name and variables."""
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
    return FmuInfo(fmu, md.modelName, {v.name: v.causality for v in md.modelVariables})


def init_iterations(simulators: int) -> int:
    """Initialization iterations of a system file: libcosim's fixed-step algorithm
    exchanges values as many times as the system has simulators and functions, so
    an algebraic loop is resolved (or not) as far as that many iterations go."""
    return max(1, simulators)


def _component(el: Element, base: Path) -> tuple[str, dict]:
    name = el.require("name")
    if el.attrib.get("type", FMU_TYPE) != FMU_TYPE:
        raise el.unsupported(f"component type '{el.attrib['type']}' (only FMUs)")
    if el.attrib.get("implementation", "CoSimulation") not in ("CoSimulation", "any"):
        raise el.unsupported(f"implementation '{el.attrib['implementation']}'")
    info = fmu_variables(el, base / el.require("source"), el.require("source"))
    fmu, variables = info.path, info.causality
    params: dict[str, object] = {}
    connectors: set[str] = set()
    for c in el.only({"ssd:Connectors", "ssd:ParameterBindings"}):
        if c.tag == "ssd:Connectors":
            for con in c.only({"ssd:Connector"}):
                cname = con.require("name")
                if cname not in variables:
                    raise UserError(f"FMU '{el.attrib['source']}' has no variable '{cname}'",
                                    con.where)
                for t in con.only({"ssc:Real", "ssc:Integer", "ssc:Boolean", "ssc:String"}):
                    if "unit" in t.attrib:
                        raise t.unsupported("a connector unit (unit conversion)")
                connectors.add(cname)
        else:
            for key, (value, where) in _bindings(c, base).items():
                if key not in variables:
                    raise UserError(f"parameter '{key}': FMU '{el.attrib['source']}' has no "
                                    "such variable", where)
                params[key] = value
    return name, {"fmu": str(fmu), "parameters": params, "_connectors": connectors,
                  "_variables": variables}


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
    for el in root.only({"ssd:System", "ssd:DefaultExperiment"}):
        if el.tag == "ssd:System":
            system = el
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
    components: dict[str, dict] = {}
    connections: list[dict] = []
    lines = {(): root.line, ("components",): system.line, ("connections",): system.line}
    for part in system.only({"ssd:Elements", "ssd:Connections"}):
        if part.tag == "ssd:Elements":
            for c in part.only({"ssd:Component"}):
                name, spec = _component(c, base)
                if name in components:
                    raise UserError(f"component '{name}' defined twice", c.where)
                components[name] = spec
                lines[("components", name)] = c.line
            continue
        for con in part.only({"ssd:Connection"}):
            ends = []
            for e, k in (("startElement", "startConnector"), ("endElement", "endConnector")):
                if e not in con.attrib:
                    raise con.unsupported("a connection to the system's own connectors")
                comp, var = con.attrib[e], con.require(k)
                if comp not in components:
                    raise UserError(f"no component '{comp}'", con.where)
                if var not in components[comp]["_variables"]:
                    raise UserError(f"component '{comp}' has no variable '{var}'", con.where)
                ends.append(f"{comp}.{var}")
            spec = {"from": ends[0], "to": ends[1]}
            for t in con.only({"ssc:LinearTransformation"}):
                spec["gain"] = t.number("factor", 1.0)
                spec["offset"] = t.number("offset", 0.0)
            lines[("connections", len(connections))] = con.line
            connections.append(spec)
    for spec in components.values():
        del spec["_connectors"], spec["_variables"]
    data = {"name": root.attrib.get("name") or path.stem, "start": start, **master,
            "init_iterations": init_iterations(len(components)), "components": components,
            "connections": connections, "missing": missing, "lines": lines}
    if "stop" not in missing:
        data["stop"] = stop
    if "base_step" not in missing:
        data["base_step"] = step
    return data

