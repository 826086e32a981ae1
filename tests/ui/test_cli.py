"""``cosim ui`` and ``cosim run --ui``/``--run-id``: bad input is a located error (exit 2)."""

import pytest

from cosim.cli import main
from ui_helpers import SCENARIO


@pytest.mark.parametrize("argv, where", [
    (["ui"], "cosim ui: give the run id"),
    (["ui", "r1"], "--connect: say where the run publishes"),
    (["ui", "r/1", "--connect", "tcp/127.0.0.1:1"], "RUN: run id 'r/1'"),
    (["ui", "r1", "--connect", "tcp/127.0.0.1:1", "--listen", "nope"], "--listen: expected HOST:PORT"),
    (["ui", "r1", "--connect", "tcp/127.0.0.1:1", "--token", "a b"], "--token: the token must"),
    (["ui", "--replay", "/no/such/dir"], "/no/such/dir: not a results directory"),
    (["run", str(SCENARIO), "--run-id", "a/b"], "--run-id: run id 'a/b'"),
    (["run", str(SCENARIO), "--ui", "--ui-listen", "host"], "--ui-listen: expected HOST:PORT"),
    (["run", str(SCENARIO), "--ui", "--ui-token", "a b"], "--ui-token: the token must"),
])
def test_bad_input_is_a_located_error(argv, where, capsys, bokeh):
    assert main(argv) == 2
    assert f"error: {where}" in capsys.readouterr().err


def test_replay_of_a_signal_not_recorded(tmp_path, capsys, bokeh):
    from cosim.scenario import run_scenario
    run_scenario(SCENARIO, tmp_path / "r", until=0.5, plot=False)
    assert main(["ui", "--replay", str(tmp_path / "r"), "--signal", "nope.x"]) == 2
    assert "error: --signal: not in the recording: nope.x" in capsys.readouterr().err
