"""``moordyn_mooring``: dynamic mooring lines by MoorDyn (lumped mass), Froude-scaled.

The interface, signs and scaling are :mod:`cosim.models.scaled_mooring`'s.  MoorDyn runs
on a copy of the line file in a private temporary directory (it may write log and output
files next to its input).  Its console stays quiet: the copy gets the option
``1 disableOutTime`` (no progress ``t = ...`` per step; added as the OPTIONS section's
last row, line numbers in MoorDyn's messages mapped back to the user's file), after
``Init`` its terminal verbosity is set to none and its errors go to a log file in that
directory; around the calls that print regardless (``Create``, ``Init``, ``BreakLine``,
``Close``) fds 1 and 2 are redirected to a capture file and restored (process-wide;
another thread's prints during such a call land in the capture).  ``Step``, the call
per coupling step, runs without the redirection.  MoorDyn's ``ERR`` lines (capture and
log) are quoted in errors.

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
from . import linefile
from .scaled_mooring import ScaledMooring, scaled_mooring_variables

_LIBC = ctypes.CDLL(None)
_step = None     # moordyn.Step, bound at the first load (the per-step call)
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

    def text(self) -> str:
        """Everything captured so far."""
        self._cap.seek(0)
        text = self._cap.read().decode("utf-8", errors="replace")
        self._cap.seek(0, 2)
        return text

    def close(self):
        self._cap.close()


def moordyn_errors(text: str) -> str:
    """MoorDyn's ERR lines (and the ones after them) in ``text``, last first."""
    out = []
    for block in re.split(r"(?=ERR )", text)[1:]:
        block = re.sub(r"ERR \S+:\d+ ", "", block)
        out.append(" ".join(block.split()))
    return "; ".join(reversed(out[-3:]))


QUIET_OPTION = "1         disableOutTime   (added by cosim: no progress line per step)"


def quiet_copy(text: str) -> tuple[str, int, int]:
    """``text`` of a line file with :data:`QUIET_OPTION` as the last row of its OPTIONS
    section (or a new OPTIONS section before the closing line): (new text, the 1-based
    number of the first inserted line, how many lines were inserted)."""
    lines = text.splitlines()
    names = [(i, linefile.header(line)) for i, line in enumerate(lines)]
    heads = [(i, n) for i, n in names if n]
    opts = [k for k, (_, n) in enumerate(heads) if n == "OPTIONS"]
    if opts:
        k = opts[-1]
        at = heads[k + 1][0] if k + 1 < len(heads) else len(lines)
        add = [QUIET_OPTION]
    else:
        last = heads[-1] if heads else None
        at = last[0] if last and "NEED THIS LINE" in last[1] else len(lines)
        add = ["---------------------- OPTIONS (added by cosim) ----------------------",
               QUIET_OPTION]
    return "\n".join(lines[:at] + add + lines[at:]) + "\n", at + 1, len(add)


@register
class MoorDynMooring(ScaledMooring):
    """MoorDyn lumped-mass lines from a line file, model-scale motion in, force out."""

    type_name = "moordyn_mooring"
    variables = scaled_mooring_variables("dynamic, MoorDyn")

    def _open(self):
        global _step
        import moordyn  # (a clear ImportError now, not mid-run)

        _step = moordyn.Step
        self.free()      # parameters checked again (an FMU's exit_initialization_mode)
        self._console = QuietConsole()
        self._dir = tempfile.mkdtemp(prefix="cosim-moordyn-")
        self._input = str(Path(self._dir) / "lines.txt")
        self._log = str(Path(self._dir) / "moordyn.log")
        text, self._added_at, self._added = quiet_copy(self._lines.text)
        Path(self._input).write_text(text)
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
            moordyn.SetLogFile(self._md, self._log)
            moordyn.SetLogLevel(self._md, moordyn.LEVEL_ERR)
        if ndof != 3 * len(self._lines.fairleads):
            raise ValueError(f"file: {self.file}: MoorDyn couples {ndof} degrees of "
                             f"freedom, expected 3 per coupled point "
                             f"({len(self._lines.fairleads)}); coupled bodies and rods "
                             "are not supported")
        self._fresh = True

    def _said(self) -> str:
        """MoorDyn's last errors, with the user's file name and line numbers."""
        try:
            log = Path(self._log).read_text(errors="replace")
        except OSError:
            log = ""
        text = moordyn_errors(self._console.text() + log)
        text = text.replace(self._input, self.file).replace(self._dir, ".")
        at, n = self._added_at, self._added
        text = re.sub(r"\bline (\d+)", lambda m: f"line {int(m[1]) - n}"
                      if int(m[1]) >= at + n else m[0], text)
        return text or "no message"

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
                moordyn.SetVerbosity(self._md, moordyn.LEVEL_NONE)
        except RuntimeError:
            rc = -1
        if rc != 0:
            raise ComponentError(f"MoorDyn could not find the initial equilibrium: "
                                 f"{self._said()}", self.name, 0.0)
        return [c for f in forces for c in f]

    def _advance(self, start, vel, t_full, dt_full):
        try:
            forces = _step(self._md, start, vel, t_full, dt_full)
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
