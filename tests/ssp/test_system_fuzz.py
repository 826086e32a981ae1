"""Hostile system files: SSP (.ssd, .ssv, .ssp archives), OspSystemStructure.xml
and OspModelDescription.xml variable groups, mutated from small valid systems over
the project's lag FMU (fmus/build/lag.fmu).

Mutations (hypothesis, derandomized): elements deleted, duplicated, moved, renamed
or nested 1000 deep; attributes deleted, added or set to NaN/inf/huge/negative
numbers, wrong types, unknown names, URIs, long paths; texts replaced; files
truncated, emptied, salted with bytes; archives truncated or flipped. Each file
goes through ``cosim.scenario.validate``: it passes or raises a UserError whose
location names a file (and for XML a line), never another exception, never a
hang; a file that validated also runs a few steps in process (``cosim run``:
never the internal error's exit 70, never a refusal after validation).
"""

import os
import shutil
import signal
import traceback
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from cosim.cli import main
from cosim.errors import UserError
from cosim.scenario import validate
from test_osp_functions import GROUPS     # lag's variable groups (nested, in, out)

ROOT = Path(__file__).resolve().parents[2]
LAG = ROOT / "fmus" / "build" / "lag.fmu"
DATA = ROOT / "tests" / "ssp" / "data"
HANG_S = 20.0
pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")
SETTINGS = settings(max_examples=50, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))

for prefix, uri in (("ssd", "http://ssp-standard.org/SSP1/SystemStructureDescription"),
                    ("ssc", "http://ssp-standard.org/SSP1/SystemStructureCommon"),
                    ("ssv", "http://ssp-standard.org/SSP1/SystemStructureParameterValues"),
                    ("osp", "http://opensimulationplatform.com/SSP/OSPAnnotations")):
    ET.register_namespace(prefix, uri)
OSPIS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"

# OSP-IS over two lags: an initial value, a stepSize, a Sum and a VectorSum fed by
# variable groups, a LinearTransformation, and a group connection
OSP = f"""<?xml version="1.0" encoding="utf-8"?>
<OspSystemStructure xmlns="{OSPIS}" version="0.1">
  <StartTime>0.0</StartTime>
  <EndTime>0.01</EndTime>
  <BaseStepSize>0.001</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="a" source="lag.fmu" stepSize="0.002">
      <InitialValues><InitialValue variable="k"><Real value="1.5"/></InitialValue></InitialValues>
    </Simulator>
    <Simulator name="b" source="lag.fmu">
      <InitialValues><InitialValue variable="T"><Real value="0.2"/></InitialValue></InitialValues>
    </Simulator>
    <Simulator name="c" source="lag.fmu"/>
    <Simulator name="d" source="lag.fmu"/>
  </Simulators>
  <Functions>
    <Sum name="s" inputCount="2"/>
    <VectorSum name="v" inputCount="1" dimension="1"/>
    <LinearTransformation name="lt" factor="2.0" offset="0.5"/>
  </Functions>
  <Connections>
    <SignalConnection><Variable simulator="a" name="y"/><Signal function="s" name="in[0]"/></SignalConnection>
    <SignalConnection><Variable simulator="b" name="y"/><Signal function="s" name="in[1]"/></SignalConnection>
    <SignalConnection><Signal function="s" name="out"/><Variable simulator="c" name="u"/></SignalConnection>
    <SignalGroupConnection><VariableGroup simulator="c" name="out"/><SignalGroup function="v" name="in[0]"/></SignalGroupConnection>
    <SignalGroupConnection><SignalGroup function="v" name="out"/><VariableGroup simulator="b" name="in"/></SignalGroupConnection>
    <SignalConnection><Variable simulator="c" name="y"/><Signal function="lt" name="in"/></SignalConnection>
    <SignalConnection><Signal function="lt" name="out"/><Variable simulator="a" name="u"/></SignalConnection>
    <VariableGroupConnection><VariableGroup simulator="a" name="out_port"/><VariableGroup simulator="d" name="in_port"/></VariableGroupConnection>
  </Connections>
</OspSystemStructure>
"""

NUMBERS = ["nan", "NaN", "inf", "-inf", "1e400", "1e300", "-1e300", "9.3e9", "-1", "0", "-0",
           "1e-12", "1e-300", "0x10", "1,5", " 1 ", "", "abc", "2", "1000", "1001", "999999999"]
