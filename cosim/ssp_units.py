"""SSP units (SSP 1.0 ``ssc:Unit``): definitions, and the conversions of connections
and parameter values.

A unit is SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) and ``SI = factor *
value + offset``. An FMU variable's unit string is read by :mod:`cosim.units` (the
same reading as for any connection). Errors are :class:`UserError` at the element's
``file:line`` (elements are :class:`cosim.ssp.Element`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .errors import UserError

if TYPE_CHECKING:
    from .ssp import Element


@dataclass(frozen=True)
class Unit:
    """An SSP unit: ``SI = factor * value + offset``; ``dims`` the exponents of
    kg, m, s, A, K, mol, cd, rad (``ssc:BaseUnit``)."""
    name: str
    dims: tuple
    factor: float
    offset: float

    def same(self, other: "Unit") -> bool:
        """Whether both are one unit (to round-off in the factors)."""
        gain, offset = self.to(other)
        return self.dims == other.dims and abs(gain - 1.0) < 1e-12 and abs(offset) < 1e-9

    def to(self, other: "Unit") -> tuple[float, float]:
        """(gain, offset): ``value_other = gain * value_self + offset``."""
        return self.factor / other.factor, (self.offset - other.offset) / other.factor


_BASES = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def units_of(el: Element) -> dict[str, Unit]:
    """The ``ssc:Unit`` definitions of an ``ssd:Units``/``ssv:Units`` element."""
    out = {}
    for u in el.only({"ssc:Unit"}):
        base = u.only({"ssc:BaseUnit"})
        if len(base) != 1:
            raise UserError(f"unit '{u.require('name')}' needs one <ssc:BaseUnit>", u.where)
        b = base[0]
        try:
            dims = tuple(int(b.attrib.get(d, "0")) for d in _BASES)
        except ValueError:
            raise UserError("a base unit exponent is not a whole number", b.where) from None
        out[u.require("name")] = Unit(u.attrib["name"], dims, b.number("factor", 1.0),
                                      b.number("offset", 0.0))
    return out


def unit_of(t: Element, units: dict[str, Unit]) -> Unit | None:
    """The defined unit an element's ``unit`` attribute names (None without one)."""
    name = t.attrib.get("unit")
    if name is None:
        return None
    if name not in units:
        raise UserError(f"unit '{name}' is not defined in the file's <Units>", t.where)
    return units[name]


def fmu_unit(text: str) -> Unit | None:
    """An FMU variable's unit string as cosim reads it (cosim.units), None if empty or
    unreadable."""
    from . import units
    if not text:
        return None
    try:
        d, f, o = units.parse(text)
    except units.UnitError:
        return None
    m, kg, s, a, k, rad = d
    return Unit(text, (kg, m, s, a, k, 0, 0, rad), f, o)


def converted(value, unit: Unit | None, fmu_text: str, what: str, where: str):
    """``value`` given in SSP ``unit``, in the FMU variable's unit ``fmu_text``."""
    if unit is None:
        return value
    target = fmu_unit(fmu_text)
    if target is None:
        raise UserError(f"{what} is given in '{unit.name}' but the FMU variable has no unit "
                        f"cosim reads ('{fmu_text}'): give it in the FMU's unit", where)
    if target.dims != unit.dims:
        raise UserError(f"{what}: unit '{unit.name}' cannot be converted to the FMU "
                        f"variable's unit '{fmu_text}' (other dimensions)", where)
    gain, offset = unit.to(target)
    return value if (gain, offset) == (1.0, 0.0) else gain * value + offset


def connection_conversion(start: tuple, end: tuple, chain: list) -> tuple[float, float]:
    """(gain, offset) of the unit conversion from ``start`` to ``end`` (each (spec,
    variable): the spec's ``_variables`` FMU unit strings, ``_connectors`` SSP units)
    through the connection ``chain`` (each with ``suppress`` and its element ``el``),
    beyond the one cosim makes itself between FMU variables that both declare units."""
    fmu = [spec["_variables"][var] for spec, var in (start, end)]
    cosim_converts = bool(fmu[0] and fmu[1] and fmu[0] != fmu[1])
    suppressed = [h for h in chain if h.suppress]
    if suppressed:
        if cosim_converts:
            raise suppressed[0].el.unsupported(
                f"suppressUnitConversion between FMU units '{fmu[0]}' and '{fmu[1]}' "
                "(cosim always converts between them)")
        return 1.0, 0.0
    if cosim_converts:
        return 1.0, 0.0
    su, eu = (spec["_connectors"].get(var) or fmu_unit(spec["_variables"][var])
              for spec, var in (start, end))
    if su is None or eu is None or su.same(eu):
        return 1.0, 0.0
    if su.dims != eu.dims:
        raise UserError(f"unit '{su.name}' cannot be converted to '{eu.name}' "
                        "(other dimensions)", chain[0].el.where)
    return su.to(eu)
