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
from ..observers import Recorder, RecordingError, expand, read_recording
from .builder import build
from .checks import check_references
from .loader import load


def default_output(path: str | os.PathLike, name: str | None) -> Path:
    return Path("results") / (name or Path(path).stem)


def _writable(out: Path) -> None:
    """Refuse, before anything starts, an output directory that cannot be created or written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".cosim-write-probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise UserError(f"cannot create the output directory {out} or write into it: "
                        f"{e.strerror or e}") from None


def run_scenario(path: str | os.PathLike, out_dir: str | os.PathLike | None = None,
                 until: float | None = None, progress: Callable[[float], None] | None = None,
                 plot: bool = True, observers=(), clock=None,
                 realtime: dict | None = None, run_id: str | None = None,
                 stop: float | None = None, step: float | None = None,
                 fused: bool | None = None) -> dict:
    """Run the scenario at ``path``; returns the summary (also written to summary.json).

    ``stop``, ``step`` (s): a system file's stop time and base step (over its own).
    ``fused``: over the scenario's ``fused:`` (False: step in Python, never fused).

    ``realtime``: options of a ``realtime:`` block that override the scenario's
    (and make the run real-time). ``run_id``: the run's namespace on the bus (default
    random). ``exit_code`` in the summary: 0 completed and
    every expectation passed, 1 an expectation failed, 3 a component (or the
    recording) failed, 4 a remote component or device was lost, 5 a safety stop,
    130 interrupted. Bad input raises :class:`UserError`. The summary and
    ``metadata.json`` are written whatever happens after the build, as far as
    the disk lets them.
    """
    sc, src = load(path, stop=stop, step=step)
    if until is not None and not sc.start < until:
        raise UserError(f"{until} s must be after the scenario's start ({sc.start} s)", "--until")
    out = Path(out_dir) if out_dir else default_output(path, sc.name)
    _writable(out)
    if fused is not None:
        sc.fused = fused
    ex = build(sc, src, run_id=run_id, clock=clock, realtime=realtime)
    try:
        variables, notes = check_references(sc, src, ex.system)
        extra = [lim.signal for lim in sc.safety.limits]
        if ex.clock.real_time:      # lateness, compute time, missed deadlines, lag
            extra += expand(ex.system, ["master.*"])[0]
        variables = list(dict.fromkeys(variables + extra))
        rec = Recorder(out, variables, sc.record.decimation, sc.record.format,
                       sc.record.chunk_rows,
                       metadata={"scenario_file": str(path), "scenario": src.text,
                                 "run_id": getattr(ex, "run_id", None)})
    except BaseException:
        for entry in ex.system.entries.values():   # not started: free what build made
            try:
                entry.component.free()
            except Exception:  # noqa: BLE001 - already failing
                pass
        raise
    ex.add_observer(rec)
    for obs in observers:
        ex.add_observer(obs)
    head = {"scenario": sc.name or Path(path).stem, "file": str(path),
            "run_id": getattr(ex, "run_id", None), "output": str(out)}
    try:
        result = ex.run(until=until, progress=progress)
    except BaseException as e:      # a bug or bad input found late: the execution has
        status = "interrupted" if isinstance(e, KeyboardInterrupt) else "failed"
        if not rec.closed:                                   # stopped; say so on disk
            _close(rec, status, f"{type(e).__name__}: {e}", notes)
        _write_summary(out, {**head, "status": status, "error": f"{type(e).__name__}: {e}",
                             "warnings": notes})
        raise
    if result.status == "completed" and ex.time_ns < ex.stop_ns:
        ex.close(result)                    # stopped early (--until): end it, flush it
    if not rec.closed:                      # e.g. failed before the first sample
        _close(rec, result.status, result.error, result.warnings)
    summary = {**head, **result.as_dict(), "recording": str(rec.path if rec.path.exists()
                                                            else rec.parts_dir),
               "expectations": [], "passed": None}
    summary["warnings"] = notes + summary["warnings"]
    _evaluate(summary, sc, src, out, result, until, plot, rec)
    if summary["exit_code"] == 0 and summary["passed"] is False:
        summary["exit_code"] = 1
    _write_summary(out, summary)
    return summary


def _evaluate(summary, sc, src, out, result, until, plot, rec) -> None:
    """Expectations and figure into ``summary``; a figure that fails is reported, not raised."""
    df = None
    try:
        df = read_recording(out)
    except Exception as e:  # noqa: BLE001 - nothing recorded: the summary says so
        summary["warnings"].append(f"no recording readable: {e}")
    if result.status == "completed" and df is not None and until is None:
        outcomes = []
        for i, e in enumerate(sc.expect):
            name = e.name or f"{e.metric}({e.signal})"
            try:
                o = metrics.check(df, e.metric, e.signal, e.reference, e.window, e.band,
                                  e.max, e.min)
            except UserError as err:    # e.g. a window holding fewer than 2 samples
                outcomes.append({"name": name, "metric": e.metric, "signal": e.signal,
                                 "value": float("nan"), "limit": "", "passed": False,
                                 "error": f"{src.where('expect', i)}: {err}"})
                continue
            outcomes.append({**o.as_dict(), "name": name})
        summary["expectations"] = outcomes
        summary["passed"] = all(o["passed"] for o in outcomes)
    elif sc.expect:
        summary["passed"] = False if result.status != "completed" else None
    if plot and sc.plot and df is not None and len(df) > 1:
        from ..plotting import plot_recording
        fig_path = out / sc.plot.file
        try:
            plot_recording(df, sc.plot, fig_path, title=sc.plot.title or sc.name,
                           units=rec.metadata.get("units", {}), notes=_notes(summary))
            summary["figure"] = str(fig_path)
        except Exception as e:  # noqa: BLE001 - the run is done: report the figure, go on
            summary["figure_error"] = f"{type(e).__name__}: {e}".strip()
            summary["warnings"].append(f"figure {fig_path} not drawn: {summary['figure_error']}")


def _close(rec, status: str, error: str | None, warnings: list) -> None:
    try:
        rec.close(status, error)
    except RecordingError as e:
        warnings.append(str(e))


def _write_summary(out: Path, summary: dict) -> None:
    try:
        tmp = out / ".summary.json.tmp"
        tmp.write_text(json.dumps(summary, indent=2, default=str))
        os.replace(tmp, out / "summary.json")
    except OSError as e:
        summary.setdefault("warnings", []).append(f"summary.json not written: {e}")
def _notes(summary: dict) -> list[str]:
    lines = []
    for o in summary.get("expectations", []):
        mark = "pass" if o["passed"] else "FAIL"
        lines.append(f"{o['name']} = {o['value']:.4g} ({o['limit']}) {mark}")
    return lines


def validate(path: str | os.PathLike) -> dict:
    """Check the scenario at ``path`` as ``run`` would, without running it.

    Loads it, builds it (components are created, then freed) and checks every
    reference (:func:`~cosim.scenario.checks.check_references`). Returns
    ``{"components", "connections", "algorithm", "order", "warnings"}``; bad
    input raises a located :class:`UserError`.
    """
    sc, src = load(path)
    ex = build(sc, src)
    try:
        _, notes = check_references(sc, src, ex.system)
    finally:
        for e in ex.system.entries.values():
            e.component.free()
    return {"components": len(sc.components), "connections": len(sc.connections),
            "algorithm": ex.algorithm, "order": list(ex.order),
            "warnings": list(ex.warnings) + notes}
