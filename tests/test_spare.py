"""Spare supervisors (started ahead of need): same results as a fresh one, and never a survivor.

Real processes only. A program that prints ``os.getppid()`` names the supervisor it ran under,
so a test knows whether a run went to the spare it saw waiting. The death tests follow
``test_signals.py``: a planhrc-side process is killed with SIGKILL and every process it had a
hand in (spare, program, escaped daemon) must be gone, and the run's directory removed.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from planhrc.errors import ExternalToolError
from planhrc.planning import spare
from planhrc.planning.process import Exit, ProcessResult, prestart, run_process

from .processes import alive, wait_for

PPID = "import os, sys; print(os.getppid()); print('to stderr', file=sys.stderr); sys.exit(3)"


def supervisors(parent: int | None = None) -> list[int]:
    """Live supervisors started by ``parent`` (default: this process), from their command lines
    (empty for a moment while a process execs: callers wait for what they expect)."""
    wanted = ["--parent", str(os.getpid() if parent is None else parent)]
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        with contextlib.suppress(OSError):
            argv = Path(f"/proc/{entry}/cmdline").read_bytes().decode().split("\0")
            if str(spare.SUPERVISOR) in argv and argv[argv.index("--parent") :][:2] == wanted:
                found.append(int(entry))
    return [p for p in found if alive(p)]


def waiting(pid: int) -> bool:
    """The supervisor has started and waits for its command (blocked reading its pipe)."""
    with contextlib.suppress(OSError):
        return "pipe_read" in Path(f"/proc/{pid}/wchan").read_text()
    return False


def ready_spare() -> int:
    """Prestart for this thread and wait until its spare waits; its pid."""
    prestart()
    assert wait_for(lambda: len(supervisors()) == 1, 30), supervisors()
    (pid,) = supervisors()
    assert wait_for(lambda: waiting(pid), 30)
    return pid


@pytest.fixture(autouse=True)
def no_spare_kept() -> Iterator[None]:
    """Each test starts and ends with this thread keeping no spare."""
    spare.release()
    yield
    spare.release()


def _same(a: ProcessResult, b: ProcessResult) -> None:
    fields = ("argv", "exit", "returncode", "stderr")
    assert [getattr(a, f) for f in fields] == [getattr(b, f) for f in fields]


def test_a_run_on_a_spare_gives_what_a_fresh_run_gives(tmp_path: Path) -> None:
    code = "import os, sys; print(os.getcwd(), os.environ['PICK']); print('e', file=sys.stderr)"
    argv = [sys.executable, "-c", code + "; sys.exit(3)"]
    env = {"PICK": "me", "PATH": os.environ["PATH"]}
    fresh = run_process(argv, cwd=tmp_path, timeout_s=30, env=env)
    assert not wait_for(lambda: bool(supervisors()), 0.5)  # nothing kept without prestart
    ready_spare()
    warm = run_process(argv, cwd=tmp_path, timeout_s=30, env=env)
    _same(fresh, warm)
    assert fresh.stdout == warm.stdout == f"{tmp_path} me\n"
    assert (fresh.exit, fresh.returncode, fresh.stderr) == (Exit.EXITED, 3, "e\n")
    assert warm.wall_s > 0 and warm.cpu_s > 0


def test_the_run_goes_to_the_waiting_spare_and_a_new_one_follows(tmp_path: Path) -> None:
    first = ready_spare()
    res = run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
    assert (res.returncode, res.stdout, res.stderr) == (3, f"{first}\n", "to stderr\n")
    assert not alive(first)
    assert wait_for(lambda: len(supervisors()) == 1, 30)  # the next spare, already started
    (second,) = supervisors()
    assert second != first
    again = run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
    assert again.stdout == f"{second}\n"


def test_a_thread_that_keeps_no_spare_gets_none_after_its_run(tmp_path: Path) -> None:
    prestart(keep=False)  # one run (the command line's VAL): no spare after it
    assert wait_for(lambda: len(supervisors()) == 1, 30)
    (first,) = supervisors()
    prestart()  # a later call without a choice keeps the thread's choice, and its spare
    assert not wait_for(lambda: supervisors() != [first], 0.5)
    assert (
        run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30).stdout == f"{first}\n"
    )
    assert not wait_for(lambda: bool(supervisors()), 0.5)  # none follows it
    prestart(keep=True)
    run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
    assert wait_for(lambda: len(supervisors()) == 1, 30)


@pytest.mark.parametrize("reap_first", [True, False])
def test_a_dead_spare_falls_back_to_a_fresh_supervisor(reap_first: bool, tmp_path: Path) -> None:
    dead = ready_spare()
    os.kill(dead, signal.SIGKILL)
    if reap_first:  # a zombie when the run asks; else perhaps still alive when the command goes
        assert wait_for(lambda: not alive(dead), 30)
    res = run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
    assert (res.exit, res.returncode, res.stderr) == (Exit.EXITED, 3, "to stderr\n")
    assert res.stdout.strip() != str(dead)
    assert not Path(f"/proc/{dead}").exists()  # reaped, not left a zombie


def test_a_spare_of_a_thread_that_ended_is_not_used(tmp_path: Path) -> None:
    pids: list[int] = []
    worker = threading.Thread(target=lambda: pids.append(ready_spare()))
    worker.start()
    worker.join()
    (orphan,) = pids
    # its thread is gone: the kernel's death signal ends it; it must never get a run
    assert wait_for(lambda: not alive(orphan), 30)
    res = run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
    assert res.returncode == 3 and res.stdout.strip() != str(orphan)
    prestart()  # any later call retires (reaps) the ended thread's spare
    assert not Path(f"/proc/{orphan}").exists()


def test_another_threads_spare_is_not_taken(tmp_path: Path) -> None:
    theirs = ready_spare()
    got: list[ProcessResult] = []
    other = threading.Thread(
        target=lambda: got.append(
            run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
        )
    )
    other.start()
    other.join()
    assert got[0].returncode == 3 and got[0].stdout.strip() != str(theirs)
    assert alive(theirs) and waiting(theirs)  # still this thread's


SLEEPER = [sys.executable, "-c", "import time; print('x', flush=True); time.sleep(60)"]
HOG = [sys.executable, "-c", "b = bytearray(2_000_000_000); print(len(b))"]


@pytest.mark.parametrize("warm", [False, True], ids=["fresh", "spare"])
def test_outcomes_are_the_same_on_a_spare(warm: bool, tmp_path: Path) -> None:
    def run(argv: list[str], **kw: object) -> ProcessResult:
        before = supervisors()
        res = run_process(argv, cwd=tmp_path, **kw)  # type: ignore[arg-type]
        if warm:  # the spare seen before was the one used: it is gone, a new one waits
            assert before and not set(before) & set(supervisors())
            assert wait_for(lambda: bool(supervisors()) and waiting(supervisors()[0]), 30)
        return res

    if warm:
        ready_spare()
    timed = run(SLEEPER, timeout_s=0.5)
    assert (timed.exit, timed.returncode, timed.stderr) == (Exit.TIMEOUT, -signal.SIGKILL, "")
    assert timed.stdout == "x\n"
    killed = run([sys.executable, "-c", "import os; os.kill(os.getpid(), 15)"], timeout_s=30)
    assert (killed.exit, killed.returncode, killed.stderr) == (Exit.SIGNALLED, -15, "")
    nine = run([sys.executable, "-c", "import os; os.kill(os.getpid(), 9)"], timeout_s=30)
    assert (nine.exit, nine.returncode, nine.stderr) == (Exit.SIGNALLED, -9, "")
    memout = run(HOG, timeout_s=30, memory_mb=300)
    assert memout.exit is Exit.MEMOUT and "MemoryError" in memout.stderr
    with pytest.raises(ExternalToolError, match="executable not found"):
        run(["planhrc-no-such-program"], timeout_s=30)
    with pytest.raises(FileNotFoundError):
        run_process(["true"], cwd=tmp_path / "missing", timeout_s=30)


@pytest.mark.parametrize("warm", [False, True], ids=["fresh", "spare"])
def test_a_large_environment_and_bad_values(warm: bool, tmp_path: Path) -> None:
    if warm:
        ready_spare()
    env = {"PATH": os.environ["PATH"], **{f"BIG{i}": "x" * 50_000 for i in range(4)}}
    code = "import os; print(sum(len(v) for k, v in os.environ.items() if k.startswith('BIG')))"
    res = run_process([sys.executable, "-c", code], cwd=tmp_path, timeout_s=30, env=env)
    assert res.stdout == "200000\n"  # more than a pipe holds: the command still goes at once
    with pytest.raises(ValueError, match="null byte"):
        run_process(["echo", "a\0b"], cwd=tmp_path, timeout_s=30)
    with pytest.raises(ValueError, match="environment variable name"):
        run_process(["true"], cwd=tmp_path, timeout_s=30, env={"A=B": "c"})


def test_a_forked_child_forgets_its_parents_spare(tmp_path: Path) -> None:
    mine = ready_spare()
    out = tmp_path / "child.out"
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child reports through the file
        try:
            res = run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
            out.write_text(res.stdout)
        finally:
            os._exit(0)
    os.waitpid(pid, 0)
    assert out.read_text().strip() not in ("", str(mine))
    assert alive(mine) and waiting(mine)
    assert (
        run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30).stdout == f"{mine}\n"
    )


# --- planhrc as a process of its own: killed, or exiting --------------------------------------

HOLDER = """
import os, signal, sys, time
from pathlib import Path
from planhrc.planning.process import run_process
from planhrc.planning.signals import signals_as_exceptions
sys.path.insert(0, sys.argv[1])
from tests.test_spare import ready_spare
if sys.argv[3] == "blocked":  # a thread that blocks signals (a C library's): inherited masks
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGUSR1, signal.SIGTERM, signal.SIGHUP})
mine = ready_spare()
print(mine, flush=True)
if sys.argv[2] == "run":
    record, work = Path(sys.argv[4]), Path(sys.argv[5])
    try:
        with signals_as_exceptions():
            run_process([sys.executable, "-c", sys.argv[6], str(record)], cwd=work,
                        timeout_s=120, cleanup=work)
    except KeyboardInterrupt:
        sys.exit(143)
