"""Run a scenario file end to end: build, record, run, check expectations, plot, summarize.

Writes into the output directory: the recording (``recording.parquet`` or
``.csv``), ``metadata.json``, ``summary.json`` (status, run statistics, metric
values and expectation outcomes) and, when the scenario has a ``plot:`` block,
the figure.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Callable

from .. import metrics
from ..errors import UserError
from ..observers import Recorder, read_recording
from .builder import build
from .loader import load


def _signals_needed(sc) -> list[str]:
    names = []
    for e in sc.expect:
        names.append(e.signal)
        if isinstance(e.reference, str):
            names.append(e.reference)
    if sc.plot:
        for p in sc.plot.panels:
            names += p.signals + (list(p.error) if p.error else [])
    return names


def _where_signal(sc, src, ref: str) -> str:
    """The scenario place that names signal ``ref`` (record, expect or plot)."""
    if sc.record.variables and ref in sc.record.variables:
        return src.where("record", "variables", sc.record.variables.index(ref))
    for i, e in enumerate(sc.expect):
        if ref == e.signal:
            return src.where("expect", i, "signal")
        if ref == e.reference:
            return src.where("expect", i, "reference")
    if sc.plot:
        for i, p in enumerate(sc.plot.panels):
            if ref in p.signals or (p.error and ref in p.error):
                return src.where("plot", "panels", i)
    return src.where()


def default_output(path: str | os.PathLike, name: str | None) -> Path:
    return Path("results") / (name or Path(path).stem)


def run_scenario(path: str | os.PathLike, out_dir: str | os.PathLike | None = None,
                 until: float | None = None, progress: Callable[[float], None] | None = None,
                 plot: bool = True, observers=(), clock=None,
                 realtime: dict | None = None) -> dict:
    """Run the scenario at ``path``; returns the summary (also written to summary.json).

    ``realtime``: options of a ``realtime:`` block that override the scenario's
    (and make the run real-time)."""
    sc, src = load(path)
    out = Path(out_dir) if out_dir else default_output(path, sc.name)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UserError(f"cannot create the output directory {out}: {e.strerror}") from None
    ex = build(sc, src, clock=clock, realtime=realtime)
    try:
        return _run(ex, sc, src, path, out, until, progress, plot, observers)
    except BaseException:
        for entry in ex.system.entries.values():   # not started: free what build made
            if not hasattr(ex, "_step"):
                try:
                    entry.component.free()
                except Exception:  # noqa: BLE001 - already failing
                    pass
        raise


def _run(ex, sc, src, path, out, until, progress, plot, observers) -> dict:
    variables = sc.record.variables
    if variables is None:
        variables = [f"{name}.*" for name in sc.components]
    extra = [lim.signal for lim in sc.safety.limits]
    if ex.clock.real_time:      # lateness, compute time, missed deadlines, lag
        extra.append("master.*")
    variables = list(dict.fromkeys(variables + _signals_needed(sc) + extra))
    for i, ref in enumerate(variables):  # fail early, located, on a misspelt signal
        if not ref.endswith(".*"):
            try:
                ex.system.variable(ref)
            except UserError as e:
                raise UserError(e.message, _where_signal(sc, src, ref)) from None
    rec = Recorder(out, variables, sc.record.decimation, sc.record.format, sc.record.chunk_rows,
                   metadata={"scenario_file": str(path), "scenario": src.text,
                             "run_id": getattr(ex, "run_id", None)})
    ex.add_observer(rec)
    for obs in observers:
        ex.add_observer(obs)
    result = ex.run(until=until, progress=progress)
    summary = {"scenario": sc.name or Path(path).stem, "file": str(path),
               "run_id": getattr(ex, "run_id", None),
               "output": str(out), **result.as_dict(),
               "recording": str(rec.path if rec.path.exists() else rec.parts_dir),
               "expectations": [], "passed": None}
    df = None
    try:
        df = read_recording(out)
    except Exception as e:  # noqa: BLE001 - nothing recorded: the summary says so
        summary["warnings"].append(f"no recording readable: {e}")
    if result.status == "completed" and df is not None and until is None:
        outcomes = []
        for e in sc.expect:
            o = metrics.check(df, e.metric, e.signal, e.reference, e.window, e.band, e.max, e.min)
            d = o.as_dict()
            d["name"] = e.name or f"{e.metric}({e.signal})"
            outcomes.append(d)
        summary["expectations"] = outcomes
        summary["passed"] = all(o["passed"] for o in outcomes)
    elif sc.expect:
        summary["passed"] = False if result.status != "completed" else None
    if plot and sc.plot and df is not None and len(df) > 1:
        from ..plotting import plot_recording
        fig_path = out / sc.plot.file
        plot_recording(df, sc.plot, fig_path, title=sc.plot.title or sc.name,
                       units=rec.metadata.get("units", {}), notes=_notes(summary))
        summary["figure"] = str(fig_path)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    return summary


def _notes(summary: dict) -> list[str]:
    lines = []
    for o in summary.get("expectations", []):
        mark = "pass" if o["passed"] else "FAIL"
        lines.append(f"{o['name']} = {o['value']:.4g} ({o['limit']}) {mark}")
    return lines
