"""Bad invocations of today's commands (system files with --stop/--step, the live
page options of ``cosim run``, ``cosim ui``, ``cosim scale``) through a real
``python -m cosim.cli`` process: exit 2, one ``error: WHERE: message`` line on
stderr (argparse's own ``cosim CMD: error: argument --X: ...`` for option types),
no traceback."""

import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LAG = ROOT / "fmus" / "build" / "lag.fmu"
SSD = ROOT / "tests" / "ssp" / "data"
OSP = ROOT / "tests" / "ssp" / "osp" / "OspSystemStructure.xml"

pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def systems(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    for f in SSD.iterdir():
        shutil.copy(f, d / f.name)
    shutil.copy(OSP, d / "OspSystemStructure.xml")     # it has no EndTime
    shutil.copy(LAG, d / "lag.fmu")
    (d / "nostep.ssd").write_text((d / "SystemStructure.ssd").read_text().replace(
        '<osp:FixedStepAlgorithm baseStepSize="0.001"/>', ""))
    (d / "broken.ssp").write_bytes(b"PK\x03\x04 not really a zip")
    (d / "run").mkdir()
    (d / "s.yaml").write_text("name: s\nsystem: nope.ssd\nstop: 1\n")
    return d


CASES = [
    # (arguments, where the error is, what it says); {d}: the folder, {port}: a free port
    (["run", "{d}/nope.ssd"], "{d}/nope.ssd", "system file does not exist"),
    (["run", "{d}/s.yaml"], "{d}/s.yaml:2: system", "does not exist"),
    (["run", "{d}/SystemStructure.ssd", "--stop", "nan"], "argument --stop", "a time in s"),
    (["run", "{d}/SystemStructure.ssd", "--step", "0"], "argument --step", ">= 1 ns"),
    (["run", "{d}/SystemStructure.ssd", "--stop", "-1"], "--stop",
     "stop (-1 s) must be after the system's start (0 s)"),
    (["run", "{d}/OspSystemStructure.xml"], "{d}/OspSystemStructure.xml",
     "without <EndTime> has no stop time, or run it with --stop T"),
    (["run", "{d}/nostep.ssd"], "{d}/nostep.ssd:2", "or run it with --step H"),
    (["run", "{d}/broken.ssp"], "{d}/broken.ssp", "not a readable .ssp"),
    (["run", str(ROOT / "scenarios" / "case1_lookup.yaml"), "--stop", "1"], "--stop",
     "are for system files"),
    (["run", "{d}/SystemStructure.ssd", "--run-id", "a/b"], "--run-id", "one Zenoh key chunk"),
    (["run", "{d}/SystemStructure.ssd", "--telemetry", "bogus"], "--telemetry",
     "Endpoints must be of the form"),
    (["run", "{d}/SystemStructure.ssd", "--ui", "--ui-listen", "127.0.0.1:{port}",
      "--ui-signal", "ghost.y", "--ui-linger", "0"], "--ui-signal", "no component 'ghost'"),
    # --ui reads the system file with the --stop it was given (it has no EndTime)
    (["run", "{d}/OspSystemStructure.xml", "--stop", "1", "--ui", "--ui-listen",
      "127.0.0.1:{port}", "--ui-signal", "ghost.y", "--ui-linger", "0"], "--ui-signal",
     "no component 'ghost'"),
    (["run", "{d}/SystemStructure.ssd", "--ui", "--ui-listen", "nowhere"], "--ui-listen",
     "expected HOST:PORT"),
    (["ui"], "cosim ui", "give the run id"),
    (["ui", "run1"], "--connect", "say where the run publishes"),
    (["ui", "a*b", "--connect", "tcp/127.0.0.1:{port}"], "RUN", "one Zenoh key chunk"),
    (["ui", "--replay", "{d}/run"], "{d}/run", "no recording"),
    (["ui", "--replay", "{d}/run", "--listen", "0.0.0.0:{port}", "--token", "a b"], "--token",
     "printable text without spaces"),
    (["scale", "--scale", "1e300", "--unit", "N", "--model", "1"], "argument --scale",
     "a Froude factor in"),
]


@pytest.mark.parametrize("args, where, message", CASES, ids=[" ".join(c[0])[:60] for c in CASES])
def test_a_bad_invocation_exits_2_with_one_located_error(systems, tmp_path, args, where,
                                                         message):
    port = _free_port()
    argv = [a.format(d=systems, port=port) for a in args]
    if argv[0] == "run":
        argv += ["-o", str(tmp_path / "out"), "--no-plot"]
    p = subprocess.run([sys.executable, "-m", "cosim.cli", *argv], capture_output=True,
                       text=True, timeout=120, cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr and "internal error" not in p.stderr, p.stderr
    errors = [line for line in p.stderr.splitlines() if "error: " in line]
    assert len(errors) == 1, p.stderr
    where = where.format(d=systems)
    assert re.match(rf"(cosim \w+: )?error: {re.escape(where)}: .*{re.escape(message)}",
                    errors[0]), errors[0]
