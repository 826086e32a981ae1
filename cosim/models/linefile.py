"""MoorDyn v2 line files: the checks MoorDyn itself does not make, and the fairleads.

MoorDyn reads numbers with ``atof`` (a typo such as ``8l.8`` silently becomes 8 or 0) and
accepts files without lines; :func:`read` catches those first, with the file and line.
Sections are found by their dashed header lines (``---- LINE TYPES ----``); each table
has two header rows (names, units); ``#``, ``!`` and ``%`` start comments.  Both mooring
components (``moordyn_mooring``, ``catenary_mooring``) read the same files through it.

Coupled points (attachment ``Coupled`` or ``Vessel``) are the fairleads cosim moves; their
file coordinates (MoorDyn axes: z up from the still water level, metres, full scale) are
the pose of the vessel at rest.  Each must carry exactly one line, so a fairlead's force
is that line's tension.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

_HEADER = re.compile(r"^\s*-{3,}\s*(.*?)\s*-*\s*$")
_COMMENT = re.compile(r"[#!%].*$")
_COUPLED = ("coupled", "vessel", "cpld")

# section -> (number of columns, columns that must be numbers), MoorDyn v2 order
_TABLES = {
    "LINE TYPES": (10, range(1, 10)),
    "LINE DICTIONARY": (10, range(1, 10)),
    "POINTS": (9, range(2, 9)),
    "CONNECTION PROPERTIES": (9, range(2, 9)),
    "LINES": (7, (0, 4, 5)),
    "LINE PROPERTIES": (7, (0, 4, 5)),
}
MAX_FAIRLEADS = 8


@dataclass
class LineFile:
    """What cosim needs from a MoorDyn file: its coupled points and their lines."""

    path: str
    fairleads: list[tuple[float, float, float]] = field(default_factory=list)
    fairlead_ids: list[int] = field(default_factory=list)
    fairlead_lines: list[int] = field(default_factory=list)
    n_lines: int = 0
    text: str = ""


def header(line: str) -> str | None:
    """The section name of a dashed header line (upper case), else None."""
    m = _HEADER.match(line)
    return m.group(1).upper() if m and re.search(r"[A-Za-z]", m.group(1)) else None


def _number(tok: str) -> bool:
    try:
        for part in tok.split("|"):
            float(part)
        return True
    except ValueError:
        return False


def read(path, key: str = "file") -> LineFile:
    """Check a MoorDyn v2 line file and return its fairleads.

    ``ValueError`` naming ``key``, the file and the line for: a missing or binary file,
    a table row with too few columns or a non-number where a number belongs, no line,
    no coupled point, a coupled point without exactly one line, more than
    ``MAX_FAIRLEADS`` coupled points."""
    path = str(path)
    where = f"{key}: {path}"
    try:
        raw = Path(path).read_bytes()
    except OSError as e:
        raise ValueError(f"{where}: cannot read the line file ({e.strerror})") from None
    if b"\0" in raw:
        raise ValueError(f"{where}: not a text file")
    text = raw.decode("utf-8", errors="replace")
    section, header_rows = None, 0
    names: list[str] = []
    points: dict[int, tuple[str, tuple[float, float, float], int]] = {}
    lines_at: dict[int, list[int]] = {}
    n_lines = 0
    for no, line in enumerate(text.splitlines(), 1):
        name = header(line)
        if name:
            section = name
            header_rows, names = 0, []
            continue
        if section not in _TABLES:
            continue
        body = _COMMENT.sub("", line).split()
        if not body:
            continue
        if header_rows < 2:
            header_rows += 1
            if header_rows == 1:
                names = body
            continue
        ncol, numeric = _TABLES[section]
        if len(body) < ncol:
            raise ValueError(f"{where}:{no}: {section} row has {len(body)} column(s), "
                             f"MoorDyn v2 needs {ncol}")
        for c in numeric:
            if not _number(body[c]):
                col = names[c] if c < len(names) else f"column {c + 1}"
                raise ValueError(f"{where}:{no}: {section} column '{col}' must be a "
                                 f"number, got '{body[c]}'")
        if section in ("POINTS", "CONNECTION PROPERTIES"):
            points[int(float(body[0]))] = (body[1].lower(),
                                           tuple(float(v) for v in body[2:5]), no)
        elif section in ("LINES", "LINE PROPERTIES"):
            n_lines += 1
            for end in body[2:4]:
                if _number(end):
                    lines_at.setdefault(int(float(end)), []).append(int(float(body[0])))
    if n_lines == 0:
        raise ValueError(f"{where}: no mooring line (a '--- LINES ---' table with at "
                         "least one row is needed)")
    out = LineFile(path=path, n_lines=n_lines, text=text)
    for pid in sorted(points):
        kind, pos, no = points[pid]
        if kind.startswith(_COUPLED):
            attached = lines_at.get(pid, [])
            if len(attached) != 1:
                raise ValueError(f"{where}:{no}: coupled point {pid} carries "
                                 f"{len(attached)} lines; cosim needs exactly one "
                                 "per fairlead")
            out.fairleads.append(pos)
            out.fairlead_ids.append(pid)
            out.fairlead_lines.append(attached[0])
    if not out.fairleads:
        raise ValueError(f"{where}: no coupled point (attachment 'Coupled' or 'Vessel'): "
                         "nothing for the vessel to move")
    if len(out.fairleads) > MAX_FAIRLEADS:
        raise ValueError(f"{where}: {len(out.fairleads)} coupled points, at most "
                         f"{MAX_FAIRLEADS} are supported")
    return out
