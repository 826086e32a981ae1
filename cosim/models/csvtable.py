"""Numeric CSV tables for the components' ``file`` parameters (mooring table, wave record).

:func:`read_numeric_columns` reads the named columns with
:func:`cosim.analysis.data.read_csv_text` (``#`` comments and blank lines skipped, every
row as wide as the header) and raises ``ValueError`` whose message names the parameter,
the file and line, and what was expected - the scenario builder turns it into a located
``UserError`` (exit 2), never a traceback.
"""

from __future__ import annotations

import math

from ..errors import UserError


def read_numeric_columns(path, columns, key: str = "file"):
    """(values, lines): the ``columns`` of the CSV ``path`` as lists of finite floats (in
    that order) and the file line of each row (for messages)."""
    from ..analysis.data import read_csv_text

    path = str(path)
    try:
        header, rows, lines = read_csv_text(path)
    except UserError as e:
        raise ValueError(f"{key}: {e}") from None
    missing = [c for c in columns if c not in header]
    if missing:
        raise ValueError(f"{key}: {path}: missing column(s) {', '.join(map(repr, missing))}; "
                         f"expected columns {', '.join(columns)}, the file has: "
                         f"{', '.join(header) or '(none)'}")
    out = []
    for c in columns:
        j = header.index(c)
        vals = []
        for row, line in zip(rows, lines):
            try:
                v = float(row[j])
            except ValueError:
                raise ValueError(f"{key}: {path}:{line}: column '{c}' needs a number, "
                                 f"got {row[j]!r}") from None
            if not math.isfinite(v):
                raise ValueError(f"{key}: {path}:{line}: column '{c}' needs a finite "
                                 f"number, got {row[j]!r}")
            vals.append(v)
        out.append(vals)
    return out, lines
