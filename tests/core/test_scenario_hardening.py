"""Hostile input and honest exit codes, one test per class of problem (issue 10).

Each test failed before its fix: bad YAML, non-finite/absurd times, malformed
``when:`` conditions, non-finite parameters and an empty ``fmu:`` reached an
internal error (exit 70), a hang or a run failing at t = 0; validate passed
files whose run then failed; a figure that could not be drawn lost the
summary; an initialization failure exited 70 with nothing on disk; Ctrl-C
gave exit 3 blaming a component; a failed expectation gave exit 0.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

import hostile_components
from cosim.cli import main
from test_scenario import GOOD, assert_refused_located, write


@pytest.fixture(autouse=True, scope="module")
def _test_types():
    """The test_* component types, registered for this module's tests only."""
    hostile_components.register_all()
    yield
    hostile_components.unregister_all()


def exit_and_error(capsys, argv):
    rc = main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err and "internal error" not in err, err
    return rc, err


# -- 1. bad YAML: encodings, depth, aliases, recursion ---------------------------------
BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [{', '.join(['*' + p] * 10)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))

BAD_YAML = {
    "latin-1": (GOOD.replace("name: demo", "name: d\xe9mo").encode("latin-1"),
                r"s\.yaml:1: not UTF-8 text \(byte 0xe9"),
    "utf-16": (GOOD.encode("utf-16"), r"s\.yaml:1: not UTF-8 text"),
    "nested too deep": (GOOD + "x: " + "[" * 5000 + "]" * 5000 + "\n",
                        r"s\.yaml:23: refused YAML: nested more than 64 levels deep"),
    "deep mappings": (GOOD + "x: " + "{a: " * 3000 + "1" + "}" * 3000 + "\n",
                      r"s\.yaml:23: refused YAML: nested more than 64"),
    "alias bomb": (BOMB, r"s\.yaml:\d+: refused YAML: aliases expand to more than 200000"),
    "recursive alias": (GOOD + "x: &r [1, *r]\n", r"s\.yaml:23: refused YAML: an alias refers "
                                                  r"to a node that contains it"),
    "alias chain too deep": ("".join(f"a{i}: &a{i} [*a{i - 1}]\n" if i else "a0: &a0 [1]\n"
                                     for i in range(200)),
                             r"s\.yaml:\d+: refused YAML: aliases nest more than 64"),
    "control character": (GOOD.replace("name: demo", "name: de\x07mo"),
                          r"s\.yaml:1: malformed YAML"),
    "impossible date": (GOOD.replace("name: demo", "name: 2001-13-01"),
                        r"s\.yaml:1: refused YAML: cannot read value '2001-13-01': month"),
    "explicit tag": (GOOD.replace("{k: 3.0}", "{k: !!float abc}"),
                     r"s\.yaml:10: refused YAML: cannot read value 'abc'"),
}


@pytest.mark.parametrize("case", list(BAD_YAML))
def test_hostile_yaml_is_refused_located(tmp_path, capsys, case):
    assert_refused_located(tmp_path, capsys, *BAD_YAML[case])


def test_aliases_within_bounds_and_merge_keys_still_work(tmp_path, capsys):
    text = GOOD.replace("components:\n", "defaults: &d {amplitude: 2.0, period: 1.0}\n"
                        "components:\n", 1).replace(
        "parameters: {amplitude: 2.0, period: 1.0, sample_time: 0.25}",
        "parameters: {<<: *d, sample_time: 0.25, period: 1.0}")
    text = text.replace("defaults: &d", "x-defaults: &d")
    p = write(tmp_path, text)
    rc, err = exit_and_error(capsys, ["validate", str(p)])
    assert rc == 2 and "unknown key 'x-defaults'" in err     # the schema, not the loader
    p = write(tmp_path, GOOD.replace("  g:\n    type: gain\n", "  g: &g\n    type: gain\n"))
    assert main(["validate", str(p)]) == 0


