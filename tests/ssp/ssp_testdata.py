"""Paths and helpers of the system-file tests (a uniquely named module: the tests'
conftest.py files clash)."""

import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CASE1 = ROOT / "scenarios" / "case1_lookup.yaml"
HERE = Path(__file__).parent
DATA, NESTED, OSP = HERE / "data", HERE / "nested", HERE / "osp"
LAG = ROOT / "fmus" / "build" / "lag.fmu"


def with_lag(folder: Path, tmp: Path) -> Path:
    """A copy of the test system ``folder`` in ``tmp`` with lag.fmu next to its files."""
    d = tmp / folder.name
    shutil.copytree(folder, d)
    shutil.copy(LAG, d / "lag.fmu")
    return d


def edit(path: Path, *pairs: tuple[str, str]) -> Path:
    """``path`` with each (old, new) replaced once (old must be there)."""
    text = path.read_text()
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    path.write_text(text)
    return path


def line_of(path: Path, text: str) -> int:
    """The 1-based line of the first occurrence of ``text`` in ``path``."""
    return next(i + 1 for i, line in enumerate(path.read_text().splitlines()) if text in line)
