"""OSP-IS functions (``<Functions>`` of an OspSystemStructure) as native components.

``Sum`` of n inputs: ``y = u0 + ... + u{n-1}``; ``VectorSum`` of n inputs of
dimension d: ``y{j} = u0_{j} + ... + u{n-1}_{j}`` (j = 0 .. d-1), summed in input
order as libcosim does. Both have direct feed-through. A class per shape, made
on first use: component type ``cosim.functions:Sum_3`` or
``cosim.functions:VectorSum_3x2``. libcosim computes a function between the
simulators' steps from the outputs they have just published, and the simulators
read its outputs in the same exchange; :mod:`cosim.osp` adds these components
``sampled: true`` with zero computation delay at the base step, which is that
(a sampled component reads its inputs at t and its outputs are seen at t).
``LinearTransformation`` needs no component: it becomes the connection's gain
and offset.
"""

from __future__ import annotations

import re
from functools import cache

from .component import NativeComponent, Real

MAX_INPUTS = 1000   # inputs, and dimension, of one function


class VectorSumBase(NativeComponent):
    """Elementwise sum of ``inputs`` real vectors of length ``dimension``."""

    terms: list[tuple[str, tuple[str, ...]]] = []      # (output, its inputs in order)

    def initialize(self):
        d = self.__dict__
        for out, ins in self.terms:
            s = 0.0
            for name in ins:
                s += d[name]
            d[out] = s

    def step(self, t, dt):
        self.initialize()


@cache
def vector_sum(inputs: int, dimension: int | None = None) -> type[VectorSumBase]:
    """The component class summing ``inputs`` vectors of ``dimension`` (None: scalars,
    OSP-IS ``Sum``)."""
    if not (1 <= inputs <= MAX_INPUTS and 1 <= (dimension or 1) <= MAX_INPUTS):
        raise ValueError(f"inputs and dimension must be 1 .. {MAX_INPUTS}")
    if dimension is None:
        ins = [f"u{i}" for i in range(inputs)]
        terms = [("y", tuple(ins))]
        name = f"Sum_{inputs}"
    else:
        terms = [(f"y{j}", tuple(f"u{i}_{j}" for i in range(inputs)))
                 for j in range(dimension)]
        name = f"VectorSum_{inputs}x{dimension}"
    variables = [Real(u, "input", 0.0) for i in range(inputs) for u in
                 ([f"u{i}"] if dimension is None else [f"u{i}_{j}" for j in range(dimension)])]
    variables += [Real(out, "output", 0.0, depends_on=list(ins)) for out, ins in terms]
    return type(name, (VectorSumBase,), {
        "__module__": __name__, "__qualname__": name, "type_name": f"{__name__}:{name}",
        "type_description": f"OSP-IS {name.split('_')[0]}: {inputs} inputs"
                            + (f" of dimension {dimension}" if dimension else ""),
        "variables": variables, "terms": terms})


_NAME = re.compile(r"Sum_(\d+)|VectorSum_(\d+)x(\d+)")


def __getattr__(name: str):
    m = _NAME.fullmatch(name)
    if m is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    try:
        if m.group(1):
            return vector_sum(int(m.group(1)))
        return vector_sum(int(m.group(2)), int(m.group(3)))
    except ValueError as e:
        raise AttributeError(f"{name}: {e}") from None