# -- 1. times and rates checked in the schema ------------------------------------------
TIMES = {
    "base_step nan": ("base_step: 0.01", "base_step: .nan", "base_step", "finite"),
    "base_step 1e-12": ("base_step: 0.01", "base_step: 1.0e-12", "base_step", "at least 1 ns"),
    "stop inf": ("stop: 2.0", "stop: .inf", "stop", "finite"),
    "stop overflows ns": ("stop: 2.0", "stop: 1.0e+300", "stop", "integer nanoseconds"),
    "stop string 1e400": ("stop: 2.0", "stop: 1e400", "stop", "finite"),
    "stop huge int": ("stop: 2.0", "stop: " + "9" * 40, "stop", "integer nanoseconds"),
    "start -inf": ("stop: 2.0", "stop: 2.0\nstart: -.inf", "start", "finite"),
    "component step": ("    type: gain\n", "    type: gain\n    step: .inf\n",
                       "components.g.step", "finite"),
    "event at nan": ("at: 1.0", "at: .nan", r"events\[0\]\.at", "finite"),
    "event duration": ("at: 1.0, target: g.k, set: 1.0", "at: 1.0, target: g.k, ramp: 1.0, "
                       "duration: -.inf", r"events\[0\]\.duration", "finite"),
    "real_time nan": ("base_step: 0.01", "base_step: 0.01\nreal_time: .nan", "real_time",
                      "speed factor > 0"),
    "real_time 0": ("base_step: 0.01", "base_step: 0.01\nreal_time: 0", "real_time",
                    "speed factor > 0"),
    "watchdog inf": ("base_step: 0.01", "base_step: 0.01\nwatchdog: .inf", "watchdog", "finite"),
    "init_iterations": ("base_step: 0.01", "base_step: 0.01\ninit_iterations: 100000000000",
                        "init_iterations", "less than or equal"),
    "window inf": ("window: [0, 0.99]", "window: [0, .inf]", r"expect\[0\]\.window\[1\]",
                   "finite"),
    "bound nan": ("max: 6.001", "max: .nan", r"expect\[0\]\.max", "finite"),
}


@pytest.mark.parametrize("case", list(TIMES))
def test_non_finite_or_absurd_times_refused_by_the_schema(tmp_path, capsys, case):
    old, new, key, what = TIMES[case]
    assert old in GOOD
    p = write(tmp_path, GOOD.replace(old, new, 1))
    rc, err = exit_and_error(capsys, ["validate", str(p)])
    assert rc == 2 and re.search(rf"s\.yaml:\d+: {key}: .*{what}", err), err


# -- 1. when: conditions, fmu: paths, parameters ---------------------------------------
@pytest.mark.parametrize("cond", ["g.y > 1.2.3", "g.y > 1e", "g.y > ..", "", "g.y > 1e999",
                                  "g.y >", "> 1"])
def test_malformed_when_refused_by_validate(tmp_path, capsys, cond):
    p = write(tmp_path, GOOD.replace("at: 1.0", f"when: '{cond}'"))
    rc, err = exit_and_error(capsys, ["validate", str(p)])
    assert rc == 2 and "s.yaml:16: events[0].when: condition" in err, err


def test_when_numbers_in_every_decimal_form_still_parse(tmp_path, capsys):
    for cond in ["g.y > 1", "g.y >= -1.5e-3", "g.y < .5", "g.y != +2.", "g.y==3E+2"]:
        p = write(tmp_path, GOOD.replace("at: 1.0", f"when: '{cond}'"))
        assert main(["validate", str(p)]) == 0, cond


