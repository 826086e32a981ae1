"""Scenario files through the CLI: a good one runs; each bad one gives exit 2 and a located message."""

import json
import subprocess
import sys
import textwrap

import pytest

from cosim.cli import main

GOOD = """\
name: demo
stop: 2.0
base_step: 0.01
components:
  ref:
    type: zoh_sine
    parameters: {amplitude: 2.0, period: 1.0, sample_time: 0.25}
  g:
    type: gain
    parameters: {k: 3.0}
connections:
  - ref.y -> g.u
record:
  variables: [g.y]
events:
  - {at: 1.0, target: g.k, set: 1.0}
expect:
  - {metric: max, signal: g.y, window: [0, 0.99], max: 6.001, min: 5.9}
  - {metric: max_error, signal: g.y, reference: ref.y, window: [1.0, 2.0], max: 1.0e-12}
plot:
  panels:
    - {title: signal, signals: [ref.y, g.y]}
"""


def write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else textwrap.dedent(text).encode())
    return p


def test_good_scenario_runs_tests_and_validates(tmp_path, capsys):
    p = write(tmp_path, GOOD)
    out = tmp_path / "out"
    assert main(["run", str(p), "-o", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["status"] == "completed" and s["steps"] == 200 and s["passed"] is True
    assert (out / "figure.png").stat().st_size > 10_000
    assert json.loads((out / "summary.json").read_text())["expectations"][1]["passed"]
    assert main(["validate", str(p)]) == 0
    assert main(["test", str(tmp_path)]) == 0
    assert "2 passed, 0 failed" in capsys.readouterr().out


def test_failed_expectation_gives_exit_1(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("max: 6.001, min: 5.9", "max: 5.0"))
    assert main(["test", str(p)]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_until_stops_early(tmp_path, capsys):
    p = write(tmp_path, GOOD)
    assert main(["run", str(p), "-o", str(tmp_path / "o"), "--until", "0.5", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["t_end"] == 0.5 and s["steps"] == 50


BAD = {
    "malformed": ("stop: 2.0\ncomponents: [a\n", r"s\.yaml:\d+: malformed YAML"),
    "unknown type": (GOOD.replace("type: gain", "type: gian"),
                     r"s\.yaml:9: components\.g\.type: unknown component type 'gian'; did you mean gain"),
    "unknown variable": (GOOD.replace("ref.y -> g.u", "ref.y -> g.uu"),
                         r"s\.yaml:12: connections\[0\]: 'gain' has no variable 'uu'"),
    "unknown parameter": (GOOD.replace("{k: 3.0}", "{kk: 3.0}"),
                          r"s\.yaml:10: components\.g\.parameters\.kk: .*no variable 'kk'.*did you mean k"),
    "unknown key": (GOOD.replace("base_step: 0.01", "base_step: 0.01\nbasestep: 1"),
                    r"s\.yaml:4: basestep: unknown key 'basestep'"),
    "negative step": (GOOD.replace("base_step: 0.01", "base_step: -0.01"),
                      r"s\.yaml:3: base_step: .*must be > 0"),
    "stop before start": (GOOD.replace("stop: 2.0", "stop: 2.0\nstart: 3.0"),
                          r"s\.yaml:1: .*stop \(2.0 s\) must be after start \(3.0 s\)"),
    "missing stop": (GOOD.replace("stop: 2.0\n", ""), r"required key 'stop' is missing"),
    "bad parameter value": (GOOD.replace("sample_time: 0.25", "sample_time: -1"),
                            r"s\.yaml:7: components\.ref\.parameters\.sample_time: .*must be > 0"),
    "bad metric signal": (GOOD.replace("signal: g.y, window: [0, 0.99]", "signal: g.z, window: [0, 0.99]"),
                          r"'gain' has no variable 'z'"),
    "unknown recorded variable": (GOOD.replace("variables: [g.y]", "variables: [g.y, g.q]"),
                                  r"s\.yaml:14: record\.variables\[1\]: 'gain' has no variable 'q'"),
    "parameter of the wrong type": (GOOD.replace("{k: 3.0}", "{k: abc}"),
                                    r"s\.yaml:10: components\.g\.parameters\.k: expected a Real"),
    "unknown metric": (GOOD.replace("metric: max,", "metric: maximum,"),
                       r"s\.yaml:18: expect\[0\]\.metric: Input should be 'settling_time'"),
    "step not a multiple": (GOOD.replace("    type: gain\n", "    type: gain\n    step: 0.015\n"),
                            r"s\.yaml:10: components\.g\.step: step 0\.015 s is not a multiple"),
    "delay without sampled": (GOOD.replace("    type: gain\n", "    type: gain\n    step: 0.05\n"
                                           "    computation_delay: 0.01\n"),
                              r"s\.yaml:8: components\.g: .*computation_delay needs sampled: true"),
    "negative delay": (GOOD.replace("    type: gain\n", "    type: gain\n    sampled: true\n"
                                    "    computation_delay: -0.01\n"),
                       r"s\.yaml:\d+: components\.g\.computation_delay: .*finite time >= 0 s or 'sample'"),
    "infinite delay": (GOOD.replace("    type: gain\n", "    type: gain\n    sampled: true\n"
                                    "    computation_delay: .inf\n"),
                       r"s\.yaml:\d+: components\.g\.computation_delay: .*finite time >= 0 s or 'sample'"),
    "delay longer than the step": (
        GOOD.replace("    type: gain\n", "    type: gain\n    step: 0.05\n    sampled: true\n"
                     "    computation_delay: 0.06\n"),
        r"s\.yaml:12: components\.g\.computation_delay: computation delay of 'g' .*at most its step"),
    "unknown plot signal": (GOOD.replace("signals: [ref.y, g.y]", "signals: [ref.y, g.yy]"),
                            r"s\.yaml:22: plot\.panels\[0\]\.signals\[1\]: 'gain' has no variable 'yy'"),
    "duplicate key": (GOOD.replace("{k: 3.0}", "{k: 3.0, k: 4.0}"),
                      r"s\.yaml:10: key 'components\.g\.parameters\.k' given twice"),
    "parameter out of range": (GOOD.replace("period: 1.0", "period: -1.0"),
                               r"s\.yaml:7: components\.ref\.parameters\.period: .*must be > 0"),
    "event on connected input": (GOOD.replace("target: g.k", "target: g.u"),
                                 r"s\.yaml:16: events\[0\]: .*connected from ref\.y"),
}


def assert_refused_located(tmp_path, capsys, text, pattern) -> str:
    """validate and run both exit 2 with the same located message matching ``pattern``."""
    import re
    p = write(tmp_path, text)
    errors = []
    for argv in (["validate", str(p)], ["run", str(p), "-o", str(tmp_path / "o")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("error: ") and "Traceback" not in err, err
        assert re.search(pattern, err), err
        errors.append(err)
    assert errors[0] == errors[1]       # validate sees what run sees
    return errors[0]


@pytest.mark.parametrize("case", list(BAD))
def test_bad_scenarios_exit_2_with_location(tmp_path, capsys, case):
    assert_refused_located(tmp_path, capsys, *BAD[case])


UNITS = """\
stop: 1.0
base_step: 0.1
components:
  a: {type: test_units_src}
  b: {type: test_units_dst}
connections:
  - a.x -> b.f
"""

LOOP = """\
stop: 1.0
base_step: 0.1
components:
  g1: {type: gain}
  g2: {type: gain}
connections:
  - g1.y -> g2.u
  - g2.y -> g1.u
"""


def test_unit_mismatch_and_loop(tmp_path, capsys):
    from cosim.component import NativeComponent, Real
    from cosim.registry import register, _types

    if "test_units_src" not in _types:
        @register
        class Src(NativeComponent):
            type_name = "test_units_src"
            variables = [Real("x", "output", 0.0, "m")]

        @register
        class Dst(NativeComponent):
            type_name = "test_units_dst"
            variables = [Real("f", "input", 0.0, "N")]
    p = write(tmp_path, UNITS)
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert "s.yaml:7: connections[0]" in err and "m" in err and "N" in err
    p = write(tmp_path, LOOP)
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert "algebraic loop" in err and "g1.y -> g2.u -> g2.y -> g1.u" in err and "s.yaml:6" in err


def test_unwritable_output_is_a_clear_error(tmp_path, capsys):
    p = write(tmp_path, GOOD)
    (tmp_path / "file").write_text("")
    assert main(["run", str(p), "-o", str(tmp_path / "file" / "out")]) == 2
    assert "cannot create the output directory" in capsys.readouterr().err


def test_cli_subprocess_no_traceback(tmp_path):
    p = write(tmp_path, BAD["unknown type"][0])
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(p)], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "gian" in r.stderr
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(tmp_path / "none.yaml")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "does not exist" in r.stderr


def test_list_shows_types(capsys):
    assert main(["list", "gain"]) == 0
    out = capsys.readouterr().out
    assert "gain" in out and "input" in out and "y" in out


def test_remote_option_errors_point_at_their_key(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("parameters: {k: 3.0}", "parameters: {k: 3.0}\n"
                                     "    remote: {name: ghost, endpoint: 'tcp/127.0.0.1:1', timeout: -1}"))
    assert main(["validate", str(p)]) == 2
    assert "s.yaml:11: components.g.remote.timeout" in capsys.readouterr().err
