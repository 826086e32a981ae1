"""Bad line files are located errors; MoorDyn failing mid-run is a component failure
that stops the run with the recording kept."""

import re

import pytest

from cosim import registry
from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario import run_scenario

from mooring_helpers import LINE

GOOD = LINE.read_text()
ROW_LINE = "1   fpso      1        2        4000.0    20       -"
ROW_TYPE = "fpso      0.16   81.8     1.0e9"
ROW_FAIR = "2   Coupled     0.0      0.0  -20.0    0     0       0    0"


def _lineno(text, row):
    return text.splitlines().index(next(l for l in text.splitlines() if l.startswith(row))) + 1


BAD = [  # (how the file is broken, what the error must say)
    ("unknown line type", GOOD.replace(ROW_LINE, ROW_LINE.replace("fpso", "wire")),
     rf"bad\.txt: MoorDyn: .*line {_lineno(GOOD, ROW_LINE)}.*Unrecognized line type wire"),
    ("non-number", GOOD.replace(ROW_TYPE, ROW_TYPE.replace("81.8", "8l.8")),
     rf"bad\.txt:{_lineno(GOOD, ROW_TYPE)}: LINE TYPES column 'Mass/m' must be a number, "
     "got '8l.8'"),
    ("short row", GOOD.replace(ROW_FAIR, "2   Coupled     0.0      0.0"),
     rf"bad\.txt:{_lineno(GOOD, ROW_FAIR)}: POINTS row has 4 column\(s\), MoorDyn v2 needs 9"),
    ("no lines", GOOD.replace(ROW_LINE, ""), r"bad\.txt: no mooring line"),
    ("no fairlead", GOOD.replace(ROW_FAIR, ROW_FAIR.replace("Coupled", "Fixed  ")),
     r"bad\.txt: no coupled point"),
    ("garbage", "hello\nworld\n", r"bad\.txt: no mooring line"),
]


@pytest.mark.parametrize("typ", ["moordyn_mooring", "catenary_mooring"])
@pytest.mark.parametrize("what, text, message", BAD, ids=[b[0] for b in BAD])
def test_bad_line_file_is_a_located_error(tmp_path, typ, what, text, message):
    bad = tmp_path / "bad.txt"
    bad.write_text(text)
    if what == "unknown line type" and typ == "catenary_mooring":
        message = r"bad\.txt: MoorPy cannot read it"
    with pytest.raises(ValueError, match=message):
        registry.create(typ, "m", {"file": str(bad)})


@pytest.mark.parametrize("content, message", [(None, "cannot read the line file"),
                                              (b"\x7fELF\0\0\x01", "not a text file")])
def test_missing_or_binary_file(tmp_path, content, message):
    bad = tmp_path / "bad.txt"
    if content is not None:
        bad.write_bytes(content)
    with pytest.raises(ValueError, match=rf"file: .*bad\.txt: {message}"):
        registry.create("moordyn_mooring", "m", {"file": str(bad)})


def _scenario(tmp_path, line_file, heave_final=0.0, stop=1.0):
    path = tmp_path / "s.yaml"
    path.write_text(f"""name: s
start: 0.0
stop: {stop}
base_step: 0.01
algorithm: gauss-seidel
order: [h, mooring]
components:
  h: {{type: step, parameters: {{initial: 0.0, final: {heave_final}, step_time: 0.5}}}}
  mooring:
    type: moordyn_mooring
    parameters: {{file: {line_file}}}
connections:
  - h.y -> mooring.heave
record:
  variables: [mooring.f_ref, h.y]
""")
    return path


def test_bad_file_in_a_scenario_names_scenario_and_file(tmp_path):
    (tmp_path / "bad.txt").write_text(GOOD.replace(ROW_LINE, ROW_LINE.replace("fpso", "wire")))
    with pytest.raises(UserError) as e:
        run_scenario(_scenario(tmp_path, "bad.txt"), tmp_path / "out", plot=False)
    assert re.search(r"s\.yaml:\d+", e.value.where), e.value.where
    assert "bad.txt" in e.value.message and "Unrecognized line type wire" in e.value.message


def test_moordyn_failure_mid_run_stops_cleanly_with_the_recording(tmp_path):
    """A 500 m (model scale) jump of the fairlead in one step blows MoorDyn up (NaN):
    the run fails at 0.5 s, named, and the 0.5 s before are on disk."""
    s = run_scenario(_scenario(tmp_path, LINE, heave_final=500.0), tmp_path / "out",
                     plot=False)
    assert s["status"] != "completed"
    assert "mooring" in s["error"] and "MoorDyn failed" in s["error"], s["error"]
    df = read_recording(tmp_path / "out")
    assert df["time"].max() == pytest.approx(0.5, abs=0.011)
    assert (df["mooring.f_ref"][df["time"] < 0.5] > 4.0).all()


@pytest.mark.parametrize("typ", ["moordyn_mooring", "catenary_mooring"])
def test_no_line_file_is_bad_input_at_initialization(tmp_path, typ):
    """Without ``file`` the type can be created (an exported FMU gets it as a start
    value) but not initialized: a UserError naming the component's parameter."""
    path = tmp_path / "s.yaml"
    path.write_text(f"name: s\nstop: 0.1\nbase_step: 0.01\ncomponents:\n"
                    f"  m: {{type: {typ}}}\n")
    with pytest.raises(UserError) as e:
        run_scenario(path, tmp_path / "out", plot=False)
    assert e.value.where == "m.file" and "line file is required" in e.value.message


def test_private_copy_silences_the_progress_line_and_keeps_line_numbers(tmp_path):
    """The private copy gets disableOutTime as the OPTIONS section's last row (a new
    section if there is none); a MoorDyn message about a line after it is mapped back
    to the user's line number."""
    from cosim.models import linefile
    from cosim.models.moordyn_mooring import QUIET_OPTION, quiet_copy

    text = LINE.read_text()
    lines = text.splitlines()
    new, at, n = quiet_copy(text)
    out = new.splitlines()
    assert n == 1 and out[at - 1] == QUIET_OPTION
    assert out[:at - 1] == lines[:at - 1] and out[at:] == lines[at - 1:]
    heads = [linefile.header(line) for line in out[:at - 1] if linefile.header(line)]
    assert heads[-1] == "OPTIONS"
    no_opts, at2, n2 = quiet_copy("--- LINES ---\na\n--- need this line ---\n")
    assert n2 == 2 and no_opts.splitlines()[at2] == QUIET_OPTION
    c = registry.create("moordyn_mooring", "m", {"file": str(LINE)})
    with open(c._log, "a") as f:
        f.write(f"ERR x.cpp:1 f(): Error in {c._input} at line {at + 3}: bad\n")
    assert c._said() == f"f(): Error in {LINE} at line {at + 2}: bad"
    c.free()