@pytest.mark.parametrize("path", ["''", "'  '"])
def test_empty_fmu_path_refused(tmp_path, capsys, path):
    p = write(tmp_path, GOOD.replace("    type: gain\n    parameters: {k: 3.0}\n",
                                     f"    fmu: {path}\n"))
    rc, err = exit_and_error(capsys, ["validate", str(p)])
    assert rc == 2 and "s.yaml:9: components.g.fmu: give the path of an .fmu file" in err, err


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", "1e999", "[1.0, .nan]"])
def test_non_finite_parameters_refused_by_validate(tmp_path, capsys, value):
    p = write(tmp_path, GOOD.replace("sample_time: 0.25", f"sample_time: {value}"))
    rc, err = exit_and_error(capsys, ["validate", str(p)])
    assert rc == 2 and "s.yaml:7: components.ref.parameters.sample_time: " in err, err
    assert "not a finite number" in err


# -- 1. a component failing during initialization: exit 3, metadata "failed" ----------
def test_component_failing_in_initialization_exits_3_with_metadata(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("record:\n  variables: [g.y]\n", "").replace(
        "  g:\n    type: gain\n", "  bad: {type: test_fails_in_init}\n  g:\n    type: gain\n"))
    out = tmp_path / "o"
    rc, err = exit_and_error(capsys, ["run", str(p), "-o", str(out), "--json"])
    assert rc == 3
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["exit_code"] == 3 and s["passed"] is False
    assert "component 'bad'" in s["error"] and "table lookup" in s["error"]
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["status"] == "failed" and "component 'bad'" in meta["error"]


# -- 2. the summary is always written -------------------------------------------------
def test_figure_that_cannot_be_drawn_is_reported_in_the_summary(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("{title: signal, signals: [ref.y, g.y]}",
                                     "{title: signal, signals: [ref.y, g.y], "
                                     "labels: {g.y: '$\\\\frac{$'}}"))
    out = tmp_path / "o"
    rc = main(["run", str(p), "-o", str(out), "--json"])
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and s["status"] == "completed" and s["passed"] is True
    disk = json.loads((out / "summary.json").read_text())
    assert "figure" not in disk and "ValueError" in disk["figure_error"]
    assert any("not drawn" in w for w in disk["warnings"])
    assert json.loads((out / "metadata.json").read_text())["status"] == "completed"


def test_unknown_figure_extension_refused_by_validate(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("plot:\n", "plot:\n  file: fig.xyz\n"))
    rc, err = exit_and_error(capsys, ["validate", str(p)])
    assert rc == 2 and "s.yaml:21: plot.file: figure file 'fig.xyz'" in err and "png" in err


def test_full_disk_mid_run_stops_cleanly_with_metadata_and_summary(tmp_path, capsys,
                                                                   monkeypatch):
    from cosim.observers import Recorder
    calls = []
    real = Recorder._write_chunk

    def full_after_two(self):
        calls.append(1)
        if len(calls) > 2:
            raise OSError(28, "No space left on device")
        real(self)
    monkeypatch.setattr(Recorder, "_write_chunk", full_after_two)
    p = write(tmp_path, GOOD.replace("record:\n", "record:\n  chunk_rows: 50\n"))
    out = tmp_path / "o"
    rc, err = exit_and_error(capsys, ["run", str(p), "-o", str(out), "--json"])
    assert rc == 3
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "No space left on device" in s["error"]
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["status"] == "failed" and meta["rows"] == 100
    from cosim.observers import read_recording
    assert len(read_recording(out)) == 100      # the two chunks written before


def test_unwritable_summary_is_a_warning_not_an_internal_error(tmp_path, capsys):
    out = tmp_path / "o"
    (out / "summary.json").mkdir(parents=True)      # cannot be replaced by a file
    p = write(tmp_path, GOOD)
    rc = main(["run", str(p), "-o", str(out), "--json"])
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and any("summary.json not written" in w for w in s["warnings"])


def test_until_leaves_no_running_metadata(tmp_path, capsys):
    p = write(tmp_path, GOOD)
    out = tmp_path / "o"
    assert main(["run", str(p), "-o", str(out), "--until", "0.5"]) == 0
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["status"] == "completed" and meta["rows"] == 51 and meta["t_end"] == 0.5
    assert (out / "recording.parquet").exists() and not (out / "recording.parts").exists()


