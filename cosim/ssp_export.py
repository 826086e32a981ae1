"""A scenario's FMU system written as an SSP 1.0 archive (``cosim export ssp``).

The archive holds ``SystemStructure.ssd`` and the FMUs under ``resources/``: one
``ssd:Component`` per scenario component with its parameters as an inline
``ssv:ParameterSet``, one ``ssd:Connection`` per connection (gain/offset as an
``ssc:LinearTransformation``), start/stop as ``ssd:DefaultExperiment``, base_step as
the OSP annotation libcosim reads, and cosim's algorithm and order (when not Jacobi)
as an ``org.cosim`` annotation that :mod:`cosim.ssp` reads back. Native components
have no FMU: they are an error naming them (``cosim fmu export`` makes one).
Events, expectations, plots and safety limits stay in the YAML: they are listed
in the returned notes.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .errors import UserError

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
COSIM = "https://github.com/cosim/cosim/ssp"        # namespace of cosim's own annotation


def _value(v) -> str:
    if isinstance(v, bool):
        return f'<ssv:Boolean value="{"true" if v else "false"}"/>'
    if isinstance(v, int):
        return f'<ssv:Integer value="{v}"/>'
    if isinstance(v, float):
        return f'<ssv:Real value="{v!r}"/>'
    if isinstance(v, str):
        return f"<ssv:String value={quoteattr(v)}/>"
    raise TypeError(type(v).__name__)


def _connectors(fmu: Path, names: list[str]) -> list[str]:
    """``ssd:Connectors`` of the connected variables ``names`` (libcosim wants them)."""
    from fmpy import read_model_description
    if not names:
        return []
    md = {v.name: v for v in read_model_description(str(fmu), validate=False).modelVariables}
    out = ["        <ssd:Connectors>"]
    for n in sorted(names):
        v = md.get(n)
        if v is None:
            continue                    # the build reports the unknown variable
        kind = v.causality if v.causality in ("input", "output", "parameter",
                                              "calculatedParameter") else "output"
        vtype = {"Float64": "Real", "Float32": "Real", "Int32": "Integer", "Int64": "Integer"}.get(
            v.type, v.type)
        out.append(f"          <ssd:Connector name={quoteattr(n)} kind=\"{kind}\">"
                   f"<ssc:{vtype}/></ssd:Connector>")
    return out + ["        </ssd:Connectors>"]


def export_ssp(scenario_path: str | Path, output: str | Path) -> list[str]:
    """Write the SSP archive ``output`` of scenario ``scenario_path``; returns notes on
    what the archive does not carry."""
    from .scenario.builder import connection_ends
    from .scenario.loader import load
    sc, src = load(scenario_path)
    output = Path(output)
    if output.suffix.lower() != ".ssp":
        raise UserError(f"output must end in .ssp, got '{output}'", "-o")
    base = src.path.parent
    native = [n for n, c in sc.components.items() if c.fmu is None]
    if native:
        raise UserError(f"component(s) {', '.join(native)} are not FMUs; an SSP system holds "
                        "FMUs only (make one with: cosim fmu export TYPE -o X.fmu)",
                        src.where("components", native[0]))
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssd:SystemStructureDescription version="1.0" name={quoteattr(sc.name or src.path.stem)}',
             f'    xmlns:ssd="{SSD}" xmlns:ssc="{SSC}" xmlns:ssv="{SSV}"',
             f'    xmlns:osp="{OSP}" xmlns:cosim="{COSIM}">',
             '  <ssd:System name="system">', "    <ssd:Elements>"]
    files: dict[str, Path] = {}
    connected: set[str] = set()
    for item in sc.connections:
        try:
            connected.update(connection_ends(item)[:2])
        except UserError:
            pass                        # located in the connections loop below
    for name, c in sc.components.items():
        fmu = Path(c.fmu) if Path(c.fmu).is_absolute() else base / c.fmu
        if not fmu.is_file():
            raise UserError(f"FMU {fmu} does not exist", src.where("components", name, "fmu"))
        if c.step is not None or c.sampled or c.remote or c.proxy:
            raise UserError("step, sampled, remote and proxy have no SSP form",
                            src.where("components", name))
        member = f"resources/{name}.fmu"
        files[member] = fmu
        lines.append(f'      <ssd:Component name={quoteattr(name)} source="{member}" '
                     'type="application/x-fmu-sharedlibrary">')
        lines += _connectors(fmu, [e.split(".", 1)[1] for e in connected
                                   if e.split(".", 1)[0] == name])
        if c.parameters:
            lines += ["        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>",
                      f'          <ssv:ParameterSet version="1.0" name={quoteattr(name)}>',
                      "            <ssv:Parameters>"]
            for key, v in c.parameters.items():
                try:
                    lines.append(f"              <ssv:Parameter name={quoteattr(key)}>"
                                 f"{_value(v)}</ssv:Parameter>")
                except TypeError:
                    raise UserError(f"a {type(v).__name__} value has no SSP form",
                                    src.where("components", name, "parameters", key)) from None
            lines += ["            </ssv:Parameters>", "          </ssv:ParameterSet>",
                      "        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"]
        lines.append("      </ssd:Component>")
    lines += ["    </ssd:Elements>", "    <ssd:Connections>"]
    for i, item in enumerate(sc.connections):
        try:
            a, b, gain, offset = connection_ends(item)
        except UserError as e:
            raise UserError(e.message, src.where("connections", i)) from None
        (sa, va), (sb, vb) = a.split(".", 1), b.split(".", 1)
        lines.append(f"      <ssd:Connection startElement={quoteattr(sa)} startConnector="
                     f"{quoteattr(va)} endElement={quoteattr(sb)} endConnector={quoteattr(vb)}>")
        if (gain, offset) != (1.0, 0.0):
            lines.append(f'        <ssc:LinearTransformation factor="{gain!r}" offset="{offset!r}"/>')
        lines.append("      </ssd:Connection>")
    lines += ["    </ssd:Connections>", "  </ssd:System>",
              f'  <ssd:DefaultExperiment startTime="{sc.start!r}" stopTime="{sc.stop!r}">',
              "    <ssd:Annotations>",
              '      <ssc:Annotation type="com.opensimulationplatform">',
              f'        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{sc.base_step!r}"/>'
              "</osp:Algorithm>",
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
    with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", "\n".join(lines))
        for member, fmu in files.items():
            z.write(fmu, member)
    notes = [f"{key} stay in the scenario YAML (SSP has no form for them)"
             for key, present in (("events", sc.events), ("expectations", sc.expect),
                                  ("plots", sc.plot), ("safety limits", sc.safety.limits))
             if present]
    if sc.algorithm != "jacobi":
        notes.append(f"other tools run the system with their own algorithm; cosim reads "
                     f"'{sc.algorithm}' back from the org.cosim annotation")
    return notes
