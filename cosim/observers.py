"""Observers: they watch an execution and record it (libcosim: *observers*).

Protocol: ``start(execution)`` after initialization, ``observe(t_ns)`` after
initialization and after every macro step, ``stop(result)`` at the end (also
after a failure). Columns are ``time`` (s) and ``component.variable``.

Bulk path (a fused run, :mod:`cosim.master.fused`, needs it of every observer):
``bulk_signals``, the ``component.variable`` names it reads (known after
``start``), and ``observe_rows(times_ns, values)`` instead of ``observe`` for a
chunk of macro steps: ``times_ns`` the end time of each step (int64 array),
``values[j, m]`` signal m after step j (float64, valid during the call only).

:class:`Recorder` writes Parquet (or CSV) in chunks while the run goes on:
every chunk is a complete part file in ``recording.parts/``, so a run killed
mid-way loses at most the rows since the last chunk; at a clean end the parts
are consolidated into ``recording.parquet``. :func:`read_recording` reads
either form. A ``metadata.json`` beside it holds the scenario text, cosim
version, step sizes, units, start time and wall time.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Sequence

from . import __version__
from .component import Causality, ComponentError, VarType
from .errors import UserError
from .master.compiled import compile_sample

RECORDING = "recording"


class RecordingError(ComponentError):
    """The recording cannot be written (disk full, directory gone): the run stops
    as for a failed component (safe state, exit 3), keeping what is on disk."""


def expand(system, requested: Sequence[str] | None) -> tuple[list[str], list[str]]:
    """(refs to record, String outputs skipped) for ``requested`` names.

    ``None`` means every output of every component, ``"comp.*"`` every output of
    one; both skip String outputs (a recording holds numbers). A String variable
    named explicitly, an unknown component or any other wildcard is a UserError.
    """
    pattern = [f"{n}.*" for n in system.entries] if requested is None else list(requested)
    refs, skipped = [], []
    for r in pattern:
        if r.endswith(".*") and "*" not in r[:-2]:
            for v in system.component(r[:-2]).description.outputs:
                (skipped if v.type == VarType.STRING else refs).append(f"{r[:-2]}.{v.name}")
            continue
        if "*" in r:
            raise UserError(f"'{r}': the only wildcard is 'component.*' (every output of one "
                            "component)")
        if system.variable(r)[1].type == VarType.STRING:
            raise UserError(f"cannot record String variable {r} (a recording holds numbers)")
        refs.append(r)
    return list(dict.fromkeys(refs)), list(dict.fromkeys(skipped))


class Sampler:
    """Resolves "comp.var" names to batched reads grouped per component and type."""

    def __init__(self, variables: Sequence[str] | None = None):
        self.requested = list(variables) if variables else None

    def bind(self, system) -> None:
        refs, self.skipped = expand(system, self.requested)
        groups: dict = {}
        self.names: list[str] = []
        self.units: dict[str, str] = {}
        for r in refs:
            cname, var = system.variable(r)
            # grouped by type: FMI 2 value references are unique only within a type
            groups.setdefault((cname, var.type), []).append((var.vr, r))
            self.names.append(r)
            self.units[r] = var.unit
        self.groups = [(system.component(cname), vtype, tuple(vr for vr, _ in items))
                       for (cname, vtype), items in groups.items()]
        order = [ref for items in groups.values() for _, ref in items]
        self.columns = ["time"] + self.names
        pos = {n: i for i, n in enumerate(order)}
        self.sample = compile_sample(self.groups, [pos[n] for n in self.names])

    def sample(self, t_ns: int) -> list:
        """``[t (s), values...]`` in column order (compiled by :meth:`bind`)."""
        raise RuntimeError("Sampler.sample before bind")


class MemoryRecorder:
    """Keeps every ``decimation``-th sample in memory; :meth:`frame` gives a DataFrame."""

    def __init__(self, variables: Sequence[str] | None = None, decimation: int = 1):
        if decimation < 1:
            raise UserError(f"decimation must be >= 1, got {decimation}")
        self.sampler = Sampler(variables)
        self.decimation = decimation
        self.rows: list[list] = []
        self._count = 0

    def start(self, execution) -> None:
        self.sampler.bind(execution.system)

    def observe(self, t_ns: int) -> None:
        if self._count % self.decimation == 0:
            self.rows.append(self.sampler.sample(t_ns))
        self._count += 1

    @property
    def bulk_signals(self) -> list[str]:
        return self.sampler.names

    def observe_rows(self, times_ns, values) -> None:
        """``observe`` for each row of a chunk (the same rows, as lists of floats)."""
        self.rows.extend(self._kept_block(times_ns, values).tolist())

    def _kept_block(self, times_ns, values):
        """The rows ``[t (s), values...]`` of a chunk that ``decimation`` keeps, as one
        float64 array (the sample count moves on by the chunk's length)."""
        import numpy as np
        keep = slice(-self._count % self.decimation, None, self.decimation)
        self._count += len(times_ns)
        return np.column_stack((times_ns[keep] / 1e9, values[keep]))

    def stop(self, result) -> None:
        pass

    def frame(self):
        """The samples as a DataFrame (no rows, only ``time``, if the run never started)."""
        import pandas as pd
        return pd.DataFrame(self.rows, columns=getattr(self.sampler, "columns", ["time"]))


class Recorder(MemoryRecorder):
    """Writes samples to ``directory`` as Parquet (default) or CSV, in chunks.

    ``chunk_rows`` rows, or ``chunk_seconds`` of wall time, whichever comes
    first, make one chunk.
    """

    def __init__(self, directory: str | os.PathLike, variables: Sequence[str] | None = None,
                 decimation: int = 1, format: str = "parquet", chunk_rows: int = 20000,
                 chunk_seconds: float = 2.0, metadata: dict[str, Any] | None = None):
        super().__init__(variables, decimation)
        if format not in ("parquet", "csv"):
            raise UserError(f"recording format '{format}' unknown, expected parquet or csv")
        self.directory = Path(directory)
        self.format = format
        self.chunk_rows = chunk_rows
        self.chunk_seconds = chunk_seconds
        self.metadata = dict(metadata or {})
        self.parts = 0
        self.rows_written = 0
        self._blocks: list = []     # numpy blocks of rows from observe_rows, before self.rows
        self._block_rows = 0
        self.started = False    # start() ran: columns known, metadata "running"
        self.closed = False     # metadata holds the final status

    @property
    def path(self) -> Path:
        return self.directory / f"{RECORDING}.{self.format}"

    @property
    def parts_dir(self) -> Path:
        return self.directory / f"{RECORDING}.parts"

    def start(self, execution) -> None:
        super().start(execution)
        self.directory.mkdir(parents=True, exist_ok=True)
        for stale in (self.path, self.parts_dir, self.faults_path):
            if stale.is_dir():
                shutil.rmtree(stale)
            elif stale.exists():
                stale.unlink()
        self._wall0 = time.time()
        self._last_flush = time.perf_counter()
        ex = execution
        self.metadata.update({
            "cosim_version": __version__,
            "python": platform.python_version(),
            "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "algorithm": ex.algorithm,
            "base_step": ex.base_ns / 1e9,
            "start": ex.start_ns / 1e9,
            "stop": ex.stop_ns / 1e9,
            "steps": {n: ns / 1e9 for n, ns in ex.step_ns.items()},
            "order": ex.order,
            "decimation": self.decimation,
            "format": self.format,
            "columns": self.sampler.columns,
            "units": {"time": "s", **self.sampler.units},
            "status": "running",
        })
        self.started = True
        try:
            self._write_metadata()
            if self.format == "parquet":   # warm up now: the first write costs ~0.4 s (imports,
                import pyarrow as pa       # lazy init), which would stall a live loop mid-run
                import pyarrow.parquet as pq
                pq.write_table(pa.table({"time": pa.array([0.0])}), pa.BufferOutputStream())
            if self.format == "csv":
                with open(self.path, "w") as f:
                    f.write(",".join(self.sampler.columns) + "\n")
        except OSError as e:
            raise RecordingError(f"cannot write the recording in {self.directory}: "
                                 f"{e.strerror or e}") from e

    def observe(self, t_ns: int) -> None:
        if self._count % self.decimation == 0:
            self.rows.append(self.sampler.sample(t_ns))
            held = len(self.rows) + self._block_rows
            if held >= self.chunk_rows or (
                    not held & 255 and
                    time.perf_counter() - self._last_flush > self.chunk_seconds):
                self.flush()
        self._count += 1

    def observe_rows(self, times_ns, values) -> None:
        """``observe`` for each row of a chunk: the same rows, flushed at the same rows
        (``chunk_rows``), the wall-time flush checked once per chunk. The rows are kept
        as numpy blocks (after the rows held before them), not as lists."""
        import numpy as np
        block = self._kept_block(times_ns, values)
        if self.rows:           # older rows first, in one block (a fused run's are floats)
            self._blocks.append(np.array(self.rows, dtype=np.float64))
            self._block_rows += len(self.rows)
            self.rows = []
        while len(block):
            room = max(1, self.chunk_rows - self._block_rows)
            self._blocks.append(block[:room])
            self._block_rows += len(block[:room])
            block = block[room:]
            if self._block_rows >= self.chunk_rows:
                self.flush()
        if time.perf_counter() - self._last_flush > self.chunk_seconds:
            self.flush()

    def flush(self) -> None:
        """Write the rows held in memory as one chunk (kept in memory if that fails)."""
        self._last_flush = time.perf_counter()
        if not self.rows and not self._blocks:
            return
        try:
            self._write_chunk()
        except OSError as e:
            raise RecordingError(f"cannot write the recording in {self.directory}: "
                                 f"{e.strerror or e}") from e
        self.parts += 1
        self.rows_written += len(self.rows) + self._block_rows
        self.rows, self._blocks, self._block_rows = [], [], 0

    def _write_chunk(self) -> None:
        import numpy as np
        block = None
        if self._blocks:        # the blocks, then the rows held after them
            block = np.concatenate(self._blocks + ([np.array(self.rows, dtype=np.float64)]
                                                   if self.rows else []))
        if self.format == "csv":
            with open(self.path, "a") as f:
                for row in (self.rows if block is None else block.tolist()):
                    f.write(",".join(repr(float(v)) for v in row) + "\n")
                f.flush()
                os.fsync(f.fileno())
        else:
            import pyarrow as pa
            import pyarrow.parquet as pq
            self.parts_dir.mkdir(exist_ok=True)
            columns = (float_columns(self.rows) if block is None else
                       [pa.array(c) for c in np.ascontiguousarray(block.T)])
            table = pa.table(dict(zip(self.sampler.columns, columns)))
            tmp = self.parts_dir / f".part-{self.parts:05d}.tmp"
            pq.write_table(table, tmp)
            os.replace(tmp, self.parts_dir / f"part-{self.parts:05d}.parquet")

    @property
    def faults_path(self) -> Path:
        return self.directory / "faults.jsonl"

    def on_fault(self, fault) -> None:
        """Append a :class:`cosim.safety.Fault` to ``faults.jsonl`` at once (one JSON line),
        and flush the samples held so far, so a fault is on disk with what led to it."""
        with open(self.faults_path, "a") as f:
            f.write(json.dumps(fault.as_dict()) + "\n")
        self.flush()

    def stop(self, result) -> None:
        problem = None
        try:
            self.flush()
            if self.format == "parquet":
                self._consolidate()
        except (OSError, RecordingError) as e:
            problem = str(e)
        self.close(getattr(result, "status", "unknown"), getattr(result, "error", None),
                   t_end=getattr(result, "t_end", None),
                   macro_steps=getattr(result, "steps", None),
                   faults=getattr(result, "faults", []),
                   realtime=getattr(result, "realtime", None),
                   **({"recording_error": problem} if problem else {}))
        if problem:
            raise RecordingError(problem)

    def close(self, status: str, error: str | None = None, **more) -> None:
        """Write the final ``metadata.json`` (also for a run that never started)."""
        wall0 = getattr(self, "_wall0", None)
        self.metadata.update({"status": status, "error": error, **more,
                              "wall_time": None if wall0 is None else time.time() - wall0,
                              "rows": self.rows_written})
        self.closed = True
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            self._write_metadata()
        except OSError as e:
            raise RecordingError(f"cannot write {self.directory / 'metadata.json'}: "
                                 f"{e.strerror or e}") from e

    def _consolidate(self) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq
        parts = sorted(self.parts_dir.glob("part-*.parquet")) if self.parts_dir.exists() else []
        if parts:
            table = pa.concat_tables([pq.read_table(p) for p in parts])
        else:
            table = pa.table({c: pa.array([], type=pa.float64()) for c in self.sampler.columns})
        units = {"time": "s", **self.sampler.units}
        table = table.replace_schema_metadata({b"cosim.units": json.dumps(units).encode()})
        tmp = self.directory / f".{RECORDING}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, self.path)
        shutil.rmtree(self.parts_dir, ignore_errors=True)

    def _write_metadata(self) -> None:
        tmp = self.directory / ".metadata.json.tmp"
        tmp.write_text(json.dumps(self.metadata, indent=2, default=str))
        os.replace(tmp, self.directory / "metadata.json")


def float_columns(rows: list[list]) -> list:
    """The columns of ``rows`` as pyarrow float64 arrays (None -> null, bool/int -> float).

    One numpy conversion of the whole chunk; a chunk holding NaN (which might
    have been None) or something numpy cannot convert goes value by value instead.
    """
    import numpy as np
    import pyarrow as pa
    try:
        block = np.array(rows, dtype=np.float64)
    except (TypeError, ValueError):
        block = None
    if block is None or block.ndim != 2 or np.isnan(block).any():
        return [pa.array(col, type=pa.float64()) for col in zip(*rows)]
    return [pa.array(col) for col in np.ascontiguousarray(block.T)]


def read_recording(path: str | os.PathLike):
    """A recording as a DataFrame: a results directory, a .parquet/.csv file or a parts folder."""
    import pandas as pd
    p = Path(path)
    if p.is_dir() and not p.name.endswith(".parts"):
        for cand in (p / f"{RECORDING}.parquet", p / f"{RECORDING}.csv", p / f"{RECORDING}.parts"):
            if cand.exists():
                return read_recording(cand)
        raise UserError(f"no recording ({RECORDING}.parquet, .csv or .parts) in this "
                        "directory", str(p))
    if p.is_dir():
        parts = sorted(p.glob("part-*.parquet"))
        if not parts:
            raise UserError(f"{p} holds no flushed chunks")
        return pd.concat([pd.read_parquet(x) for x in parts], ignore_index=True)
    if not p.exists():
        raise UserError(f"recording {p} does not exist")
    if p.suffix == ".csv":
        return pd.read_csv(p)
    return pd.read_parquet(p)
