"""cosim tune controller with workers: candidates on Dask, the same result as in-process."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pytest.importorskip("cosim.models.controller")

from cosim.analysis import tuning  # noqa: E402
from cosim.cli import main  # noqa: E402
from cosim.sweep.engine import dask_pool  # noqa: E402

SCEN = str(Path(__file__).resolve().parents[1] / "analysis" / "data" / "case1_step.yaml")


def test_nelder_mead_on_dask_workers_gives_the_in_process_result(capsys):
    s = tuning.prepare(SCEN, stop=0.9)
    alone = tuning.tune(s, budget=12)
    batches = []
    with dask_pool(tuning.measure, s, workers=2) as pool:
        def counted(items):
            batches.append(len(items))
            return pool(items)
        par = tuning.tune(s, budget=12, pool=counted)
        # differential evolution: a generation at a time on the workers, within the budget
        batches_nm = list(batches)
        de = tuning.tune(s, budget=20, method="de", pool=counted)
    assert de.runs <= 20 + 2 and de.metrics_after["status"] == "completed"
    assert de.metrics_after["itae"] <= de.metrics_before["itae"]
    assert max(batches[len(batches_nm):]) > 3        # a DE generation in one batch
    batches = batches_nm
    assert par.gains_after == alone.gains_after and par.runs == alone.runs
    assert [(g, c) for g, _, c in par.history] == [(g, c) for g, _, c in alone.history]
    assert batches[0] == 3            # the kp scan (budget // 4 runs) went to the workers at once
    # the CLI flag takes the same path
    assert main(["tune", "controller", SCEN, "--budget", "12", "--stop", "0.9", "--json",
                 "--workers", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["gains_after"] == alone.gains_after
