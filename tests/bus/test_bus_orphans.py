"""A master that dies (SIGKILL) takes its spawned servers with it."""

import os
import signal
import subprocess
import sys
import textwrap

from conftest import ROOT, wait_for

MASTER = textwrap.dedent("""
    import sys, time
    from cosim.bus import spawn_remote
    r = spawn_remote("g", "orphan1", "gain")
    print(r.process.pid, flush=True)
    time.sleep(60)
""")


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:   # a zombie is as good as gone
        return f.read().split(") ")[1][0] != "Z"


def test_spawned_server_exits_when_its_master_is_killed():
    master = subprocess.Popen([sys.executable, "-c", MASTER], cwd=ROOT, stdout=subprocess.PIPE,
                              text=True)
    try:
        server_pid = int(master.stdout.readline())
        assert _alive(server_pid)
        master.send_signal(signal.SIGKILL)
        master.wait(5)
        assert wait_for(lambda: not _alive(server_pid), timeout=5.0)
    finally:
        if master.poll() is None:
            master.kill()
        master.stdout.close()
