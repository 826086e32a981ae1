"""What server and remote share: ModelDescription <-> JSON, value layout, lifecycle ops.

The STEP vector holds every non-String input, OUTPUTS every non-String output,
both in value-reference order of the component's ModelDescription; Integer and
Boolean values travel as float64.
"""

from __future__ import annotations

from typing import Any

from ..component import Causality, ModelDescription, Variability, Variable, VarType
from .codec import schema_hash

# lifecycle operations of CTL messages (body {"op": ..., ...})
OPS = ("hello", "setup", "enter_init", "exit_init", "set", "get", "get_state",
       "set_state", "terminate", "free")


def description_to_json(md: ModelDescription) -> dict:
    return {
        "type_name": md.type_name,
        "description": md.description,
        "can_get_and_set_state": md.can_get_and_set_state,
        "default_step": md.default_step,
        "variables": [
            {"name": v.name, "causality": v.causality.value, "variability": v.variability.value,
             "type": v.type.value, "unit": v.unit, "start": v.start,
             "description": v.description, "min": v.min, "max": v.max, "vr": v.vr,
             "depends_on": None if v.depends_on is None else list(v.depends_on)}
            for v in md.variables],
    }


def description_from_json(d: dict) -> ModelDescription:
    variables = []
    for v in d["variables"]:
        v = dict(v)
        v["causality"] = Causality(v["causality"])
        v["variability"] = Variability(v["variability"])
        v["type"] = VarType(v["type"])
        if v["depends_on"] is not None:
            v["depends_on"] = tuple(v["depends_on"])
        variables.append(Variable(**v))
    return ModelDescription(type_name=d["type_name"], variables=variables,
                            description=d["description"],
                            can_get_and_set_state=d["can_get_and_set_state"],
                            default_step=d["default_step"])


def wire_variables(md: ModelDescription, causality: Causality) -> list[Variable]:
    """The variables a STEP (inputs) or OUTPUTS (outputs) message carries, in order."""
    return sorted((v for v in md.variables
                   if v.causality == causality and v.type != VarType.STRING),
                  key=lambda v: v.vr)


def wire_schema(variables: list[Variable]) -> int:
    return schema_hash(f"{v.name}:{v.type.value}" for v in variables)


def from_wire(var_type: VarType, x: float) -> Any:
    """A float64 off the wire as the variable's Python type."""
    if var_type == VarType.INTEGER:
        return int(x)
    if var_type == VarType.BOOLEAN:
        return bool(x)
    return x