WORDS = ["ghost", "a", "b", "c", "s", "v", "lt", "u", "y", "k", "T", "in[0]", "in[1]", "in[9]",
         "out", "in", "out_port", "in_port", "lag.fmu", "../lag.fmu", "/lag.fmu", ".", "",
         "second.ssv", "SystemStructure.ssd", "OspSystemStructure.xml", "x" * 300,
         "a/" * 2100 + "lag.fmu", "proxyfmu://localhost?file=lag.fmu", "file:///lag.fmu",
         "application/x-ssp-parameter-set", "application/x-fmu-sharedlibrary", "ModelExchange",
         "fixedStep", "ecco", "gauss-seidel", "jacobi", "true", "false", "\u202e", "é∂ø"]
VALUES = st.sampled_from(NUMBERS + WORDS)
TAGS = ["Simulator", "Real", "Integer", "Boolean", "String", "Variable", "VariableGroup",
        "Signal", "Generic", "Sum", "VectorSum", "EccoConfiguration", "Product", "Annotation",
        "Component", "Connection", "ParameterSet", "Parameter", "Unknown"]


def _elements(root):
    return list(root.iter())


def _parents(root):
    return {child: parent for parent in root.iter() for child in parent}


def mutate_tree(text: str, data) -> bytes:
    """One to three structural mutations of the XML ``text`` (hypothesis draws)."""
    root = ET.fromstring(text)
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        els = _elements(root)
        el = els[data.draw(st.integers(0, len(els) - 1), label="element")]
        parent = _parents(root).get(el)
        op = data.draw(st.sampled_from(["attr", "attr", "attr", "drop attr", "add attr",
                                        "text", "delete", "duplicate", "move", "rename",
                                        "deep", "swap"]), label="op")
        if op == "attr" and el.attrib:
            el.set(data.draw(st.sampled_from(sorted(el.attrib))), data.draw(VALUES))
        elif op == "drop attr" and el.attrib:
            del el.attrib[data.draw(st.sampled_from(sorted(el.attrib)))]
        elif op == "add attr":
            el.set(data.draw(st.sampled_from(["name", "source", "unit", "type", "value",
                                              "factor", "stepSize", "inputCount", "dimension",
                                              "simulator", "function", "ref", "bogus"])),
                   data.draw(VALUES))
        elif op == "text":
            el.text = data.draw(VALUES)
        elif op == "delete" and parent is not None:
            parent.remove(el)
        elif op == "duplicate" and parent is not None:
            parent.insert(list(parent).index(el), ET.fromstring(ET.tostring(el)))
        elif op == "move" and parent is not None:
            targets = [e for e in _elements(root) if e is not el and el not in _parents(
                root).get(e, ()) and e not in el.iter()]
            if targets:
                parent.remove(el)
                targets[data.draw(st.integers(0, len(targets) - 1))].append(el)
        elif op == "rename":
            ns = el.tag.partition("}")[0] + "}" if el.tag.startswith("{") else ""
            el.tag = ns + data.draw(st.sampled_from(TAGS))
        elif op == "deep" and parent is not None:
            depth = data.draw(st.sampled_from([2, 99, 101, 1000]))
            outer = ET.fromstring(ET.tostring(el))
            inner = outer
            for _ in range(depth):
                child = ET.Element(el.tag, el.attrib)
                inner.append(child)
                inner = child
            parent.append(outer)
        elif op == "swap" and parent is not None and len(parent) > 1:
            kids = list(parent)
            i, j = data.draw(st.integers(0, len(kids) - 1)), data.draw(st.integers(0, len(kids) - 1))
            kids[i], kids[j] = kids[j], kids[i]
            parent[:] = kids
    return b'<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root)


def mutate_bytes(raw: bytes, data) -> bytes:
    kind = data.draw(st.sampled_from(["truncate", "salt", "empty", "junk", "bom", "utf16",
                                      "entity", "nul"]), label="bytes")
    k = data.draw(st.integers(0, len(raw)), label="offset")
    if kind == "truncate":
        return raw[:k]
    if kind == "salt":
        return raw[:k] + data.draw(st.binary(min_size=1, max_size=4)) + raw[k:]
    if kind == "empty":
        return b""
    if kind == "junk":
        return data.draw(st.binary(max_size=64))
    if kind == "bom":
        return b"\xef\xbb\xbf" + raw
    if kind == "utf16":
        return raw.decode().encode("utf-16")
    if kind == "entity":    # an external entity and a (small) entity expansion
        head, _, body = raw.partition(b"?>")
        return (head + b'?><!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd"><!ENTITY f "'
                + b"ff" * 50 + b'">]>' + body.replace(b'name="', b'name="&e;&f;', 1))
    return raw[:k] + b"\x00" + raw[k:]


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang(f"validate took over {HANG_S} s")