# -- 4. validate sees what run sees -----------------------------------------------------
SEES = {
    "expect window after stop": ("window: [1.0, 2.0]", "window: [1.0, 2.5]",
                                 r"s\.yaml:19: expect\[1\]\.window: expect window \[1\.0, 2\.5\] "
                                 r"s is outside the run"),
    "expect window before start": ("window: [0, 0.99]", "window: [-1, 0.99]",
                                   r"s\.yaml:18: expect\[0\]\.window: .*outside the run"),
    "event before start": ("at: 1.0", "at: -3.0", r"s\.yaml:16: events\[0\]\.at: event time -3\.0 s"),
    "plot window": ("plot:\n", "plot:\n  window: [5, 6]\n", r"s\.yaml:21: plot\.window: plot window \[5\.0, 6\.0\] s is outside"),
    "record unknown component": ("variables: [g.y]", "variables: [g.y, h.y]",
                                 r"s\.yaml:14: record\.variables\[1\]: no component 'h'"),
    "record unknown wildcard": ("variables: [g.y]", "variables: [h.*]",
                                r"s\.yaml:14: record\.variables\[0\]: no component 'h'"),
    "record other wildcard": ("variables: [g.y]", "variables: [g.y, 'g.*y']",
                              r"s\.yaml:14: record\.variables\[1\]: 'g\.\*y': the only wildcard"),
    "record star": ("variables: [g.y]", "variables: ['*']",
                    r"s\.yaml:14: record\.variables\[0\]: '\*': the only wildcard"),
    "record String": ("variables: [g.y]", "variables: [g.y, lab.mode]",
                      r"s\.yaml:14: record\.variables\[1\]: cannot record String variable "
                      r"lab\.mode"),
    "expect String": ("signal: g.y, window: [0, 0.99]", "signal: lab.mode, window: [0, 0.99]",
                      r"s\.yaml:18: expect\[0\]\.signal: lab\.mode is a String variable"),
    "expect signal": ("signal: g.y, window: [0, 0.99]", "signal: g.q, window: [0, 0.99]",
                      r"s\.yaml:18: expect\[0\]\.signal: 'gain' has no variable 'q'"),
    "expect reference": ("reference: ref.y", "reference: ref.q",
                         r"s\.yaml:19: expect\[1\]\.reference: .*no variable 'q'"),
    "plot signal": ("signals: [ref.y, g.y]", "signals: [ref.y, gg.y]",
                    r"s\.yaml:22: plot\.panels\[0\]\.signals\[1\]: no component 'gg'"),
    "plot error": ("{title: signal, signals: [ref.y, g.y]}",
                   "{title: signal, error: [g.y, ref.z]}",
                   r"s\.yaml:22: plot\.panels\[0\]\.error\[1\]: .*no variable 'z'"),
}


@pytest.mark.parametrize("case", list(SEES))
def test_validate_reports_what_run_would_with_file_and_line(tmp_path, capsys, case):
    old, new, pattern = SEES[case]
    assert old in GOOD
    text = GOOD.replace(old, new, 1).replace("components:\n", "components:\n"
                                             "  lab: {type: test_labelled}\n", 1)
    # the lab line moves every line below "components:" (line 4) down by one
    pattern = re.sub(r"s\\\.yaml:(\d+)", lambda m: rf"s\.yaml:{int(m.group(1)) + 1}", pattern)
    assert_refused_located(tmp_path, capsys, text, pattern)


def test_an_event_after_stop_is_a_warning_not_an_error(tmp_path, capsys):
    """A run shortened below its events (a sweep case, a quick check) still runs; it says so."""
    p = write(tmp_path, GOOD.replace("at: 1.0", "at: 3.0", 1))
    rc = main(["run", str(p), "-o", str(tmp_path / "o"), "--json"])
    out = capsys.readouterr().out
    assert rc in (0, 1) and "event time 3.0 s is after stop" in out and "never fires" in out


