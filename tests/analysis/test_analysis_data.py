"""Data-file reader: located errors for bad files."""

import numpy as np
import pytest

from cosim.analysis.data import fit_percent, read_columns
from cosim.errors import UserError


def _write(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_reads_columns(tmp_path):
    p = _write(tmp_path, "time,u,y\n0,1,2\n0.1,2,3\n0.2,3,4\n")
    d = read_columns(p, ["u", "y"], time="time")
    assert np.allclose(d["y"], [2, 3, 4]) and len(d) == 3


def test_missing_file(tmp_path):
    with pytest.raises(UserError, match="not found") as ei:
        read_columns(str(tmp_path / "nope.csv"), ["u"])
    assert "nope.csv" in ei.value.where


def test_missing_columns_named_and_present_listed(tmp_path):
    p = _write(tmp_path, "time,volt\n0,1\n1,2\n")
    with pytest.raises(UserError) as ei:
        read_columns(p, ["volt", "force", "speed"])
    msg = str(ei.value)
    assert "'force'" in msg and "'speed'" in msg and "time, volt" in msg and p in msg


def test_nan_gives_line_number(tmp_path):
    p = _write(tmp_path, "u,y\n1,2\n2,\n3,4\n")
    with pytest.raises(UserError, match="column 'y'") as ei:
        read_columns(p, ["u", "y"])
    assert ei.value.where == f"{p}:3"  # header line 1, second data row is line 3


def test_non_numeric_gives_line_number(tmp_path):
    p = _write(tmp_path, "u,y\n1,2\n2,3\n3,abc\n")
    with pytest.raises(UserError, match="non-numeric") as ei:
        read_columns(p, ["u", "y"])
    assert ei.value.where == f"{p}:4"


def test_too_few_samples(tmp_path):
    p = _write(tmp_path, "u,y\n1,2\n2,3\n")
    with pytest.raises(UserError, match="2 samples, need at least 10 for test"):
        read_columns(p, ["u", "y"], min_samples=10, purpose="test")


def test_time_must_increase_and_be_uniform(tmp_path):
    p = _write(tmp_path, "time,u\n0,1\n0.1,2\n0.1,3\n")
    with pytest.raises(UserError, match="strictly increasing") as ei:
        read_columns(p, ["u"], time="time")
    assert ei.value.where == f"{p}:4"
    p = _write(tmp_path, "time,u\n0,1\n0.1,2\n0.2,3\n0.35,3\n", "b.csv")
    with pytest.raises(UserError, match="not uniformly sampled"):
        read_columns(p, ["u"], time="time")


def test_empty_and_garbage_files(tmp_path):
    with pytest.raises(UserError, match="cannot read"):
        read_columns(_write(tmp_path, ""), ["u"])


def test_parquet(tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    p = str(tmp_path / "r.parquet")
    pd.DataFrame({"time": [0.0, 1.0, 2.0], "ctrl.u": [1.0, 2.0, 3.0]}).to_parquet(p)
    assert np.allclose(read_columns(p, ["ctrl.u"], time="time")["ctrl.u"], [1, 2, 3])


def test_fit_percent():
    y = np.sin(np.linspace(0, 10, 100))
    assert fit_percent(y, y) == pytest.approx(100.0)
    assert fit_percent(y, np.full_like(y, y.mean())) == pytest.approx(0.0)