def check(path: Path, tmp: Path, run: bool = True) -> str:
    """validate ``path`` (then run it a few steps if it validated); 'ok' or 'refused'."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, HANG_S)
    try:
        validate(path)
    except UserError as e:
        assert e.where and str(e.where).startswith(str(tmp)), f"error not located: {e!r}"
        return "refused"
    except BaseException as e:  # noqa: BLE001 - report it with its traceback
        raise AssertionError(f"{type(e).__name__}: {e}\n"
                             + "".join(traceback.format_tb(e.__traceback__)[-4:])) from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    if run:
        rc = main(["run", str(path), "-o", str(tmp / "out"), "--no-plot", "--until", "0.005",
                   *(["--stop", "0.01"] if path.suffix == ".xml" else [])])
        assert rc in (0, 1, 3), f"validated, then cosim run exited {rc}"
    return "ok"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("systems")
    shutil.copy(LAG, d / "lag.fmu")
    shutil.copy(DATA / "SystemStructure.ssd", d / "SystemStructure.ssd")
    shutil.copy(DATA / "second.ssv", d / "second.ssv")
    (d / "OspSystemStructure.xml").write_text(OSP)
    (d / "lag_OspModelDescription.xml").write_text(GROUPS)
    return d


def _fresh(folder: Path, name: str, raw: bytes, counter=[0]) -> Path:
    """A new directory with the system's files, ``name`` replaced by ``raw``."""
    counter[0] += 1
    d = folder / f"case{counter[0]:04d}"
    d.mkdir()
    for f in folder.iterdir():
        if f.is_file():
            os.link(f, d / f.name)     # not a symlink: FMU paths are resolved
    (d / name).unlink()
    (d / name).write_bytes(raw)
    return d


def test_the_unmutated_systems_validate_and_run(folder, tmp_path, capsys):
    for name in ("SystemStructure.ssd", "OspSystemStructure.xml"):
        assert check(folder / name, folder) == "ok", capsys.readouterr().err


OUTCOMES: dict[str, dict[str, int]] = {}


@pytest.mark.parametrize("name, target", [
    ("SystemStructure.ssd", "SystemStructure.ssd"),      # the system
    ("second.ssv", "SystemStructure.ssd"),               # its parameter set file
    ("OspSystemStructure.xml", "OspSystemStructure.xml"),
    ("lag_OspModelDescription.xml", "OspSystemStructure.xml"),   # the FMU's groups
])
@SETTINGS
@given(data=st.data())
def test_mutated_system_files_validate_or_give_a_located_error(folder, name, target, data):
    raw = (folder / name).read_bytes()
    if data.draw(st.integers(0, 4), label="kind") == 0:
        raw = mutate_bytes(raw, data)
    else:
        raw = mutate_tree(raw.decode(), data)
    d = _fresh(folder, name, raw)
    outcome = check(d / target, folder, run=data.draw(st.booleans(), label="run"))
    counts = OUTCOMES.setdefault(name, {"ok": 0, "refused": 0})
    counts[outcome] += 1


def test_the_mutations_reach_past_the_parser():
    """Not everything is refused (the generator reaches the builder and the run)."""
    for name, counts in OUTCOMES.items():
        assert counts["ok"] >= 3 and counts["refused"] >= 10, (name, counts)


def _archive(folder: Path, path: Path, ssd: bytes | None = None, extra=()) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", ssd if ssd is not None else
                   (folder / "SystemStructure.ssd").read_bytes())
        z.write(folder / "second.ssv", "second.ssv")
        z.write(folder / "lag.fmu", "lag.fmu")
        for member, content in extra:
            z.writestr(member, content)
    return path


