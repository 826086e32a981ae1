"""Reading measured data files for the estimators.

A data file is CSV (header line with column names) or parquet (as written by
:class:`cosim.observers.Recorder`). :func:`read_columns` returns the selected
columns as float arrays and raises :class:`~cosim.errors.UserError` naming the
file (and line) for a missing file, missing columns (listing those present),
non-numeric or NaN values, too few samples and, if a time column is asked
for, non-increasing or non-uniform sampling.  CSV files are read by
:func:`read_csv_text` (comments after ``#``, blank lines skipped, the reported
line numbers are the file's own; a row with a different number of fields than
the header, duplicate column names and binary content are errors).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from cosim.errors import UserError


@dataclass
class Data:
    """Selected columns of a data file (float arrays, same length)."""

    path: str
    columns: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0


MAX_VALUE = 1e100   # |value| in a data file: beyond it least-squares sums overflow float64


def check_output_path(path: str, option: str) -> None:
    """UserError (naming ``option``) unless ``path`` can be written: its directory
    exists and it is not itself a directory.  Checked before any long computation."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise UserError(f"directory {d} does not exist", f"{option} {path}")
    if os.path.isdir(path):
        raise UserError("is a directory, expected a file name", f"{option} {path}")


def _check_text_file(path: str) -> None:
    """Missing file, directory, binary content: a UserError naming ``path``."""
    _check_exists(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(8192)
    except OSError as exc:
        raise UserError(f"cannot read data file: {exc.strerror or exc}", path) from None
    if b"\0" in head:
        raise UserError("not a text file (binary content); expected CSV text with a header "
                        "line of column names, or a .parquet file", path)


def read_csv_text(path: str) -> tuple[list[str], list[list[str]], list[int]]:
    """(header, rows, line numbers) of a comma-separated text file.

    Everything after a ``#`` is a comment; blank (or comment-only) lines are skipped.
    The first remaining line is the header (column names).  Cells are stripped
    strings; every row must have as many fields as the header.  ``line numbers``
    are the 1-based file lines of the rows.  Errors (missing file, binary or
    non-UTF-8 content, no header, duplicate column names, a row with the wrong
    number of fields) are UserErrors located at ``path`` or ``path:line``.
    """
    import csv

    _check_text_file(path)
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            text = fh.read()
    except UnicodeDecodeError as exc:
        with open(path, "rb") as fh:
            line = fh.read()[:exc.start].count(b"\n") + 1
        raise UserError("not UTF-8 text (a binary or differently encoded file?); "
                        "expected CSV text", f"{path}:{line}") from None
    except OSError as exc:
        raise UserError(f"cannot read data file: {exc.strerror or exc}", path) from None
    header: list[str] | None = None
    rows: list[list[str]] = []
    lines: list[int] = []
    for k, raw in enumerate(text.splitlines(), start=1):
        body = raw.split("#", 1)[0]
        if not body.strip():
            continue
        if '"' in body:
            try:
                cells = [c.strip() for c in next(csv.reader([body], skipinitialspace=True))]
            except (csv.Error, StopIteration) as exc:
                raise UserError(f"cannot parse CSV line: {exc}", f"{path}:{k}") from None
        else:
            cells = [c.strip() for c in body.split(",")]
        if header is None:
            header, hline = cells, k
            dup = sorted({c for c in cells if cells.count(c) > 1})
            if dup:
                raise UserError("duplicate column name(s) "
                                + ", ".join(f"'{c}'" for c in dup), f"{path}:{k}")
            continue
        if len(cells) != len(header):
            raise UserError(f"{len(cells)} field(s), the header (line {hline}) has "
                            f"{len(header)}: {', '.join(header)}", f"{path}:{k}")
        rows.append(cells)
        lines.append(k)
    if header is None:
        raise UserError("cannot read data file: empty (no header line with column names)",
                        path)
    return header, rows, lines


def _sep_hint(present: list[str]) -> str:
    if len(present) == 1:
        for sep, name in ((";", "';'"), ("\t", "tabs"), (" ", "spaces")):
            if sep in present[0].strip():
                return f" (the columns seem to be separated by {name}; expected commas)"
    return ""


def read_columns(path: str, columns: list[str], *, min_samples: int = 2,
                 time: str | None = None, uniform_tol: float = 0.01,
                 purpose: str = "") -> Data:
    """Read ``columns`` of ``path`` as float arrays.

    ``min_samples``: fewer rows is an error. ``time``: name of a time column (s)
    that must be strictly increasing and uniformly sampled within
    ``uniform_tol`` (relative). ``purpose`` is added to messages (e.g.
    ``'identify p1z'``).
    """
    for_ = f" for {purpose}" if purpose else ""
    wanted = list(dict.fromkeys(([time] if time else []) + list(columns)))
    if path.endswith(".parquet"):
        frame = _load_parquet(path)
        present = [str(c) for c in frame.columns]
        n = len(frame)
        where_of = (lambda k: f"{path}: row {k}")
    else:
        present, rows, lines = read_csv_text(path)
        n = len(rows)
        where_of = (lambda k: f"{path}:{lines[k]}")
    missing = [c for c in wanted if c not in present]
    if missing:
        names = ", ".join(f"'{c}'" for c in missing)
        raise UserError(f"missing column{'s' if len(missing) > 1 else ''} {names}{for_}; "
                        f"the file has: {', '.join(present) or '(no columns)'}"
                        f"{_sep_hint(present)} (choose columns with the --*-col options)", path)
    out: dict[str, np.ndarray] = {}
    for c in wanted:
        if path.endswith(".parquet"):
            values = np.asarray(_to_float(frame[c], c, where_of), dtype=float)
        else:
            j = present.index(c)
            try:
                values = np.array([row[j] for row in rows], dtype=float)
            except ValueError:  # find and name the bad cell
                values = None
        if values is None:
            values = np.empty(n)
            for k, row in enumerate(rows):
                try:
                    values[k] = float(row[j]) if row[j] else np.nan
                except ValueError:
                    raise UserError(f"column '{c}' has a non-numeric value {row[j]!r}{for_}",
                                    where_of(k)) from None
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise UserError(f"column '{c}' has a missing/NaN/inf value "
                            f"({bad.size} in all){for_}", where_of(int(bad[0])))
        huge = np.flatnonzero(np.abs(values) > MAX_VALUE)
        if huge.size:
            raise UserError(f"column '{c}' has a value {values[huge[0]]:.3g} beyond "
                            f"+-{MAX_VALUE:g} ({huge.size} in all){for_}: sums of squares "
                            "of such values overflow a fit; rescale the data",
                            where_of(int(huge[0])))
        out[c] = values
    if n < min_samples:
        raise UserError(f"{n} sample{'s' if n != 1 else ''}, need at least "
                        f"{min_samples}{for_}", path)
    if time:
        t = out[time]
        dt = np.diff(t)
        if np.any(dt <= 0):
            k = int(np.flatnonzero(dt <= 0)[0]) + 1
            loc = where_of(k)
            raise UserError(f"time column '{time}' must be strictly increasing "
                            f"(t = {t[k]:.9g} s after {t[k - 1]:.9g} s)", loc)
        h = float(np.median(dt))
        dev = np.abs(dt - h) > uniform_tol * h
        if np.any(dev):
            k = int(np.flatnonzero(dev)[0]) + 1
            loc = where_of(k)
            raise UserError(f"time column '{time}' is not uniformly sampled (step "
                            f"{dt[k - 1]:.6g} s, median {h:.6g} s){for_}; resample first", loc)
    return Data(path=path, columns=out)


def _load_parquet(path: str):
    import pandas as pd

    _check_exists(path)
    try:
        return pd.read_parquet(path)
    except Exception as exc:  # arrow errors
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UserError(f"cannot read data file: {msg}", path) from None


def read_mapping_file(path: str, what: str = "parameters") -> dict:
    """A JSON or YAML file holding a mapping of ``what``; keys at top level or under ``parameters``.

    ``.json`` files are parsed as JSON (errors with the JSON line), anything else as
    YAML (errors with the YAML line); every failure is a :class:`UserError` naming the file.
    """
    expected = f"a JSON/YAML file of {what}"
    if not os.path.exists(path):
        raise UserError(f"file not found, expected {expected}", path)
    if os.path.isdir(path):
        raise UserError(f"is a directory, expected {expected}", path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except UnicodeDecodeError:
        raise UserError(f"not UTF-8 text; expected {expected}", path) from None
    except OSError as exc:
        raise UserError(f"cannot read {what}: {exc.strerror or exc}", path) from None
    if path.endswith(".json"):
        import json
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise UserError(f"invalid JSON: {exc.msg}", f"{path}:{exc.lineno}") from None
    else:
        import yaml
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f"{path}:{mark.line + 1}" if mark is not None else path
            msg = getattr(exc, "problem", None) or str(exc).strip().splitlines()[0]
            raise UserError(f"cannot read {what}: {msg}", where) from None
    if not isinstance(data, dict):
        raise UserError(f"expected a mapping of {what}", path)
    return data["parameters"] if isinstance(data.get("parameters"), dict) else data


def _check_exists(path: str) -> None:
    if not os.path.exists(path):
        raise UserError("data file not found", path)
    if os.path.isdir(path):
        raise UserError("is a directory, expected a CSV or parquet data file", path)


def _to_float(col, name: str, where_of):
    import pandas as pd

    if pd.api.types.is_numeric_dtype(col) or pd.api.types.is_bool_dtype(col):
        return col.to_numpy(dtype=float, na_value=np.nan)
    conv = pd.to_numeric(col, errors="coerce")
    bad = conv.isna() & col.notna()
    if bad.any():
        k = int(np.flatnonzero(bad.to_numpy())[0])
        raise UserError(f"column '{name}' has a non-numeric value {col.iloc[k]!r}",
                        where_of(k))
    return conv.to_numpy(dtype=float, na_value=np.nan)


def sample_step(t: np.ndarray) -> float:
    """Sampling step (s) of a uniformly sampled time vector."""
    return float(np.median(np.diff(t)))


def fit_percent(y: np.ndarray, y_model: np.ndarray) -> float:
    """Normalized fit (%): 100 (1 - ||y - y_model|| / ||y - mean(y)||)."""
    y = np.asarray(y, float)
    den = np.linalg.norm(y - y.mean())
    if den == 0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - np.asarray(y_model, float)) / den))


def jsonable(obj):
    """``obj`` with numpy scalars/arrays as Python numbers/lists and inf/nan as None."""
    import math
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj
