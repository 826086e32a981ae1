"""Every shipped scenario whose components are all compiled records the same, bit for
bit, fused (chunks of macro steps in one C call) and unfused (``--no-fused``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim import registry
from cosim.observers import read_recording
from cosim.scenario import run_scenario

ROOT = Path(__file__).resolve().parents[2]
UNTIL = 4.0      # s of each scenario (the chunk is 4.096 s: the 2nd chunk ends at the stop)


def _all_compiled(path: Path) -> bool:
    sc = yaml.safe_load(path.read_text()) or {}
    if sc.get("real_time") or sc.get("realtime") or not sc.get("components"):
        return False
    types = registry.types()
    for spec in sc["components"].values():
        cls = types.get(spec.get("type"))
        if (cls is None or not hasattr(cls, "compiled_step") or spec.get("step")
                or spec.get("sampled") or spec.get("proxy")):
            return False
    return True


CANDIDATES = [p for p in sorted((ROOT / "scenarios").glob("*.yaml")) if _all_compiled(p)]


def test_the_main_job_is_among_them():
    assert ROOT / "scenarios/case1_lookup.yaml" in CANDIDATES


@pytest.mark.parametrize("path", CANDIDATES, ids=[p.stem for p in CANDIDATES])
def test_fused_recording_equals_the_python_one_bit_for_bit(path, tmp_path):
    runs = {}
    for fused in (True, False):
        out = tmp_path / ("fused" if fused else "python")
        s = run_scenario(path, out, until=UNTIL, plot=False, fused=fused)
        faults = out / "faults.jsonl"
        runs[fused] = (s, read_recording(out), faults.read_text() if faults.exists() else "")
    (sf, df, ff), (su, du, fu) = runs[True], runs[False]
    if path.stem == "case1_lookup":
        assert sf["fused"] is True
    if not sf["fused"]:
        pytest.skip("a component has no compiled step in this configuration")
    assert su["fused"] is False
    assert (sf["status"], sf["steps"], sf["t_end"]) == (su["status"], su["steps"], su["t_end"])
    assert list(df.columns) == list(du.columns) and len(df) == len(du) > 1000
    bits = lambda d: d.to_numpy(dtype=np.float64).view(np.uint64)
    assert (bits(df) == bits(du)).all()        # every value, bit for bit
    assert ff == fu and sf["faults"] == su["faults"]


@pytest.mark.parametrize("flag", [[], ["--no-fused"]])
def test_cosim_run_no_fused_switches_it_off(flag, tmp_path):
    import json

    from cosim.cli import main
    code = main(["run", str(ROOT / "scenarios/case1_lookup.yaml"), "-o", str(tmp_path),
                 "--until", "0.5", "--no-plot", *flag])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert code == 0 and summary["steps"] == 500
    assert summary["fused"] is (not flag)
