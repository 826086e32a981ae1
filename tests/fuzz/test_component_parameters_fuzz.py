"""Hostile parameters of today's components (delay blocks, winch_line,
line_allocation, the MoorDyn and catenary moorings with their ``dofs`` body modes)
and mutated MoorDyn line files, each in a one-component scenario run for a few
steps through ``cosim run`` in process.

The outcome must be honest: exit 0 (it ran), 2 with one ``error: FILE:LINE: ...``
line naming the scenario (or the line file), or 3/5 with the failing component
named (a run-time failure or a safety stop: e.g. a delay longer than the history
kept). Never exit 70 (an internal error), never a hang. Hypothesis, derandomized.
"""

import math
import re
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from cosim import registry
from cosim.cli import main

ROOT = Path(__file__).resolve().parents[2]
LINE = ROOT / "scenarios" / "mooring" / "fpso_line.txt"
SPREAD = ROOT / "scenarios" / "mooring" / "fpso_spread8.txt"
FAST = ["pure_delay", "first_order_lag", "lead_lag", "multisine", "delay_estimator",
        "poly_predictor", "energy_monitor", "winch_line", "line_allocation"]
MOORINGS = ["moordyn_mooring", "catenary_mooring"]
HOSTILE = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1e30, 1e6, 1e5, -1, 0, 0.0, 0.5,
           1e-12, 1e-300, 2, 3, 6, 7, 2**31, 2**63, -(2**63) - 1, 10**30, "abc", "", "1e3",
           None, True, False, [1, 2], [], {"a": 1}, "x" * 500]
FILES = [str(LINE), str(SPREAD), "", "nope.txt", ".", "/dev/null", str(ROOT / "fmus"),
         "x" * 300, str(ROOT / "scenarios" / "case1_moordyn.yaml")]
SETTINGS = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=list(HealthCheck))


def _parameters(type_name: str) -> list[str]:
    md = registry.lookup(type_name).model_description()
    return [v.name for v in md.variables if v.causality.value in ("parameter", "input")]


def run_one(tmp: Path, type_name: str, params: dict, capsys, stop: float = 0.005) -> int:
    scenario = tmp / "one.yaml"
    scenario.write_text(yaml.safe_dump({
        "name": "one", "stop": stop, "base_step": 0.001,
        "components": {"c": {"type": type_name, "parameters": params}}}))
    rc = main(["run", str(scenario), "-o", str(tmp / "out"), "--no-plot"])
    out, err = capsys.readouterr()
    assert rc in (0, 2, 3, 5), f"{type_name} {params!r}: exit {rc}: {err}"
    if rc == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and re.match(rf"error: ({re.escape(str(scenario))}|"
                                            rf"{re.escape(str(tmp))}|{ROOT})\S*:\d+: ",
                                            lines[0]), err
    if rc in (3, 5):
        assert "component 'c'" in out + err, out + err
    return rc


@settings(max_examples=200, **SETTINGS)
@given(data=st.data())
def test_hostile_parameters_of_the_new_components(tmp_path_factory, data, capsys):
    type_name = data.draw(st.sampled_from(FAST), label="type")
    keys = _parameters(type_name)
    params = {k: data.draw(st.sampled_from(HOSTILE), label=k) for k in
              data.draw(st.lists(st.sampled_from(keys), min_size=1, max_size=3, unique=True))}
    run_one(tmp_path_factory.mktemp("p"), type_name, params, capsys)


@settings(max_examples=24, **SETTINGS)
@given(data=st.data())
def test_hostile_parameters_of_the_moorings(tmp_path_factory, data, capsys):
    type_name = data.draw(st.sampled_from(MOORINGS), label="type")
    params = {"file": data.draw(st.sampled_from(FILES[:2]), label="file"),
              "dofs": data.draw(st.sampled_from([1, 3, 6]), label="dofs")}
    for k in data.draw(st.lists(st.sampled_from(_parameters(type_name)), min_size=1,
                                max_size=2, unique=True)):
        params[k] = data.draw(st.sampled_from(FILES if k == "file" else HOSTILE), label=k)
    run_one(tmp_path_factory.mktemp("m"), type_name, params, capsys)


NUMBERS = ["nan", "inf", "-inf", "1e400", "1e300", "-1e300", "0", "-1", "8l.8", "abc", "",
           "1e-300", "2000", "-2000", "1e30"]


@settings(max_examples=24, **SETTINGS)
@given(data=st.data())
def test_mutated_line_files(tmp_path_factory, data, capsys):
    tmp = tmp_path_factory.mktemp("f")
    lines = LINE.read_text().splitlines(keepends=True)
    for _ in range(data.draw(st.integers(1, 2), label="mutations")):
        i = data.draw(st.integers(0, len(lines) - 1), label="line")
        kind = data.draw(st.sampled_from(["number", "number", "delete", "duplicate",
                                          "truncate", "junk"]), label="kind")
        if kind == "number":
            fields = lines[i].split()
            if fields:
                j = data.draw(st.integers(0, len(fields) - 1))
                fields[j] = data.draw(st.sampled_from(NUMBERS))
                lines[i] = " ".join(fields) + "\n"
        elif kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "truncate":
            lines = lines[:i]
        else:
            lines.insert(i, data.draw(st.sampled_from(["\x00\x01\xff\n", "----\n", "---- LINES"
                                                       " ----\n", "\t\t\n", "é∂ø\n"])))
    f = tmp / "line.txt"
    f.write_text("".join(lines), errors="surrogateescape")
    type_name = data.draw(st.sampled_from(MOORINGS), label="type")
    run_one(tmp, type_name, {"file": str(f)}, capsys)


@pytest.mark.parametrize("type_name, params, code, message", [
    ("multisine", {"count": 2**63}, 2, "count <= 10000"),             # was an IndexError (70)
    ("multisine", {"f_max": 1e300}, 2, "f_max \\* period must be at most"),  # int64 wrap
    ("pure_delay", {"delay": 1e30}, 3, "delay = 1e\\+30 s is 1e\\+33 steps"),  # OverflowError
    ("delay_estimator", {"window": 1e30}, 3, "window = 1e\\+30 s is"),
    ("energy_monitor", {"window": 1e30}, 3, "window = 1e\\+30 s is"),
    ("catenary_mooring", {"file": str(LINE), "scale": 1e300}, 2, "scale must be a number in"),
])
def test_the_bugs_found_are_located_errors(tmp_path, capsys, type_name, params, code, message):
    scenario = tmp_path / "one.yaml"
    scenario.write_text(yaml.safe_dump({
        "name": "one", "stop": 0.005, "base_step": 0.001,
        "components": {"c": {"type": type_name, "parameters": params}}}))
    rc = main(["run", str(scenario), "-o", str(tmp_path / "out"), "--no-plot"])
    out, err = capsys.readouterr()
    assert rc == code, out + err
    assert re.search(message, out + err), out + err
