"""``lookup_mooring``: the study's hysteretic mooring table (MODELS.md section 6).

The table holds one steady-state period of top-node vertical force for one sinusoidal
heave, split into the rising branch (heave velocity >= 0) and the falling branch, on a
common heave grid.  At run time::

    branch = +1 if heave_rate > 0, -1 if heave_rate < 0, unchanged if 0
    f_ref  = scale * interp(heave, table[branch]) + offset        [N]

with linear interpolation and the end values held outside the grid.  Heave is the
vessel's vertical displacement from its mean, *up* positive (``wave_sine.heave``), the
force is the line's pull on the vessel (tension positive).

CSV format: a comment line may start with ``#``; columns ``heave`` [m, increasing],
``force_rising`` [N], ``force_falling`` [N].  The default table
(``cosim/models/data/mooring_table_1to70.csv``) is made by
``tools/data/make_mooring_table.py`` for 0.057 m / 1.55 s heave at 1:70 (catenary plus
linearized line elasticity plus a drag-like damping term; see that script) - a stopgap,
right only for that motion, like the study's RIFLEX table.

``f_ref`` has direct feed-through from ``heave`` and ``heave_rate``.  The lookup is the C
kernel ``cosim/models/kernels/lookup_mooring.c`` (the component's compiled step).
"""

from __future__ import annotations

from pathlib import Path

from ..component import NativeComponent, Real, String
from ..registry import register
from . import kernels

DEFAULT_TABLE = Path(__file__).with_name("data") / "mooring_table_1to70.csv"


def read_table(path, key: str = "file") -> tuple[list[float], list[float], list[float]]:
    """(heave, force_rising, force_falling) lists from a mooring CSV.

    Bad files (missing, binary, wrong columns, a non-number, too few or non-increasing
    heave values) raise ``ValueError`` naming ``key``, the file and the line."""
    from .csvtable import read_numeric_columns

    path = str(path)
    (h, up, down), lines = read_numeric_columns(path, ("heave", "force_rising",
                                                       "force_falling"), key)
    if len(h) < 2:
        raise ValueError(f"{key}: {path}: {len(h)} table row(s), need at least 2")
    for k in range(1, len(h)):
        if not h[k] > h[k - 1]:
            raise ValueError(f"{key}: {path}:{lines[k]}: 'heave' must be strictly "
                             f"increasing ({h[k]:g} after {h[k - 1]:g})")
    return h, up, down


@register
class LookupMooring(kernels.Compiled, NativeComponent):
    """Hysteretic heave -> top-node force table; branch by the sign of heave velocity."""

    type_name = "lookup_mooring"
    variables = [
        String("file", start="", description="mooring CSV (empty: the built-in 1:70 table)"),
        Real("scale", "parameter", 1.0, "1", "force multiplier"),
        Real("offset", "parameter", 0.0, "N", "added to the force", variability="tunable"),
        Real("heave", "input", 0.0, "m", "vessel heave, up positive from the mean"),
        Real("heave_rate", "input", 0.0, "m/s", "heave velocity, up positive"),
        Real("f_ref", "output", 0.0, "N", "line force reference (tension positive)",
             depends_on=("heave", "heave_rate")),
        Real("branch", "output", 1.0, "1", "+1 rising branch, -1 falling branch",
             depends_on=("heave_rate",)),
    ]

    def check_parameters(self):
        self._h, self._up, self._down = read_table(self.file or DEFAULT_TABLE)

    def initialize(self):
        k = kernels.Kernel("cosim_lookup_mooring")
        for member, values in (("h", self._h), ("up", self._up), ("down", self._down)):
            k.attach(member, values)
        k.ptr.n, k.ptr.scale = len(self._h), self.scale
        self._block = kernels.Block("cosim_lookup_mooring_cstep", k,
                                    ("heave", "heave_rate", "offset", "branch"),
                                    ("branch", "f_ref"))
        self._block.call("cosim_lookup_mooring_init", self.__dict__)
