"""tools/compare_recordings.py: differences of two recordings matched on time."""

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd

TOOL = Path(__file__).resolve().parents[2] / "tools" / "compare_recordings.py"
spec = importlib.util.spec_from_file_location("compare_recordings", TOOL)
cmp = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cmp)


def test_differences_on_common_rows(tmp_path):
    t = np.arange(5) * 0.1
    a = pd.DataFrame({"time": t, "x": np.sin(t), "y": t})
    b = pd.DataFrame({"time": t[1:], "x": np.sin(t[1:]) + [0.0, 3e-3, 0.0, -4e-3], "y": t[1:]})
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a.to_parquet(tmp_path / "a" / "recording.parquet")
    b.to_csv(tmp_path / "b" / "recording.csv", index=False)
    res = cmp.compare(cmp.read(tmp_path / "a"), cmp.read(tmp_path / "b"))
    assert res["rows_compared"] == 4
    assert res["signals"]["y"]["identical"] and res["signals"]["y"]["max_abs"] == 0.0
    x = res["signals"]["x"]
    assert not x["identical"]
    assert abs(x["max_abs"] - 4e-3) < 1e-15
    assert abs(x["rms"] - np.sqrt((9e-6 + 16e-6) / 4)) < 1e-15
