"""run_process: timeouts kill the group, and a descendant that escapes it cannot hang us."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from pathlib import Path

from planhrc.planning.process import Exit, run_process

ESCAPE = """
import os, sys, time
pid = os.fork()
if pid == 0:
    os.setsid()                       # leave the process group, keep stdout open
    open(sys.argv[1], "w").write(str(os.getpid()))
    time.sleep(60)
    os._exit(0)
print("parent sleeping", flush=True)
time.sleep(60)
"""


def test_timeout_with_an_escaped_descendant_returns(tmp_path: Path) -> None:
    pidfile = tmp_path / "child.pid"
    t0 = time.monotonic()
    res = run_process([sys.executable, "-c", ESCAPE, str(pidfile)], cwd=tmp_path, timeout_s=1.0)
    try:
        assert res.exit is Exit.TIMEOUT
        assert time.monotonic() - t0 < 30  # returned after the grace period, not after 60 s
    finally:
        for _ in range(50):
            if pidfile.exists() and pidfile.read_text():
                break
            time.sleep(0.05)
        if pidfile.exists() and pidfile.read_text():
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(pidfile.read_text()), signal.SIGKILL)


def test_plain_timeout_kills_the_group(tmp_path: Path) -> None:
    res = run_process(
        [sys.executable, "-c", "import time; print('x', flush=True); time.sleep(60)"],
        cwd=tmp_path,
        timeout_s=0.5,
    )
    assert res.exit is Exit.TIMEOUT and "x" in res.stdout
