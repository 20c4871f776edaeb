"""Signals with real processes: no planner, no escaped daemon and no temp directory outlive planhrc.

The planner is ``tests/fakes/slow_solver.py``: it daemonises a child with ``setsid`` (leaving the
process group), records both pids and its working directory, and sleeps. planhrc is then sent
SIGTERM, SIGHUP, SIGINT or SIGKILL; every recorded process must be gone and the directory too.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

FAKE = Path(__file__).parent / "fakes" / "slow_solver.py"
PLAN = ["plan", "--links", "3", "--orientations", "4", "--init", "0,270,180", "--goal", "0,0,90"]


def alive(pid: int) -> bool:
    """True while the process exists and is not a zombie."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def wait_for(condition: Callable[[], bool], timeout: float) -> bool:
    """Poll ``condition`` until it holds or ``timeout`` seconds pass."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def recorded(record: Path, name: str) -> list[str]:
    """The lines the fake planner wrote into ``record/name``."""
    path = record / name
    return path.read_text().split() if path.exists() else []


def slow_planner(record: Path, delay: float) -> str:
    """A ``command:`` planner spec for the fake, recording into ``record``."""
    return f"command:{sys.executable} {FAKE} {{domain}} {{problem}} {{plan}} {record} {delay:g}"


def start(argv: list[str], cwd: Path, stdout: int = subprocess.DEVNULL) -> subprocess.Popen[str]:
    """planhrc as a real process."""
    return subprocess.Popen(
        [sys.executable, "-m", "planhrc.cli.main", *argv],
        cwd=cwd,
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
    )


def assert_nothing_left(record: Path, dirs_too: bool = True) -> None:
    """Every process the planner recorded is dead (and its directory removed)."""
    pids = [int(p) for p in recorded(record, "pids")]
    try:
        assert pids, "the fake planner never started"
        assert wait_for(lambda: not any(alive(p) for p in pids), 15), [p for p in pids if alive(p)]
        if dirs_too:
            dirs = recorded(record, "dirs")
            assert wait_for(lambda: not any(Path(d).exists() for d in dirs), 15), dirs
    finally:
        for p in pids:  # never leave a process behind, even when the test fails
            with contextlib.suppress(ProcessLookupError):
                os.kill(p, signal.SIGKILL)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT, signal.SIGKILL])
def test_a_signal_during_an_external_planner_leaves_nothing(sig: int, tmp_path: Path) -> None:
    record = tmp_path / "record"
    proc = start([*PLAN, "--planner", slow_planner(record, 60), "--no-validate"], tmp_path)
    try:
        assert wait_for(lambda: len(recorded(record, "pids")) == 2, 60), "planner did not start"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 128 + sig
        name = signal.Signals(sig).name
        assert err.strip().splitlines() == [f"planhrc plan: interrupted by {name}"]
    # SIGKILL too: the supervisor, told by the kernel (PR_SET_PDEATHSIG), kills and cleans up
    assert_nothing_left(record)


def test_the_planner_finishing_normally_takes_its_daemon_with_it(tmp_path: Path) -> None:
    record = tmp_path / "record"
    proc = start([*PLAN, "--planner", slow_planner(record, 0), "--no-validate"], tmp_path)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert_nothing_left(record)


def test_a_timeout_kills_the_daemon_too(tmp_path: Path) -> None:
    record = tmp_path / "record"
    argv = [*PLAN, "--planner", slow_planner(record, 60), "--no-validate", "--timeout", "2"]
    proc = start([*argv, "--json"], tmp_path, stdout=subprocess.PIPE)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1 and json.loads(out)["status"] == "timeout"
    assert_nothing_left(record)
