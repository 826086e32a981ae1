"""Units of connected variables: parse, compare, convert.

A unit string such as ``"N"``, ``"rad/s"``, ``"rpm"``, ``"mV"``, ``"N.m"`` or
``"kg.m2"`` is parsed into an SI dimension vector and a linear map to SI
(``si = factor * value + offset``). Two units are compatible when their dimensions
match; a connection between them converts with :func:`conversion`. The empty unit
and ``"1"`` are dimensionless. Angles (rad) are dimensionless in SI; they are
tracked here as their own dimension so ``rad/s`` and ``1/s`` (Hz) do not mix
silently, except that ``rpm`` is defined as rad/s.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache

# dimension order: m, kg, s, A, K, rad
_DIMS = ("m", "kg", "s", "A", "K", "rad")


def _d(m=0, kg=0, s=0, A=0, K=0, rad=0):
    return (m, kg, s, A, K, rad)


# base symbols: (dimension, factor to SI, offset)
_BASE: dict[str, tuple[tuple, float, float]] = {
    "m": (_d(m=1), 1.0, 0.0),
    "g": (_d(kg=1), 1e-3, 0.0),
    "s": (_d(s=1), 1.0, 0.0),
    "min": (_d(s=1), 60.0, 0.0),
    "h": (_d(s=1), 3600.0, 0.0),
    "A": (_d(A=1), 1.0, 0.0),
    "K": (_d(K=1), 1.0, 0.0),
    "degC": (_d(K=1), 1.0, 273.15),
    "rad": (_d(rad=1), 1.0, 0.0),
    "deg": (_d(rad=1), math.pi / 180.0, 0.0),
    "rev": (_d(rad=1), 2 * math.pi, 0.0),
    "rpm": (_d(rad=1, s=-1), 2 * math.pi / 60.0, 0.0),
    "Hz": (_d(s=-1), 1.0, 0.0),
    "N": (_d(m=1, kg=1, s=-2), 1.0, 0.0),
    "J": (_d(m=2, kg=1, s=-2), 1.0, 0.0),
    "W": (_d(m=2, kg=1, s=-3), 1.0, 0.0),
    "Pa": (_d(m=-1, kg=1, s=-2), 1.0, 0.0),
    "V": (_d(m=2, kg=1, s=-3, A=-1), 1.0, 0.0),
    "ohm": (_d(m=2, kg=1, s=-3, A=-2), 1.0, 0.0),
    "Ohm": (_d(m=2, kg=1, s=-3, A=-2), 1.0, 0.0),
    "H": (_d(m=2, kg=1, s=-2, A=-2), 1.0, 0.0),
    "t": (_d(kg=1), 1e3, 0.0),
    "1": (_d(), 1.0, 0.0),
    "%": (_d(), 0.01, 0.0),
}
_PREFIX = {"G": 1e9, "M": 1e6, "k": 1e3, "c": 1e-2, "m": 1e-3, "u": 1e-6, "n": 1e-9}
_TOKEN = re.compile(r"([A-Za-z%]+)(-?\d+)?$")


class UnitError(ValueError):
    pass


@lru_cache(maxsize=None)
def parse(unit: str) -> tuple[tuple, float, float]:
    """``unit`` -> (dimension vector, factor to SI, offset to SI).

    Grammar: factors joined by ``.`` or ``*``, an optional single ``/`` after which
    all factors are in the denominator; a factor is a symbol with an optional SI
    prefix and integer exponent (``m2``, ``s-1``, ``m^2``).
    """
    text = (unit or "").strip().replace("^", "").replace(" ", "")
    if text in ("", "1", "-"):
        return _d(), 1.0, 0.0
    if "/" in text:
        num, _, den = text.partition("/")
        if "/" in den:
            raise UnitError(f"unit '{unit}': only one '/' is allowed")
        den = den.strip("()")
    else:
        num, den = text, ""
    dims = [0] * len(_DIMS)
    factor = 1.0
    offset = 0.0
    n_factors = 0
    for sign, part in ((1, num), (-1, den)):
        if not part or part == "1":
            continue
        for tok in re.split(r"[.*]", part):
            m = _TOKEN.match(tok)
            if not m:
                raise UnitError(f"unit '{unit}': cannot read '{tok}'")
            sym, exp = m.group(1), int(m.group(2) or 1)
            base = _lookup_symbol(sym, unit)
            d, f, off = base
            n_factors += 1
            for i in range(len(dims)):
                dims[i] += sign * exp * d[i]
            factor *= f ** (sign * exp)
            offset = off
    if offset and n_factors > 1:
        raise UnitError(f"unit '{unit}': an offset unit cannot be combined")
    return tuple(dims), factor, offset


def _lookup_symbol(sym: str, unit: str) -> tuple[tuple, float, float]:
    if sym in _BASE:
        return _BASE[sym]
    if sym == "kg":
        return _d(kg=1), 1.0, 0.0
    if len(sym) > 1 and sym[0] in _PREFIX and sym[1:] in _BASE:
        d, f, off = _BASE[sym[1:]]
        if off:
            raise UnitError(f"unit '{unit}': no prefix on '{sym[1:]}'")
        return d, f * _PREFIX[sym[0]], 0.0
    raise UnitError(f"unit '{unit}': unknown symbol '{sym}'")


def compatible(a: str, b: str) -> bool:
    return parse(a)[0] == parse(b)[0]


def conversion(src: str, dst: str) -> tuple[float, float]:
    """(gain, offset) with ``value_dst = gain * value_src + offset``.

    An empty unit on either side means "not declared": no conversion, no check.
    Raises :class:`UnitError` for incompatible units.
    """
    if not src or not dst or src == dst:
        return 1.0, 0.0
    ds, fs, os_ = parse(src)
    dd, fd, od = parse(dst)
    if ds != dd:
        raise UnitError(f"incompatible units '{src}' and '{dst}' "
                        f"({_dimstr(ds)} vs {_dimstr(dd)})")
    gain = fs / fd
    return gain, (os_ - od) / fd


def _dimstr(d: tuple) -> str:
    parts = [f"{n}^{e}" if e != 1 else n for n, e in zip(_DIMS, d) if e]
    return ".".join(parts) or "dimensionless"