time.sleep(120)
"""

ESCAPER = """
import os, sys, time
from pathlib import Path
record = Path(sys.argv[1])
child = os.fork()
if child == 0:
    os.setsid()                 # leaves the group, as a daemonising planner would
    time.sleep(120)
    os._exit(0)
record.write_text(f"{os.getpid()} {child} {os.getppid()}\\n")
time.sleep(120)
"""


def _holder(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(Path(__file__).parent.parent), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _kill_all(pids: list[int]) -> None:
    for p in pids:
        with contextlib.suppress(ProcessLookupError):
            os.kill(p, signal.SIGKILL)


@pytest.mark.parametrize("mask", ["unblocked", "blocked"])
def test_a_waiting_spare_dies_with_a_killed_planhrc(mask: str) -> None:
    holder = _holder("wait", mask)
    try:
        assert holder.stdout is not None
        mine = int(holder.stdout.readline())
        assert alive(mine) and waiting(mine)
        holder.kill()
        holder.wait()
        assert wait_for(lambda: not alive(mine), 15)
    finally:
        holder.kill()
        holder.communicate()
        _kill_all([mine] if "mine" in locals() else [])


@pytest.mark.parametrize(
    ("sig", "mask"),
    [(signal.SIGKILL, "unblocked"), (signal.SIGKILL, "blocked"), (signal.SIGTERM, "unblocked")],
)
def test_a_program_on_a_spare_dies_with_planhrc(sig: int, mask: str, tmp_path: Path) -> None:
    record, work = tmp_path / "record", tmp_path / "work"
    work.mkdir()
    holder = _holder("run", mask, str(record), str(work), ESCAPER)
    pids: list[int] = []
    try:
        assert holder.stdout is not None
        mine = int(holder.stdout.readline())
        assert wait_for(lambda: record.exists() and record.read_text().endswith("\n"), 60)
        program, daemon, parent = (int(x) for x in record.read_text().split())
        pids = [mine, program, daemon]
        assert parent == mine  # the program runs under the spare
        holder.send_signal(sig)
        assert holder.wait(timeout=30) == (-sig if sig == signal.SIGKILL else 128 + sig)
        assert wait_for(lambda: not any(alive(p) for p in pids), 15), [p for p in pids if alive(p)]
        if sig == signal.SIGKILL:  # the supervisor removes the run's directory; else planhrc does
            assert wait_for(lambda: not work.exists(), 15)
    finally:
        holder.kill()
        holder.communicate()
        _kill_all(pids)


EXITER = """
import sys, threading, warnings
warnings.simplefilter("error")
from planhrc.planning.process import prestart, run_process
from pathlib import Path
prestart()
run_process([sys.executable, "-c", "pass"], cwd=Path("."), timeout_s=60)  # a spare follows it
started, hold = threading.Event(), threading.Event()
def keep() -> None:
    prestart()
    started.set()
    hold.wait()