def test_default_recording_skips_string_outputs_and_says_so(tmp_path, capsys):
    p = write(tmp_path, """\
        stop: 0.5
        base_step: 0.1
        components:
          lab: {type: test_labelled}
          g: {type: gain}
        connections:
          - lab.x -> g.u
        record:
          variables: [lab.*, g.y]
        """)
    for text in (p.read_text(), p.read_text().replace("record:\n  variables: [lab.*, g.y]\n",
                                                      "")):
        p.write_text(text)
        rc = main(["run", str(p), "-o", str(tmp_path / "o"), "--json"])
        s = json.loads(capsys.readouterr().out)
        assert rc == 0 and s["status"] == "completed"
        assert "not recorded (String outputs): lab.mode" in s["warnings"]
        from cosim.observers import read_recording
        df = read_recording(tmp_path / "o")
        assert "lab.mode" not in df.columns and df["lab.x"].iloc[-1] == pytest.approx(0.5)
        assert main(["validate", str(p)]) == 0
        assert "warning: not recorded (String outputs): lab.mode" in capsys.readouterr().out


# -- 5. exit codes -----------------------------------------------------------------------
def test_run_exits_1_when_an_expectation_fails(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("max: 6.001, min: 5.9", "max: 5.0"))
    rc = main(["run", str(p), "-o", str(tmp_path / "o"), "--json"])
    s = json.loads(capsys.readouterr().out)
    assert rc == 1 and s["exit_code"] == 1 and s["status"] == "completed" and not s["passed"]
    assert main(["run", str(p), "-o", str(tmp_path / "o"), "--until", "1"]) == 0  # not judged


def test_keyboard_interrupt_inside_a_component_is_130_with_recording(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("  g:\n    type: gain\n", "  stop_me: {type: test_interrupted_at, "
                                     "parameters: {at: 0.5}}\n  g:\n    type: gain\n"))
    out = tmp_path / "o"
    rc = main(["run", str(p), "-o", str(out), "--json"])
    s = json.loads(capsys.readouterr().out)
    assert rc == 130 and s["status"] == "interrupted" and "stop_me" not in (s["error"] or "")
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["status"] == "interrupted" and meta["rows"] == 51     # t = 0 .. 0.5 s
    assert json.loads((out / "summary.json").read_text())["exit_code"] == 130


LONG = """\
stop: 100000.0
base_step: 0.001
components:
  ref: {type: zoh_sine, parameters: {amplitude: 1.0, period: 1.0, sample_time: 0.01}}
  slow: {type: test_slow}
  g: {type: gain, parameters: {k: 0.5}}
connections:
  - ref.y -> slow.u
  - slow.y -> g.u
record:
  chunk_rows: 20
"""
CLI = ("import sys; sys.path.insert(0, sys.argv[1]); import hostile_components; "
       "hostile_components.register_all(); from cosim.cli import main; sys.exit(main(sys.argv[2:]))")


@pytest.mark.parametrize("group, remote", [(False, False), (True, False), (True, True)],
                         ids=["master", "process group", "process group, remote"])
