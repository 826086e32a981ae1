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


def both(path, tmp_path):
    """(summary, recording, faults.jsonl text) of the scenario fused and unfused."""
    runs = {}
    for fused in (True, False):
        out = tmp_path / ("fused" if fused else "python")
        s = run_scenario(path, out, plot=False, fused=fused)
        faults = out / "faults.jsonl"
        runs[fused] = (s, read_recording(out), faults.read_text() if faults.exists() else "")
    return runs[True], runs[False]


def same(fused, python) -> None:
    (sf, df, ff), (su, du, fu) = fused, python
    assert sf["fused"] is True and su["fused"] is False
    assert (sf["status"], sf["steps"], sf["t_end"]) == (su["status"], su["steps"], su["t_end"])
    assert list(df.columns) == list(du.columns) and len(df) == len(du) > 500
    bits = lambda d: d.to_numpy(dtype=np.float64).view(np.uint64)
    assert (bits(df) == bits(du)).all()        # every value, bit for bit
    assert ff == fu and sf["faults"] == su["faults"]
    assert [e["value"] for e in sf["expectations"]] == [e["value"] for e in su["expectations"]]


@pytest.mark.parametrize("path", CANDIDATES, ids=[p.stem for p in CANDIDATES])
def test_fused_recording_equals_the_python_one_bit_for_bit(path, tmp_path):
    (sf, df, ff), (su, du, fu) = both(path, tmp_path)
    if path.stem == "case1_lookup":
        assert sf["fused"] is True
    if not sf["fused"]:
        pytest.skip("a component has no compiled step in this configuration")
    same((sf, df, ff), (su, du, fu))
    assert sf["status"] == "completed" and sf["passed"] is True


@pytest.mark.parametrize("policy", ["abort", "degraded"])
def test_case1_limit_tripping_mid_chunk_fused_as_unfused(policy, tmp_path):
    # the line-tension limit at 7 N (the run peaks at ~7.9 N): it trips mid-chunk; under
    # degraded the run goes on through chunks cut there (the ring's noise drawn ahead)
    text = (ROOT / "scenarios/case1_lookup.yaml").read_text()
    assert "max_line_tension: 12.0" in text and "policy: abort" in text
    path = tmp_path / "case1_tight.yaml"
    path.write_text(text.replace("max_line_tension: 12.0", "max_line_tension: 7.0")
                    .replace("policy: abort", f"policy: {policy}"))
    fused, python = both(path, tmp_path)
    same(fused, python)
    s = fused[0]
    assert len(s["faults"]) == 1 and "max_line_tension" in s["faults"][0]["message"]
    assert (s["faults"][0]["t"] * 1000) % 4096 != 0                     # not at a chunk end
    assert s["status"] == ("safe_stop" if policy == "abort" else "completed")
    assert s["steps"] == (round(s["faults"][0]["t"] * 1000) if policy == "abort" else 20000)


@pytest.mark.parametrize("flag", [[], ["--no-fused"]])
def test_cosim_run_no_fused_switches_it_off(flag, tmp_path):
    import json

    from cosim.cli import main
    code = main(["run", str(ROOT / "scenarios/case1_lookup.yaml"), "-o", str(tmp_path),
                 "--until", "0.5", "--no-plot", *flag])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert code == 0 and summary["steps"] == 500
    assert summary["fused"] is (not flag)