threading.Thread(target=keep, daemon=True).start()   # a thread still alive at exit
started.wait()
ended = threading.Thread(target=prestart)            # a thread ended before exit
ended.start()
ended.join()
"""


def test_no_spare_outlives_the_interpreter(tmp_path: Path) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-X", "dev", "-c", EXITER], cwd=tmp_path, stderr=subprocess.PIPE, text=True
    )
    seen: set[int] = set()
    while proc.poll() is None:  # the spares while it runs
        seen.update(supervisors(proc.pid))
        time.sleep(0.005)
    _, err = proc.communicate()
    assert proc.returncode == 0 and err == ""  # no ResourceWarning, no traceback
    assert wait_for(lambda: not supervisors(proc.pid), 5), supervisors(proc.pid)
    assert not any(alive(p) for p in seen)
    assert list(tmp_path.iterdir()) == []


def test_plan_with_val_leaves_no_supervisor(tmp_path: Path) -> None:
    argv = ["plan", "--links", "3", "--orientations", "4", "--init", "0,270,90", "--goal", "0,0,90"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "planhrc.cli.main", *argv, "--json"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert '"valid": true' in out
    assert not supervisors(proc.pid)


def test_a_spare_that_cannot_start_changes_no_outcome(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A spare only saves time: when one cannot be started (no process or descriptor left), neither
    ``prestart`` nor the refill after a run raises, and the finished run's result stands."""
    real = spare.start
    calls: list[str] = []

    def fails_after_the_run() -> spare.Supervisor:
        calls.append("start")
        if len(calls) == 2:  # the run's own start (1) works; the spare after it (2) cannot
            raise OSError(24, "Too many open files")
        return real()

    monkeypatch.setattr(spare, "start", lambda: (_ for _ in ()).throw(OSError(11, "again")))
    prestart()  # keeps spares from now on, but none can start: no error
    assert supervisors() == []
    monkeypatch.setattr(spare, "start", fails_after_the_run)
    res = run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
    assert (res.exit, res.returncode, res.stderr) == (Exit.EXITED, 3, "to stderr\n")
    assert calls == ["start", "start"] and supervisors() == []
    monkeypatch.setattr(spare, "start", real)
    again = run_process([sys.executable, "-c", PPID], cwd=tmp_path, timeout_s=30)
    assert again.returncode == 3  # and the next run, with a spare again after it
    assert wait_for(lambda: len(supervisors()) == 1, 30)
