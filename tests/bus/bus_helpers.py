"""Helpers shared by the bus tests (a uniquely named module: every test folder has a conftest)."""

import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def wait_for(cond, timeout=5.0, interval=0.02):
    """Poll ``cond()`` until true or ``timeout`` s; returns its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(interval)
    return cond()


def read_line_with(proc, text, timeout=10.0):
    """The first line of ``proc.stdout`` containing ``text`` (read on a thread, so a silent
    process fails the test after ``timeout`` s instead of hanging it); '' if none."""
    import queue
    import threading
    lines: queue.Queue = queue.Queue()

    def pump():
        for line in proc.stdout:
            lines.put(line)
        lines.put(None)
    threading.Thread(target=pump, daemon=True).start()
    deadline = time.monotonic() + timeout
    while True:
        try:
            line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            return ""
        if line is None:
            return ""
        if text in line:
            return line


def stopped(pid: int) -> bool:
    """Every thread of process ``pid`` is stopped (SIGSTOP takes effect asynchronously:
    a thread running when ``kill`` returns may still answer a message)."""
    import os
    tasks = os.listdir(f"/proc/{pid}/task")
    states = []
    for tid in tasks:
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                states.append(f.read().rsplit(")", 1)[1].split()[0])
        except FileNotFoundError:   # a thread that just ended
            pass
    return bool(states) and all(s in ("T", "t") for s in states)
