"""A scenario's system written as an SSP 1.0 archive (``cosim export ssp``).

The archive holds ``SystemStructure.ssd`` and one FMU per component type under
``resources/``: a scenario FMU as it is, a native component exported by
:func:`cosim.fmi.export.export_fmu` (the same class, with its compiled kernels, in a
pythonfmu FMU; built once per type, parameters are start values). One
``ssd:Component`` per component with its parameters as an inline
``ssv:ParameterSet`` (typed as the FMU variable), one ``ssd:Connection`` per
connection (gain/offset as an ``ssc:LinearTransformation``), start/stop as
``ssd:DefaultExperiment``, base_step as the OSP annotation libcosim reads, and
cosim's algorithm and order (when not Jacobi) as an ``org.cosim`` annotation that
:mod:`cosim.ssp` reads back; a component's own step as the OSP step size hint, its
sampling as an ``org.cosim`` component annotation. What SSP has no form for (events, expectations,
recording, plots, safety, real time) is listed in the returned notes, each at its
line, and :func:`companion_scenario` keeps it in a scenario that runs the archive.
"""

from __future__ import annotations

import os
import re
import tempfile
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .errors import UserError

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
COSIM = "https://github.com/cosim/cosim/ssp"        # namespace of cosim's own annotation

# top-level scenario keys the archive carries; every other key stays in the YAML
CARRIED = ("name", "description", "start", "stop", "base_step", "algorithm", "order",
           "extrapolation", "components", "connections", "system")
_SSV_TYPE = {"Float64": "Real", "Float32": "Real", "Int32": "Integer", "Int64": "Integer",
             "Int8": "Integer", "Int16": "Integer", "UInt8": "Integer", "UInt16": "Integer",
             "UInt32": "Integer", "UInt64": "Integer", "Enumeration": "Integer"}


def _value(v, kind: str | None, name: str) -> str:
    """``<ssv:Real|Integer|Boolean|String value=.../>`` of parameter ``name`` = ``v``,
    converted to FMU type ``kind`` (Real, Integer, Boolean, String) as a native
    component converts a parameter; by its Python type when ``kind`` is None."""
    from types import SimpleNamespace
    from .component import VarType, _coerce
    if kind is None:
        kind = {bool: "Boolean", int: "Integer", float: "Real", str: "String"}.get(type(v))
    vtype = {"Real": VarType.REAL, "Integer": VarType.INTEGER, "Boolean": VarType.BOOLEAN,
             "String": VarType.STRING}.get(kind)
    if vtype is None or not isinstance(v, (bool, int, float, str)):
        raise TypeError(f"a {type(v).__name__} value" + (f" for a {kind} variable" if kind else ""))
    v = _coerce(SimpleNamespace(type=vtype, name=name), v)    # ValueError: not convertible
    text = {VarType.REAL: repr, VarType.INTEGER: str, VarType.STRING: str,
            VarType.BOOLEAN: lambda b: "true" if b else "false"}[vtype](v)
    return f"<ssv:{kind} value={quoteattr(text)}/>"     # a Real is finite: the scenario checked


def _fmu_variables(fmu: Path) -> dict:
    from fmpy import read_model_description
    return {v.name: v for v in read_model_description(str(fmu), validate=False).modelVariables}


def _connectors(variables: dict, names: list[str]) -> list[str]:
    """``ssd:Connectors`` of the connected variables ``names`` (libcosim wants them)."""
    if not names:
        return []
    out = ["        <ssd:Connectors>"]
    for n in sorted(names):
        v = variables.get(n)
        if v is None:
            continue                    # the build reports the unknown variable
        kind = v.causality if v.causality in ("input", "output", "parameter",
                                              "calculatedParameter") else "output"
        out.append(f"          <ssd:Connector name={quoteattr(n)} kind=\"{kind}\">"
                   f"<ssc:{_SSV_TYPE.get(v.type, v.type)}/></ssd:Connector>")
    return out + ["        </ssd:Connectors>"]


