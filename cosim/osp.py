"""OSP-IS system structures (``OspSystemStructure.xml``, the Open Simulation
Platform's format that libcosim reads) as scenario data.

Read: ``StartTime`` and ``BaseStepSize`` (s), ``Algorithm`` ``fixedStep`` (Jacobi),
``Simulators/Simulator`` (FMU ``source`` relative to the file, optional ``stepSize``
in s: the component's step) with ``InitialValues`` (start values), and
``Connections/VariableConnection`` (two ``Variable simulator= name=``, output
first as libcosim requires). The format has no stop time: run it from a scenario
(``system: OspSystemStructure.xml`` with ``stop:``). Functions, signal and group
connections and other algorithms are errors naming file, line and element.
"""

from __future__ import annotations

from pathlib import Path

from .errors import UserError
from .ssp import Element, fmu_variables, parse_xml, typed_value

ROOT = "ospis:OspSystemStructure"


def _number(el: Element) -> float:
    text = "".join(el.text).strip() if el.text else ""
    try:
        return float(text)
    except ValueError:
        raise UserError(f"<{el.tag}> must be a number (s), got '{text}'", el.where) from None


def _simulator(el: Element, base: Path) -> tuple[str, dict]:
    name = el.require("name")
    fmu, variables = fmu_variables(el, base / el.require("source"), el.attrib["source"])
    spec: dict = {"fmu": str(fmu), "parameters": {}}
    if "stepSize" in el.attrib:
        spec["step"] = el.number("stepSize")
    for iv in el.only({"ospis:InitialValues"}):
        for v in iv.only({"ospis:InitialValue"}):
            var = v.require("variable")
            if var not in variables:
                raise UserError(f"FMU '{el.attrib['source']}' has no variable '{var}'", v.where)
            kinds = v.only({"ospis:Real", "ospis:Integer", "ospis:Boolean", "ospis:String"})
            if len(kinds) != 1:
                raise UserError(f"initial value of '{var}' needs exactly one value", v.where)
            spec["parameters"][var] = typed_value(kinds[0])
    return name, {**spec, "_variables": variables}


def scenario_data(path: str | Path) -> dict:
    """The scenario data (no ``stop``) of OSP-IS file ``path``."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"system file {path} does not exist")
    root = parse_xml(path)
    if root.tag != ROOT:
        raise root.unsupported("expected <OspSystemStructure> in namespace "
                               "http://opensimulationplatform.com/MSMI/OSPSystemStructure")
    data: dict = {"name": path.parent.name or path.stem, "start": 0.0, "algorithm": "jacobi"}
    components: dict[str, dict] = {}
    connections: list[dict] = []
    for el in root.only({"ospis:StartTime", "ospis:BaseStepSize", "ospis:Algorithm",
                         "ospis:Simulators", "ospis:Connections"}):
        if el.tag == "ospis:StartTime":
            data["start"] = _number(el)
        elif el.tag == "ospis:BaseStepSize":
            data["base_step"] = _number(el)
        elif el.tag == "ospis:Algorithm":
            if "".join(el.text).strip() != "fixedStep":
                raise el.unsupported(f"algorithm '{''.join(el.text).strip()}' (only fixedStep)")
        elif el.tag == "ospis:Simulators":
            for sim in el.only({"ospis:Simulator"}):
                name, spec = _simulator(sim, path.parent)
                if name in components:
                    raise UserError(f"simulator '{name}' defined twice", sim.where)
                components[name] = spec
        else:
            for con in el.only({"ospis:VariableConnection"}):
                ends = []
                for v in con.only({"ospis:Variable"}):
                    comp, var = v.require("simulator"), v.require("name")
                    if comp not in components:
                        raise UserError(f"no simulator '{comp}'", v.where)
                    if var not in components[comp]["_variables"]:
                        raise UserError(f"simulator '{comp}' has no variable '{var}'", v.where)
                    ends.append(f"{comp}.{var}")
                if len(ends) != 2:
                    raise UserError("a VariableConnection joins exactly two variables",
                                    con.where)
                connections.append({"from": ends[0], "to": ends[1]})
    if "base_step" not in data:
        raise UserError("give <BaseStepSize> (s)", root.where)
    for spec in components.values():
        del spec["_variables"]
    return {**data, "components": components, "connections": connections}
