"""A finished run for the page: its recording, plot panels, faults and summary.

``RUN_DIR`` is a results directory of ``cosim run``: the recording (Parquet, CSV or
the flushed chunks of a run that stopped), ``metadata.json`` (holds the scenario
text, whose ``plot:`` panels are the default layout), ``summary.json`` and
``faults.jsonl`` (each optional except the recording).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UserError
from ..observers import read_recording


@dataclass
class FinishedRun:
    frame: object                       # DataFrame: time (s) and component.variable
    plot: object = None                 # the scenario's PlotSpec, or None
    name: str = ""
    faults: list[dict] = field(default_factory=list)
    summary: dict = field(default_factory=dict)


def _json(path: Path, default):
    if not path.exists():
        return default
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise UserError(f"not readable as JSON: {e}", str(path)) from None


def load_run(run_dir: str | Path) -> FinishedRun:
    """Read a results directory (a located UserError if it holds no recording)."""
    d = Path(run_dir)
    if not d.is_dir():
        raise UserError("not a results directory", str(d))
    frame = read_recording(d)
    meta = _json(d / "metadata.json", {})
    summary = _json(d / "summary.json", {})
    faults = []
    fpath = d / "faults.jsonl"
    if fpath.exists():
        for i, line in enumerate(fpath.read_text().splitlines(), 1):
            if line.strip():
                try:
                    faults.append(json.loads(line))
                except ValueError:
                    raise UserError("not a JSON line", f"{fpath}:{i}") from None
    plot, name = None, summary.get("scenario") or d.name
    text = meta.get("scenario") if isinstance(meta, dict) else None
    if text:
        from ..scenario.loader import parse
        try:
            sc, _ = parse(text, meta.get("scenario_file") or d / "scenario.yaml")
            plot, name = sc.plot, sc.name or name
        except UserError:
            plot = None                     # e.g. a system file no longer there: no panels
    return FinishedRun(frame, plot, name, faults, summary)