class _Fmus:
    """The archive's FMUs: member name -> file, one member per FMU file or native type
    (a native type is exported once, into ``tmp``)."""

    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.files: dict[str, Path] = {}
        self.members: dict[str, str] = {}       # FMU path or "type:NAME" -> member
        self.variables: dict[str, dict] = {}    # member -> FMU variables by name

    def _add(self, key: str, stem: str, make) -> str:
        member = self.members.get(key)
        if member is None:
            stem = re.sub(r"[^\w.-]", "_", stem)
            member, n = f"resources/{stem}.fmu", 1
            while member in self.files:
                n += 1
                member = f"resources/{stem}_{n}.fmu"
            fmu = make(self.tmp / Path(member).name)
            self.files[member], self.members[key] = fmu, member
            self.variables[member] = _fmu_variables(fmu)
        return member

    def file(self, fmu: Path) -> str:
        return self._add(str(fmu.resolve()), fmu.stem, lambda _: fmu)

    def data(self, path: Path, component: str) -> str:
        """The member of data file ``path`` of ``component`` (resources/data/COMPONENT/NAME)."""
        safe = re.sub(r"[^\w.-]", "_", component)
        member = f"resources/data/{safe}/{path.name}"
        self.files[member] = path
        return member

    def native(self, type_name: str, where: str) -> str:
        from .fmi.export import export_fmu

        def make(path: Path) -> Path:
            try:
                return export_fmu(type_name, path)
            except UserError as e:
                raise UserError(f"cannot export type '{type_name}' as an FMU: {e.message}",
                                where) from None
        return self._add("type:" + type_name, type_name, make)


def _component_annotations(c) -> list[str]:
    """A component's own step as the OSP step size hint (libcosim reads it), sampling
    as cosim's annotation (:mod:`cosim.ssp` reads both back)."""
    if c.step is None and not c.sampled:
        return []
    out = ["        <ssd:Annotations>"]
    if c.step is not None:
        out += ['          <ssc:Annotation type="com.opensimulationplatform">'
                f'<osp:StepSizeHint value="{c.step!r}"/></ssc:Annotation>']
    if c.sampled:
        delay = "" if c.computation_delay is None else \
            f" computationDelay={quoteattr(str(c.computation_delay))}"
        out += ['          <ssc:Annotation type="org.cosim">'
                f'<cosim:Component sampled="true"{delay}/></ssc:Annotation>']
    return out + ["        </ssd:Annotations>"]


def _notes(src) -> list[str]:
    """A located note for each top-level scenario key the archive does not carry."""
    keys = [k[0] for k in src.lines if len(k) == 1 and k[0] not in CARRIED]
    return [f"{src.where(k)}: has no SSP form; it stays in the scenario YAML "
            "(cosim export ssp --scenario writes one that runs the archive)" for k in keys]


