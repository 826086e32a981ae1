"""Reading measured data files for the estimators.

A data file is CSV (header line with column names) or parquet (as written by
:class:`cosim.observers.Recorder`). :func:`read_columns` returns the selected
columns as float arrays and raises :class:`~cosim.errors.UserError` naming the
file (and line) for a missing file, missing columns (listing those present),
non-numeric or NaN values, too few samples and, if a time column is asked
for, non-increasing or non-uniform sampling.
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


def _load_frame(path: str):
    import pandas as pd

    if not os.path.exists(path):
        raise UserError("data file not found", path)
    if os.path.isdir(path):
        raise UserError("is a directory, expected a CSV or parquet data file", path)
    try:
        if path.endswith(".parquet"):
            return pd.read_parquet(path), 0
        # line numbers: header is line 1, data row k (0-based) is line k + 2
        return pd.read_csv(path, skipinitialspace=True, comment="#"), 2
    except UserError:
        raise
    except Exception as exc:  # pandas' ParserError, EmptyDataError, arrow errors
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UserError(f"cannot read data file: {msg}", path) from None


def read_columns(path: str, columns: list[str], *, min_samples: int = 2,
                 time: str | None = None, uniform_tol: float = 0.01,
                 purpose: str = "") -> Data:
    """Read ``columns`` of ``path`` as float arrays.

    ``min_samples``: fewer rows is an error. ``time``: name of a time column (s)
    that must be strictly increasing and uniformly sampled within
    ``uniform_tol`` (relative). ``purpose`` is added to messages (e.g.
    ``'identify p1z'``).
    """
    frame, line0 = _load_frame(path)
    for_ = f" for {purpose}" if purpose else ""
    present = [str(c) for c in frame.columns]
    wanted = list(dict.fromkeys(([time] if time else []) + list(columns)))
    missing = [c for c in wanted if c not in present]
    if missing:
        names = ", ".join(f"'{c}'" for c in missing)
        raise UserError(f"missing column{'s' if len(missing) > 1 else ''} {names}{for_}; "
                        f"the file has: {', '.join(present) or '(no columns)'} "
                        "(choose columns with the --*-col options)", path)
    out: dict[str, np.ndarray] = {}
    for c in wanted:
        col = frame[c]
        values = np.asarray(_to_float(col, c, path, line0), dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            k = int(bad[0])
            loc = f"{path}:{k + line0}" if line0 else f"{path}: row {k}"
            raise UserError(f"column '{c}' has a missing/NaN/inf value "
                            f"({bad.size} in all){for_}", loc)
        out[c] = values
    n = len(frame)
    if n < min_samples:
        raise UserError(f"{n} sample{'s' if n != 1 else ''}, need at least "
                        f"{min_samples}{for_}", path)
    if time:
        t = out[time]
        dt = np.diff(t)
        if np.any(dt <= 0):
            k = int(np.flatnonzero(dt <= 0)[0]) + 1
            loc = f"{path}:{k + line0}" if line0 else f"{path}: row {k}"
            raise UserError(f"time column '{time}' must be strictly increasing "
                            f"(t = {t[k]:.9g} s after {t[k - 1]:.9g} s)", loc)
        h = float(np.median(dt))
        dev = np.abs(dt - h) > uniform_tol * h
        if np.any(dev):
            k = int(np.flatnonzero(dev)[0]) + 1
            loc = f"{path}:{k + line0}" if line0 else f"{path}: row {k}"
            raise UserError(f"time column '{time}' is not uniformly sampled (step "
                            f"{dt[k - 1]:.6g} s, median {h:.6g} s){for_}; resample first", loc)
    return Data(path=path, columns=out)


def _to_float(col, name: str, path: str, line0: int):
    import pandas as pd

    if pd.api.types.is_numeric_dtype(col) or pd.api.types.is_bool_dtype(col):
        return col.to_numpy(dtype=float, na_value=np.nan)
    conv = pd.to_numeric(col, errors="coerce")
    bad = conv.isna() & col.notna()
    if bad.any():
        k = int(np.flatnonzero(bad.to_numpy())[0])
        loc = f"{path}:{k + line0}" if line0 else f"{path}: row {k}"
        raise UserError(f"column '{name}' has a non-numeric value {col.iloc[k]!r}", loc)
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