@SETTINGS
@given(data=st.data())
def test_mutated_ssp_archives_validate_or_give_a_located_error(folder, data):
    d = _fresh(folder, "lag.fmu", (folder / "lag.fmu").read_bytes())
    path = _archive(folder, d / "system.ssp")
    raw = path.read_bytes()
    kind = data.draw(st.sampled_from(["truncate", "flip", "ssd", "member"]))
    if kind == "truncate":
        raw = raw[:data.draw(st.integers(0, len(raw) - 1))]
    elif kind == "flip":
        k = data.draw(st.integers(0, len(raw) - 1))
        raw = raw[:k] + bytes([raw[k] ^ data.draw(st.integers(1, 255))]) + raw[k + 1:]
    elif kind == "ssd":
        _archive(folder, path, mutate_tree((folder / "SystemStructure.ssd").read_text(), data))
        raw = path.read_bytes()
    else:
        member = data.draw(st.sampled_from(["../escape.txt", "/abs.txt", "SystemStructure.ssd/x",
                                            "sub/SystemStructure.ssd", "a" * 300]))
        try:
            _archive(folder, path, extra=[(member, b"x")])
        except OSError:
            return
        raw = path.read_bytes()
    path.write_bytes(raw)
    check(path, folder, run=False)


def test_a_deep_variable_group_is_a_located_error(folder):
    """Was a RecursionError (groups are read recursively)."""
    deep = ('<Generic name="g">' * 3000 + '<Variable ref="y"/>' + "</Generic>" * 3000)
    groups = GROUPS.replace("<VariableGroups>", "<VariableGroups>" + deep)
    d = _fresh(folder, "lag_OspModelDescription.xml", groups.encode())
    with pytest.raises(UserError, match="nested deeper than 100 levels") as e:
        validate(d / "OspSystemStructure.xml")
    assert e.value.where == f"{d / 'lag_OspModelDescription.xml'}:4"


@pytest.mark.parametrize("old, new, message", [
    ('stepSize="0.002"', 'stepSize="nan"', "stepSize='nan' must be a finite number"),  # ValueError
    ('stepSize="0.002"', 'stepSize="inf"', "stepSize='inf' must be a finite number"),  # Overflow
    ('stepSize="0.002"', 'stepSize="1e300"', "stepSize='1e300' must be a time > 0 s"),
    ("<BaseStepSize>0.001", "<BaseStepSize>1e300", "<ospis:BaseStepSize> must be a time"),
    ("<EndTime>0.01", "<EndTime>nan", "<ospis:EndTime> must be a time in s"),
    ('source="lag.fmu"', 'source="' + "x" * 300 + '.fmu"', "does not exist"),   # OSError
])
def test_bad_numbers_and_paths_in_an_osp_file_are_located(folder, old, new, message):
    d = _fresh(folder, "OspSystemStructure.xml", OSP.replace(old, new, 1).encode())
    line = next(i for i, t in enumerate(OSP.replace(old, new, 1).splitlines(), 1) if new in t)
    with pytest.raises(UserError, match=message.replace("(", r"\(").replace("[", r"\[")) as e:
        validate(d / "OspSystemStructure.xml")
    assert e.value.where == f"{d / 'OspSystemStructure.xml'}:{line}"


@pytest.mark.parametrize("old, new, message", [
    ('stopTime="1.0"', 'stopTime="inf"', "stopTime='inf' must be a finite number"),
    ('factor="2.0"', 'factor="nan"', "factor='nan' must be a finite number"),  # was "a string"
    ('source="lag.fmu"', 'source="' + "a/" * 2100 + 'lag.fmu"', "does not exist"),  # OSError
    ('source="second.ssv"', 'source="' + "s" * 300 + '.ssv"', "does not exist"),
])
def test_bad_numbers_and_paths_in_an_ssd_are_located(folder, old, new, message):
    text = (folder / "SystemStructure.ssd").read_text().replace(old, new, 1)
    d = _fresh(folder, "SystemStructure.ssd", text.encode())
    line = next(i for i, t in enumerate(text.splitlines(), 1) if new in t)
    with pytest.raises(UserError, match=message) as e:
        validate(d / "SystemStructure.ssd")
    assert e.value.where == f"{d / 'SystemStructure.ssd'}:{line}"


def test_an_error_inside_an_ssp_archive_names_the_archive(folder):
    """Was the temporary unpacked copy (gone after the run)."""
    ssd = (folder / "SystemStructure.ssd").read_text().replace('factor="2.0"', 'factor="x"')
    d = _fresh(folder, "lag.fmu", (folder / "lag.fmu").read_bytes())
    path = _archive(folder, d / "system.ssp", ssd.encode())
    line = next(i for i, t in enumerate(ssd.splitlines(), 1) if 'factor="x"' in t)
    with pytest.raises(UserError, match="factor='x' is not a number") as e:
        validate(path)
    assert e.value.where == f"{path}!/SystemStructure.ssd:{line}"