def export_ssp(scenario_path: str | Path, output: str | Path) -> list[str]:
    """Write the SSP archive ``output`` of scenario ``scenario_path``; returns notes on
    what the archive does not carry (each ``file:line: key: ...``)."""
    from .scenario.builder import connection_ends, file_parameters, resolve_paths
    from .scenario.loader import load
    sc, src = load(scenario_path)
    notes = _notes(src)
    output = Path(output)
    if output.suffix.lower() != ".ssp":
        raise UserError(f"output must end in .ssp, got '{output}'", "-o")
    base = src.path.parent
    desc = f" description={quoteattr(sc.description.strip())}" if sc.description.strip() else ""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssd:SystemStructureDescription version="1.0" '
             f'name={quoteattr(sc.name or src.path.stem)}{desc}',
             f'    xmlns:ssd="{SSD}" xmlns:ssc="{SSC}" xmlns:ssv="{SSV}"',
             f'    xmlns:osp="{OSP}" xmlns:cosim="{COSIM}">',
             '  <ssd:System name="system">', "    <ssd:Elements>"]
    connected: set[str] = set()
    for item in sc.connections:
        try:
            connected.update(connection_ends(item)[:2])
        except UserError:
            pass                        # located in the connections loop below
    with tempfile.TemporaryDirectory(prefix="cosim_ssp_export_") as tmp:
        fmus = _Fmus(Path(tmp))
        for name, c in sc.components.items():
            if c.remote or c.proxy:
                raise UserError("remote and proxy components have no SSP form (a system "
                                "file holds the models themselves)", src.where("components", name))
            if c.sampled:
                notes.append(f"{src.where('components', name, 'sampled')}: other tools see "
                             "only the step hint; sampling (sample and hold, computation "
                             "delay) is cosim's, read back from the org.cosim annotation")
            if c.fmu is None:
                member = fmus.native(c.type, src.where("components", name, "type"))
            else:
                fmu = Path(c.fmu) if Path(c.fmu).is_absolute() else base / c.fmu
                if not fmu.is_file():
                    raise UserError(f"FMU {fmu} does not exist",
                                    src.where("components", name, "fmu"))
                member = fmus.file(fmu)
            variables = fmus.variables[member]
            params = dict(c.parameters)
            for key in file_parameters(params):     # the data file travels in the archive
                path = Path(resolve_paths({key: params[key]}, base)[key])
                if not path.is_file():
                    raise UserError(f"file {path} does not exist",
                                    src.where("components", name, "parameters", key))
                params[key] = fmus.data(path, name)
                notes.append(f"{src.where('components', name, 'parameters', key)}: {path.name} "
                             f"travels in the archive as {params[key]}; cosim reads it from "
                             "there, other tools pass the path to the FMU as it is")
            lines.append(f'      <ssd:Component name={quoteattr(name)} source="{member}" '
                         'type="application/x-fmu-sharedlibrary">')
            lines += _connectors(variables, [e.split(".", 1)[1] for e in connected
                                             if e.split(".", 1)[0] == name])
            if params:
                lines += ["        <ssd:ParameterBindings><ssd:ParameterBinding>"
                          "<ssd:ParameterValues>",
                          f'          <ssv:ParameterSet version="1.0" name={quoteattr(name)}>',
                          "            <ssv:Parameters>"]
                for key, v in params.items():
                    var = variables.get(key)
                    kind = _SSV_TYPE.get(var.type, var.type) if var is not None else None
                    try:
                        lines.append(f"              <ssv:Parameter name={quoteattr(key)}>"
                                     f"{_value(v, kind, key)}</ssv:Parameter>")
                    except (TypeError, ValueError) as e:
                        why = f"{e} has no SSP form" if isinstance(e, TypeError) else str(e)
                        raise UserError(why, src.where(
                            "components", name, "parameters", key)) from None
                lines += ["            </ssv:Parameters>", "          </ssv:ParameterSet>",
                          "        </ssd:ParameterValues></ssd:ParameterBinding>"
                          "</ssd:ParameterBindings>"]
            lines += _component_annotations(c)
            lines.append("      </ssd:Component>")
        lines += ["    </ssd:Elements>", "    <ssd:Connections>"]
        for i, item in enumerate(sc.connections):
            try:
                a, b, gain, offset = connection_ends(item)
            except UserError as e:
                raise UserError(e.message, src.where("connections", i)) from None
            (sa, va), (sb, vb) = a.split(".", 1), b.split(".", 1)
            lines.append(f"      <ssd:Connection startElement={quoteattr(sa)} startConnector="
                         f"{quoteattr(va)} endElement={quoteattr(sb)} "
                         f"endConnector={quoteattr(vb)}>")
            if (gain, offset) != (1.0, 0.0):
                lines.append(f'        <ssc:LinearTransformation factor="{gain!r}" '
                             f'offset="{offset!r}"/>')
            lines.append("      </ssd:Connection>")
        lines += ["    </ssd:Connections>", "  </ssd:System>",
                  f'  <ssd:DefaultExperiment startTime="{sc.start!r}" stopTime="{sc.stop!r}">',
                  "    <ssd:Annotations>",
                  '      <ssc:Annotation type="com.opensimulationplatform">',
                  f'        <osp:Algorithm><osp:FixedStepAlgorithm '
                  f'baseStepSize="{sc.base_step!r}"/></osp:Algorithm>',
                  "      </ssc:Annotation>"]
        if sc.algorithm != "jacobi" or sc.order or sc.extrapolation != "none":
            order = f" order={quoteattr(' '.join(sc.order))}" if sc.order else ""
            lines += ['      <ssc:Annotation type="org.cosim">',
                      f'        <cosim:Master algorithm="{sc.algorithm}" '
                      f'extrapolation="{sc.extrapolation}"{order}/>',
                      "      </ssc:Annotation>"]
        lines += ["    </ssd:Annotations>", "  </ssd:DefaultExperiment>",
                  "</ssd:SystemStructureDescription>", ""]
        output.parent.mkdir(parents=True, exist_ok=True)
        part = output.with_name(output.name + ".part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd", "\n".join(lines))
            for member, fmu in fmus.files.items():
                z.write(fmu, member)
        os.replace(part, output)
    if sc.algorithm != "jacobi":
        notes.append(f"{src.where('algorithm')}: other tools run the system with their own "
                     f"algorithm; cosim reads '{sc.algorithm}' back from the org.cosim "
                     "annotation")
    return notes


def companion_scenario(scenario_path: str | Path, archive: str | Path,
                       output: str | Path) -> Path:
    """Write scenario ``output``: ``system: ARCHIVE`` (relative to it) plus every
    top-level key of ``scenario_path`` the archive does not carry (events,
    expectations, recording, plots, safety, real time ...), so that running it runs
    the original scenario from the archive."""
    import yaml
    from .scenario.loader import load
    _, src = load(scenario_path)
    data = yaml.safe_load(src.text)
    output = Path(output)
    rel = os.path.relpath(Path(archive).resolve(), output.resolve().parent)
    out = {"name": data.get("name") or src.path.stem, "system": rel,
           **{k: v for k, v in data.items() if k not in CARRIED}}
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(f"# written by cosim export ssp from {src.path}\n"
                      + yaml.safe_dump(out, sort_keys=False))
    return output
