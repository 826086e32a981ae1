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


def test_compiled_sampler_reads_what_the_components_hold():
    """Oracle: the by-name getter of each component, in the requested column order."""
    from cosim.master import Execution
    from cosim.models.rig import rig_system
    from cosim.observers import Sampler
    system = rig_system()
    ex = Execution(system, stop=0.05)
    ex.run(until=0.02)
    wanted = ["vessel.T", "wave.z", "ctrl.*", "winch.l_w", "ring.f_meas"]
    s = Sampler(wanted)
    s.bind(system)
    row = s.sample(20_000_000)
    assert s.columns[:3] == ["time", "vessel.T", "wave.z"] and "ctrl.u" in s.columns
    expect = [0.02] + [system.component(c.split(".")[0]).get(c.split(".", 1)[1])
                       for c in s.columns[1:]]
    assert row == expect and len(set(s.columns)) == len(s.columns)


def test_float_columns_match_value_by_value_conversion():
    import pyarrow as pa
    from cosim.observers import float_columns
    rows = [[0.0, 1, True, -0.0, float("inf")], [1e-3, 2**52 + 1, False, 3.25, -1e300]]
    fast = float_columns(rows)
    slow = [pa.array(c, type=pa.float64()) for c in zip(*rows)]
    assert all(a.equals(b) for a, b in zip(fast, slow))
    assert np.signbit(fast[3].to_numpy()[0])
    with_none = [[0.0, None], [1.0, float("nan")]]    # None is null, NaN stays NaN
    cols = float_columns(with_none)
    assert cols[1].null_count == 1 and np.isnan(cols[1].to_numpy(zero_copy_only=False)[1])
