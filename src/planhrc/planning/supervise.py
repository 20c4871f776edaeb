"""The supervisor between planhrc and an external program, so that the program cannot outlive it.

``run_process`` starts this file (standard library only, ``python -I -S``) as its child; it starts
the program in a session of its own, under a memory limit, and waits. It is tied to planhrc by
``PR_SET_PDEATHSIG``: when planhrc dies, even by SIGKILL, the kernel sends it SIGUSR1 and it kills
the program's process group, every process that carries the run's token in its environment (a
planner that daemonised with ``setsid`` escapes the group, not its environment), and removes the
run's temporary directory. SIGTERM or SIGHUP (planhrc stopping the run, a closed terminal) kill
the same processes but keep the directory, which planhrc removes itself. (The kernel sends the
death signal when the *thread* that started the supervisor ends; planhrc's run_process blocks
that thread until the supervisor exits, so it ends early only when planhrc dies.)

Protocol on the status descriptor: ``pid N`` once the program runs (or ``error ERRNO TEXT`` when it
cannot start), then ``rusage USER SYSTEM`` when it has ended. The supervisor exits with the
program's code, or dies by the program's signal, so the caller sees what the program did.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import resource
import signal
import sys
import time
from types import FrameType

PR_SET_PDEATHSIG = 1
TOKEN_VARIABLE = "PLANHRC_RUN_TOKEN"


class _Stop(Exception):
    """A stop request arrived (its signal number)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def set_parent_death_signal(signum: int) -> bool:
    """Ask the kernel to send ``signum`` when our parent dies (Linux ``prctl``); False elsewhere."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(PR_SET_PDEATHSIG, signum, 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def token_holders(token: str) -> list[int]:
    """Processes (other than this one) whose environment carries the run's token."""
    needle = f"{TOKEN_VARIABLE}={token}".encode() + b"\0"
    me = os.getpid()
    found = []
    try:
        entries = os.listdir("/proc")
    except OSError:
        return []
    for entry in entries:
        if not entry.isdigit() or int(entry) == me:
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as fh:
                if needle in fh.read() + b"\0":
                    found.append(int(entry))
        except OSError:  # gone, or not ours
            continue
    return found


def kill_all(group: int | None, token: str) -> None:
    """SIGKILL the program's process group and every process carrying the token."""
    if group is not None:
        with contextlib.suppress(OSError):
            os.killpg(group, signal.SIGKILL)
    for _ in range(10):  # a process may fork while we look: look again until none is left
        pids = token_holders(token)
        if not pids:
            return
        for pid in pids:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


STOPS = (signal.SIGUSR1, signal.SIGTERM, signal.SIGHUP)


def _exec_child(program: list[str], memory_mb: int, status: int, errors: int) -> None:
    """In the forked child: own session, memory limit, death signal, then exec (never returns)."""
    try:
        for s in (*STOPS, signal.SIGINT):
            signal.signal(s, signal.SIG_DFL)
        os.close(status)
        os.setsid()
        if memory_mb > 0:
            limit = memory_mb * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        set_parent_death_signal(signal.SIGKILL)  # if the supervisor itself is killed
        os.execvp(program[0], program)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.write(errors, f"{exc.errno or 0} {exc.strerror or exc}".encode())
    finally:
        os._exit(127)


def spawn(program: list[str], memory_mb: int, status: int) -> int:
    """Start the program; its pid, or OSError (with the errno the exec failed with)."""
    read_end, write_end = os.pipe()  # close-on-exec: EOF at once when the exec succeeds
    pid = os.fork()
    if pid == 0:
        os.close(read_end)
        _exec_child(program, memory_mb, status, write_end)
    os.close(write_end)
    try:
        failure = os.read(read_end, 4096).decode(errors="replace")
    finally:
        os.close(read_end)
    if failure:
        os.waitpid(pid, 0)
        number, _, text = failure.partition(" ")
        raise OSError(int(number) if number.isdigit() else 0, text)
    return pid


def _report(fd: int, line: str) -> None:
    with contextlib.suppress(OSError):
        os.write(fd, (line + "\n").encode())


def supervise(argv: list[str]) -> int:
    """``--parent PID --token T --status FD --memory MB --cleanup DIR -- PROGRAM ARGS...``."""
    split = argv.index("--")
    opts = dict(zip(argv[:split:2], argv[1:split:2], strict=True))
    program = argv[split + 1 :]
    parent, token, status = int(opts["--parent"]), opts["--token"], int(opts["--status"])
    memory, cleanup = int(opts.get("--memory", "0")), opts.get("--cleanup", "")

    def stop(signum: int, frame: FrameType | None) -> None:
        # once: the death signal may come again (it follows the parent thread by thread as a
        # multi-threaded planhrc dies), and a second raise would cut the cleanup short
        for s in STOPS:
            signal.signal(s, signal.SIG_IGN)
        raise _Stop(signum)

    for s in STOPS:
        signal.signal(s, stop)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is planhrc's to handle
    child: int | None = None
    rc = 0
    try:
        set_parent_death_signal(signal.SIGUSR1)
        if os.getppid() != parent:  # planhrc died before the death signal was armed
            raise _Stop(signal.SIGUSR1)
        start = time.perf_counter()
        try:
            child = spawn(program, memory, status)
        except OSError as exc:
            _report(status, f"error {exc.errno or 0} {exc.strerror or exc}")
            return 127
        _report(status, f"pid {child}")
        _, code, usage = os.wait4(child, 0)
        wall = time.perf_counter() - start
        rc = os.waitstatus_to_exitcode(code)
        kill_all(child, token)  # descendants left behind, in the group or escaped from it
        _report(status, f"rusage {usage.ru_utime:.6f} {usage.ru_stime:.6f} {wall:.6f}")
    except _Stop as request:
        kill_all(child, token)
        if child is not None:
            with contextlib.suppress(ChildProcessError):
                os.waitpid(child, 0)
        if (request.signum == signal.SIGUSR1 or os.getppid() != parent) and cleanup:
            import shutil

            shutil.rmtree(cleanup, ignore_errors=True)
        return 128 + request.signum
    if rc < 0:  # die the program's death, without a core file
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        for s in STOPS:
            signal.signal(s, signal.SIG_DFL)
        signal.signal(-rc, signal.SIG_DFL)
        os.kill(os.getpid(), -rc)
    return rc


if __name__ == "__main__":
    sys.exit(supervise(sys.argv[1:]))
