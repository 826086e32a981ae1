"""The sweep file: designs (grid, cases, random, Latin hypercube) and located errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.cli import main
from cosim.errors import UserError
from cosim.sweep import load

BASE = Path(__file__).resolve().parents[2] / "scenarios" / "case1_steps.yaml"


def sweep_file(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(f"scenario: {BASE}\n" + text)
    return p


def error(tmp_path, text) -> UserError:
    with pytest.raises(UserError) as e:
        load(sweep_file(tmp_path, text))
    return e.value


def test_grid_is_every_combination_and_values_reach_the_scenario(tmp_path):
    c = load(sweep_file(tmp_path, "set: {stop: 1.5}\ngrid:\n  ctrl.kp: [1, 2, 3]\n"
                                  "  events[0].set: [0.4, 0.6]\n"))
    assert [case.params for case in c.cases][:3] == [
        {"ctrl.kp": 1, "events[0].set": 0.4}, {"ctrl.kp": 1, "events[0].set": 0.6},
        {"ctrl.kp": 2, "events[0].set": 0.4}]
    sc = c.cases[3].scenario
    assert sc["components"]["ctrl"]["parameters"]["kp"] == 2
    assert sc["events"][0]["set"] == 0.6 and sc["stop"] == 1.5
    base = yaml.safe_load(BASE.read_text())
    assert sc["components"]["ctrl"]["parameters"]["ki"] == base["components"]["ctrl"]["parameters"]["ki"]


def test_random_and_latin_hypercube_are_seeded_and_in_range(tmp_path):
    text = ("{d}:\n  samples: 10\n  seed: 3\n  ranges: {{ctrl.kp: [2.0, 12.0], ring.seed: [0, 1000]}}"
            "\n  integer: [ring.seed]\n")
    for design in ("random", "latin_hypercube"):
        a = load(sweep_file(tmp_path, text.format(d=design)))
        b = load(sweep_file(tmp_path, text.format(d=design)))
        kp = np.array([c.params["ctrl.kp"] for c in a.cases])
        assert [c.key for c in a.cases] == [c.key for c in b.cases]     # same seed, same cases
        assert ((2.0 <= kp) & (kp <= 12.0)).all() and len(set(kp)) == 10
        assert all(isinstance(c.params["ring.seed"], int) for c in a.cases)
        if design == "latin_hypercube":     # one sample in each tenth of the range
            assert sorted(((kp - 2.0) // 1.0).astype(int)) == list(range(10))
    other = load(sweep_file(tmp_path, text.format(d="random").replace("seed: 3", "seed: 4")))
    assert [c.params for c in other.cases] != [c.params for c in a.cases]


@pytest.mark.parametrize("text, where, message", [
    ("grid: {ctrl.kp: [1]}\ncases: [{ctrl.kp: 1}]\n", "s.yaml:1", "exactly one of grid"),
    ("grid:\n  ctrl.kp: [1]\n  ctrl.kq: []\n", "s.yaml:2: grid", "'ctrl.kq' has no values"),
    ("grid:\n  ctrl.kp: [1]\n  nosuch.kp: [1]\n", "s.yaml:4: grid.nosuch.kp",
     "no scenario key or component 'nosuch'"),
    ("cases:\n  - ctrl.kp: 1\n  - events[9].set: 1\n", "s.yaml:4: cases[1].events[9].set",
     "the base scenario has no events[9]"),
    ("grid: {stop: [-1.0]}\n", "s.yaml:2: grid", "case 0 (stop=-1.0): stop (-1.0 s) must be after start"),
    ("random: {samples: 4, ranges: {ctrl.kp: [3, 1]}}\n", "s.yaml:2: random",
     "low 3.0 > high 1.0"),
    ("grid: {ctrl.kp: [1]}\nmetrics: [{metric: nosuch, signal: a}]\n", "s.yaml:3: metrics[0].metric",
     "Input should be"),
    ("grid: {ctrl.kp: [1]}\ntimeout: 0\n", "s.yaml:3: timeout", "greater than 0"),
    ("grid: {ctrl.kp: [1]}\nworkers: 2\n", "s.yaml:3: workers", "unknown key 'workers'"),
])
def test_bad_sweep_files_are_located_errors(tmp_path, text, where, message):
    e = error(tmp_path, text)
    assert e.where.endswith(where) and message in e.message, str(e)


def test_a_bad_base_scenario_is_located_in_it(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("stop: 1\nbase_step: 0.01\ncomponents: {}\nnosuch: 1\n")
    p = tmp_path / "s.yaml"
    p.write_text(f"scenario: {bad}\ngrid: {{stop: [1]}}\n")
    with pytest.raises(UserError) as e:
        load(p)
    assert e.value.where.startswith(f"{bad}:4")
    missing = tmp_path / "s2.yaml"
    missing.write_text("scenario: nothere.yaml\ngrid: {stop: [1]}\n")
    with pytest.raises(UserError) as e:
        load(missing)
    assert e.value.where.endswith("s2.yaml:1: scenario") and "does not exist" in e.value.message


def test_the_cli_reports_a_bad_sweep_file_with_exit_2(tmp_path, capsys):
    p = sweep_file(tmp_path, "grid: {ctrl.nokey: [1]}\nnope: 1\n")
    assert main(["sweep", str(p), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "s.yaml:3: nope: unknown key 'nope'" in err
    assert main(["sweep", "report", str(tmp_path / "nothing")]) == 2
    assert "no catalog.parquet" in capsys.readouterr().err


@pytest.mark.parametrize("text, where, message", [
    ("grid: {ctrl.kq: [1, 2]}\n", "s.yaml:2: grid.ctrl.kq",
     "case 0 (ctrl.kq=1): 'force_controller' has no variable 'kq'"),
    ("cases:\n  - ctrl.kp: 1\n  - ring.noise: 0.1\n", "s.yaml:4: cases[1].ring.noise",
     "case 1 (ring.noise=0.1): 'force_ring' has no variable 'noise'"),
    ("grid: {ctrl.kp: [1]}\nmetrics: [{metric: max, signal: ctrl.uu}]\n",
     "s.yaml:3: metrics[0].signal", "has no variable 'uu'"),
])
def test_a_misspelt_parameter_or_signal_is_found_before_any_case_runs(tmp_path, text, where,
                                                                      message):
    from cosim.sweep.cases import check
    with pytest.raises(UserError) as e:
        check(load(sweep_file(tmp_path, text)))
    assert e.value.where.endswith(where) and message in e.value.message, str(e.value)
    check(load(sweep_file(tmp_path, "grid: {ctrl.kp: [1, 2]}\n")))     # a good one passes


@pytest.mark.parametrize("path", sorted((BASE.parent / "sweeps").glob("*.yaml")),
                         ids=lambda p: p.name)
def test_the_shipped_sweep_files_load_and_check(path):
    from cosim.sweep.cases import check
    c = load(path)
    assert len(c.cases) >= 16 and len({x.key for x in c.cases}) == len(c.cases)
    check(c)
