"""A master that dies (SIGKILL) takes its spawned servers with it."""

import os
import signal
import subprocess
import sys
import textwrap

from bus_helpers import ROOT, wait_for

MASTER = textwrap.dedent("""
    import sys, time
    from cosim.bus import spawn_remote
    r = spawn_remote("g", "orphan1", "gain")
    print(r.process.pid, r.process.log_path, flush=True)
    time.sleep(60)
""")


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:   # a zombie is as good as gone
        return f.read().split(") ")[1][0] != "Z"


def test_spawned_server_exits_when_its_master_is_killed(tmp_path):
    """... and removes its log (in the master's temp folder): nobody else is left to."""
    master = subprocess.Popen([sys.executable, "-c", MASTER], cwd=ROOT, stdout=subprocess.PIPE,
                              text=True, env={**os.environ, "TMPDIR": str(tmp_path)})
    try:
        pid, log = master.stdout.readline().split()
        server_pid = int(pid)
        assert _alive(server_pid) and os.path.dirname(log) == str(tmp_path)
        assert list(tmp_path.glob("cosim-serve-*.log"))
        master.send_signal(signal.SIGKILL)
        master.wait(5)
        assert wait_for(lambda: not _alive(server_pid), timeout=5.0)
        assert list(tmp_path.glob("cosim-serve-*.log")) == []
    finally:
        if master.poll() is None:
            master.kill()
        master.stdout.close()


def test_a_master_that_never_frees_still_exits_and_its_server_too(tmp_path):
    code = textwrap.dedent("""
        from cosim.bus import spawn_remote
        r = spawn_remote("g", "nofree", "gain")
        r.setup_experiment(0.0); r.enter_initialization_mode(); r.exit_initialization_mode()
        r.do_step(0.0, 0.1)
        print(r.process.pid, flush=True)
    """)
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=15, env={**os.environ, "TMPDIR": str(tmp_path)})
    assert p.returncode == 0, p.stderr
    server_pid = int(p.stdout.split()[-1])
    assert wait_for(lambda: not _alive(server_pid), timeout=5.0)
    assert wait_for(lambda: not list(tmp_path.glob("cosim-serve-*.log")), timeout=2.0)
