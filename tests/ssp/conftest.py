import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from ssp_testdata import CASE1, DATA, with_lag  # noqa: E402


@pytest.fixture
def system(tmp_path):
    """The hand-written test system (two lags) in a folder of its own, with lag.fmu."""
    return with_lag(DATA, tmp_path) / "SystemStructure.ssd"


@pytest.fixture(scope="session")
def case1_export(tmp_path_factory):
    """The main job, scenarios/case1_lookup.yaml (seven native components), exported by
    the CLI: (archive, companion scenario, the notes printed)."""
    import contextlib
    import io
    from cosim.cli import main
    d = tmp_path_factory.mktemp("case1_ssp")
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["export", "ssp", str(CASE1), "-o", str(d / "case1.ssp"),
                   "--scenario", str(d / "case1_back.yaml")])
    assert rc == 0, err.getvalue()
    return d / "case1.ssp", d / "case1_back.yaml", err.getvalue()