def test_sigint_gives_130_interrupted_with_the_recording_flushed(tmp_path, group, remote):
    """Remote: g runs in a `cosim serve` child (loopback), which gets the SIGINT too."""
    text = LONG.replace("{k: 0.5}}", "{k: 0.5}, remote: true}") if remote else LONG
    assert text != LONG or not remote
    p = write(tmp_path, text)
    out = tmp_path / "o"
    # the master spends its time inside slow.do_step (a 2 ms sleep): SIGINT lands there
    here = os.path.dirname(__file__)
    proc = subprocess.Popen([sys.executable, "-c", CLI, here, "run", str(p), "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        third = out / "recording.parts" / "part-00002.parquet"
        while not third.exists() and time.monotonic() < deadline:
            time.sleep(0.05)     # well under way: three chunks on disk, pyarrow imported
        assert third.exists(), proc.communicate(timeout=5)
        if group:
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, stderr
    assert "status    interrupted" in stdout and "Traceback" not in stderr
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["status"] == "interrupted" and meta["rows"] >= 60
    from cosim.observers import read_recording
    assert len(read_recording(out)) == meta["rows"]


def test_cosim_test_reports_unreadable_files_as_errors(tmp_path, capsys):
    """Before: `cosim test` read each file with yaml.safe_load itself (exit 70 on latin-1,
    AttributeError on a top-level list)."""
    write(tmp_path, GOOD, "good.yaml")
    write(tmp_path, GOOD.replace("name: demo", "name: d\xe9mo").encode("latin-1"), "latin.yaml")
    write(tmp_path, "- a\n- b\n", "list.yaml")
    rc = main(["test", str(tmp_path), "--json"])
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert "internal error" not in captured.err
    assert rc == 1 and report["failures"] == 2
    errors = sorted(r["error"] for r in report["scenarios"] if "status" not in r)
    assert "latin.yaml:1: not UTF-8 text" in errors[0] and "list.yaml:1: a scenario must be" in errors[1]


@pytest.mark.parametrize("option", ["--until nan", "--until inf", "--until 1e300",
                                    "--real-time nan", "--real-time 0", "--real-time -1",
                                    "--watchdog nan", "--watchdog -0.1",
                                    "--telemetry-decimation 0"])
def test_non_finite_or_absurd_run_options_are_refused(tmp_path, capsys, option):
    """Before: --until nan/inf and --real-time 0 exited 70; --watchdog -1 was accepted."""
    p = write(tmp_path, GOOD)
    with pytest.raises(SystemExit) as e:
        main(["run", str(p), "-o", str(tmp_path / "o"), *option.split()])
    err = capsys.readouterr().err
    assert e.value.code == 2 and f"argument {option.split()[0]}: expected" in err, err


def test_until_before_start_is_refused(tmp_path, capsys):
    p = write(tmp_path, GOOD)
    rc, err = exit_and_error(capsys, ["run", str(p), "-o", str(tmp_path / "o"), "--until", "-1"])
    assert rc == 2 and "error: --until: -1.0 s must be after the scenario's start" in err


@pytest.mark.parametrize("name", ["'../../elsewhere'", "a/b", "'..'", "''"])
def test_scenario_name_must_be_a_plain_folder_name(tmp_path, capsys, name):
    """The name is the default results folder: before, '../../x' wrote outside results/."""
    p = write(tmp_path, GOOD.replace("name: demo", f"name: {name}"))
    rc, err = exit_and_error(capsys, ["validate", str(p)])
    assert rc == 2 and "s.yaml:1: name: give a plain name" in err, err


COUNT = """\
stop: 1.0
base_step: 0.1
components:
  c: {type: test_counter}
  g: {type: gain}
record:
  variables: [c.n, g.k]
events:
  - {when: "c.n >= 3", target: g.k, set: 7.0}
"""


def test_event_conditions_read_integer_variables_and_targets_must_be_real(tmp_path, capsys):
    """A condition read an Integer through get_real (FMI 2 value references are per type:
    another variable); a set on an Integer target wrote a float through set_real."""
    p = write(tmp_path, COUNT)
    assert main(["run", str(p), "-o", str(tmp_path / "o")]) == 0
    from cosim.observers import read_recording
    df = read_recording(tmp_path / "o")
    k = df["g.k"].to_numpy()
    assert list(k) == [1.0] * 4 + [7.0] * 7    # c.n = 3 at 0.3 s: set at the step from 0.3 s
    p = write(tmp_path, COUNT.replace("target: g.k", "target: c.limit"))
    rc, err = exit_and_error(capsys, ["validate", str(p)])
    assert rc == 2 and "s.yaml:9: events[0]: event target c.limit is Integer" in err, err
