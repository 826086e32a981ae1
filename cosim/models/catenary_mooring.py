"""``catenary_mooring``: quasi-static lines by MoorPy's elastic catenary, Froude-scaled.

Same line files, interface, signs and scaling as ``moordyn_mooring``
(:mod:`cosim.models.scaled_mooring`), for slow motions and fast runs: at every step the
fairleads are put at the pose read now and each line's static catenary (with sea bed
contact and axial stretch; no drag, no inertia, so no hysteresis) gives its force.
Water depth, density and gravity come from the file's OPTIONS (MoorPy's reader).
"""

from __future__ import annotations

import contextlib
import io

from ..registry import register
from .scaled_mooring import ScaledMooring, scaled_mooring_variables


@register
class CatenaryMooring(ScaledMooring):
    """MoorPy quasi-static catenary lines from a MoorDyn file, model-scale in and out."""

    type_name = "catenary_mooring"
    variables = scaled_mooring_variables("quasi-static, MoorPy")

    def _open(self):
        import moorpy

        try:
            with contextlib.redirect_stdout(io.StringIO()):
                ms = moorpy.System(file=self.file)
                ms.initialize()
        except Exception as e:  # MoorPy raises bare Exceptions and ValueErrors
            raise ValueError(f"file: {self.file}: MoorPy cannot read it: "
                             f"{type(e).__name__}: {e}") from None
        self._ms = ms
        self._points = [ms.pointList[i - 1] for i in self._lines.fairlead_ids]

    def _forces(self, pose):
        lines = self._ms.lineList
        for k, p in enumerate(self._points):
            p.setPosition(list(pose[3 * k:3 * k + 3]))
            for i in p.attached:
                lines[i - 1].staticSolve()
        return [float(c) for p in self._points for c in p.getForces(lines_only=True)]

    def _start(self, pose):
        return self._forces(pose)

    def _advance(self, start, vel, t_full, dt_full):
        return self._forces([a + v * dt_full for a, v in zip(start, vel)])

    def get_state(self):
        from ..component import ComponentError

        raise ComponentError("catenary_mooring cannot save its state", self.name)
