"""Fixtures for bus tests: servers on loopback, free ports, multicast scouting off."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

zenoh = pytest.importorskip("zenoh")

from cosim.bus.session import loopback_endpoint  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from bus_helpers import ROOT, wait_for  # noqa: E402,F401


@pytest.fixture
def serve():
    """``serve(name, run, type, params, *extra) -> (Popen, endpoint)``; killed at teardown."""
    procs = []

    def start(name, run, type_name, params=None, *extra):
        import json
        endpoint = None if {"--connect", "--zenoh-config"} & set(extra) else loopback_endpoint()
        cmd = [sys.executable, "-m", "cosim.bus.server", "--name", name, "--run", run,
               "--type", type_name, "--params-json", json.dumps(params or {}),
               *(["--listen", endpoint] if endpoint else []), *extra]
        p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True)
        procs.append(p)
        return p, endpoint
    yield start
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
        p.wait(10)
        if p.stdout:
            p.stdout.close()


