"""``moordyn_mooring``: dynamic mooring lines by MoorDyn (lumped mass), Froude-scaled.

The interface, signs and scaling are :mod:`cosim.models.scaled_mooring`'s.  MoorDyn runs
on a copy of the line file in a private temporary directory (it may write log and output
files next to its input) and its console output - printed from C++, also the progress
``t = ...`` of every step - goes to a capture file: fds 1 and 2 are redirected around
each MoorDyn call and restored (process-wide; another thread's prints during a MoorDyn
call land in the capture).  Its ``ERR`` lines are quoted in errors.

* Start: MoorDyn's own initial-condition relaxation at the start pose (static
  equilibrium; ``tests/mooring`` checks it against MoorPy's catenary).
* Step: MoorDyn moves each fairlead linearly from its pose at the step's start to the
  pose read now, i.e. it gets the start position and the velocity
  (new - old) / dt_full, and integrates with its own ``dtM`` inside the step.
* A bad file is a ``ValueError`` naming the file and, when MoorDyn says it, the line;
  a MoorDyn failure while stepping (NaN, blow-up) is a ``ComponentError`` at that time.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

from ..component import ComponentError
from ..registry import register
from .scaled_mooring import ScaledMooring, scaled_mooring_variables

_LIBC = ctypes.CDLL(None)
_TRIM = 1 << 20


class QuietConsole:
    """Context manager sending fds 1 and 2 to a capture file while C code runs."""

    def __init__(self):
        self._cap = tempfile.TemporaryFile()
        self._fd = self._cap.fileno()
        self._saved = None

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        _LIBC.fflush(None)
        self._saved = (os.dup(1), os.dup(2))
        os.dup2(self._fd, 1)
        os.dup2(self._fd, 2)
        return self

    def __exit__(self, *exc):
        _LIBC.fflush(None)
        out, err = self._saved
        os.dup2(out, 1)
        os.dup2(err, 2)
        os.close(out)
        os.close(err)
        self._saved = None
        if exc[0] is None and os.lseek(self._fd, 0, os.SEEK_CUR) > _TRIM:
            os.ftruncate(self._fd, 0)
            os.lseek(self._fd, 0, os.SEEK_SET)
        return False

    def errors(self, replace=()) -> str:
        """MoorDyn's ERR lines (and the ones after them) from the capture, last first."""
        self._cap.seek(0)
        text = self._cap.read().decode("utf-8", errors="replace")
        self._cap.seek(0, 2)
        for a, b in replace:
            text = text.replace(a, b)
        out = []
        for block in re.split(r"(?=ERR )", text)[1:]:
            block = re.sub(r"ERR \S+:\d+ ", "", block.split("t = ")[0])
            out.append(" ".join(block.split()))
        return "; ".join(reversed(out[-3:]))

    def close(self):
        self._cap.close()


@register
class MoorDynMooring(ScaledMooring):
    """MoorDyn lumped-mass lines from a line file, model-scale motion in, force out."""

    type_name = "moordyn_mooring"
    variables = scaled_mooring_variables("dynamic, MoorDyn")

    def _open(self):
        import moordyn  # noqa: F401  (a clear ImportError now, not mid-run)

        self.free()      # parameters checked again (an FMU's exit_initialization_mode)
        self._console = QuietConsole()
        self._dir = tempfile.mkdtemp(prefix="cosim-moordyn-")
        self._input = str(Path(self._dir) / "lines.txt")
        shutil.copyfile(self.file, self._input)
        self._create()  # parse now, so a bad file fails at build time

    def _create(self):
        import moordyn

        self._close()
        try:
            with self._console:
                self._md = moordyn.Create(self._input)
        except RuntimeError:
            raise ValueError(f"file: {self.file}: MoorDyn: {self._said()}") from None
        with self._console:
            ndof = moordyn.NCoupledDOF(self._md)
        if ndof != 3 * len(self._lines.fairleads):
            raise ValueError(f"file: {self.file}: MoorDyn couples {ndof} degrees of "
                             f"freedom, expected 3 per coupled point "
                             f"({len(self._lines.fairleads)}); coupled bodies and rods "
                             "are not supported")
        self._fresh = True

    def _said(self) -> str:
        return self._console.errors(((self._input, self.file), (self._dir, "."))) or \
            "no message"

    def _start(self, pose):
        import moordyn

        if not self._fresh:
            self._create()
        self._fresh = False
        x = list(pose)
        try:
            with self._console:
                rc = moordyn.Init(self._md, x, [0.0] * len(x))
                forces = [moordyn.GetPointForce(moordyn.GetPoint(self._md, i))
                          for i in self._lines.fairlead_ids] if rc == 0 else None
        except RuntimeError:
            rc = -1
        if rc != 0:
            raise ComponentError(f"MoorDyn could not find the initial equilibrium: "
                                 f"{self._said()}", self.name, 0.0)
        return [c for f in forces for c in f]

    def _advance(self, start, vel, t_full, dt_full):
        import moordyn

        try:
            with self._console:
                forces = moordyn.Step(self._md, start, vel, t_full, dt_full)
        except RuntimeError as e:
            raise ComponentError(f"MoorDyn failed at full-scale t = {t_full:.3f} s: "
                                 f"{self._said() or e}", self.name, self.time) from None
        return forces

    def _break(self, i):
        import moordyn

        with self._console:
            moordyn.BreakLine(self._md, moordyn.GetPoint(self._md, self._lines.fairlead_ids[i]),
                              moordyn.GetLine(self._md, self._lines.fairlead_lines[i]))

    def get_state(self):
        raise ComponentError("moordyn_mooring cannot save its state", self.name)

    def _close(self):
        md, self._md = getattr(self, "_md", None), None
        if md is not None:
            import moordyn

            with self._console:
                moordyn.Close(md)

    def terminate(self):
        self._close()

    def free(self):
        if getattr(self, "_console", None) is not None:
            self._close()
            self._console.close()
            self._console = None
        if getattr(self, "_dir", None):
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None
