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
    from fmi_test_fmus import build_test_fmu
    out = tmp_path_factory.mktemp("ticker")
    return {v: build_test_fmu("ticker", v, out) for v in (2, 3)}


@pytest.fixture(scope="session")
def stopper(tmp_path_factory):
    """The hand-written edge-case test FMU (terminate request, aliases, Int8, structural
    parameter): {2: path, 3: path}."""
    from fmi_test_fmus import build_test_fmu
    out = tmp_path_factory.mktemp("stopper")
    return {v: build_test_fmu("stopper", v, out) for v in (2, 3)}
