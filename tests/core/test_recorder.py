"""Recorder: Parquet/CSV round trip, decimation, metadata, crash safety."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import oscillators as osc
from cosim.observers import MemoryRecorder, Recorder, read_recording


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_round_trip_equals_what_was_stepped(tmp_path, fmt):
    ex, mem = osc.build("gauss-seidel", 0.01, stop=2.0)
    rec = Recorder(tmp_path, ["a.x", "b.x", "a.v"], decimation=3, format=fmt, chunk_rows=17)
    ex.add_observer(rec)
    ex.run()
    df = read_recording(tmp_path)
    ref = mem.frame().iloc[::3].reset_index(drop=True)
    assert list(df.columns) == ["time", "a.x", "b.x", "a.v"]
    assert len(df) == len(ref) == 67
    np.testing.assert_array_equal(df["time"].to_numpy(), ref["time"].to_numpy())
    np.testing.assert_array_equal(df[["a.x", "b.x"]].to_numpy(), ref[["a.x", "b.x"]].to_numpy())
    meta = json.loads((tmp_path / "metadata.json").read_text())
    assert meta["status"] == "completed" and meta["units"]["a.x"] == "m"
    assert meta["base_step"] == 0.01 and meta["rows"] == 67
    if fmt == "parquet":
        assert not (tmp_path / "recording.parts").exists()


SLOW = """
import sys, time
sys.path.insert(0, {core!r})
import oscillators as osc
from cosim.observers import Recorder

class Slow(Recorder):
    def observe(self, t_ns):
        super().observe(t_ns)
        if t_ns >= 500_000_000:
            time.sleep(0.002)

ex, _ = osc.build("gauss-seidel", 0.001, stop=1000.0)
ex.add_observer(Slow({out!r}, ["a.x", "b.x"], chunk_rows=100))
ex.run()
"""


def test_killed_run_leaves_readable_chunks(tmp_path):
    out = tmp_path / "out"
    code = SLOW.format(core=str(Path(__file__).parent), out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", code])
    parts = out / "recording.parts"
    deadline = time.time() + 60
    while time.time() < deadline and len(list(parts.glob("part-*.parquet"))) < 8:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    df = read_recording(out)         # the results dir falls back to the flushed parts
    assert len(df) >= 800 and len(df) % 100 == 0
    t = df["time"].to_numpy()
    np.testing.assert_allclose(np.diff(t), 0.001, atol=1e-12)   # no gap, no duplicate
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["status"] == "running"   # says it never finished


def test_memory_recorder_rejects_bad_decimation():
    from cosim.errors import UserError
    with pytest.raises(UserError):
        MemoryRecorder(decimation=0)
