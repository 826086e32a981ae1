"""Fixtures for the FMI tests: every FMU is built here, once per session, from source."""
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """The shipped C FMUs (FMI 2 and 3), built by the same function as tools/build_fmus.py."""
    from cosim.fmi.build import build_all
    out = tmp_path_factory.mktemp("fmus")
    build_all(out, fmi3=True, regenerate=False)
    return out


@pytest.fixture(scope="session")
def ticker(tmp_path_factory):
    """The hand-written third-party test FMU: {2: path, 3: path}."""
    from cosim.fmi.build import COMMON, package_fmu
    out = tmp_path_factory.mktemp("ticker")
    src = HERE / "fmus_src" / "ticker"
    return {v: package_fmu((src / f"modelDescription{v}.xml").read_text(), [src / f"fmi{v}.c"],
                           [src, COMMON], out / f"ticker{v}.fmu")
            for v in (2, 3)}
