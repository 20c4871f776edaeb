"""External binaries run once, carefully: supervised, own session, timeout, group kill, capped logs."""

from __future__ import annotations

import contextlib
import errno
import math
import os
import resource
import selectors
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

from planhrc.errors import ExternalToolError, InvalidValueError
from planhrc.planning import spare

#: Every program planhrc runs carries a token of its own run in this variable: the supervisor
#: kills what carries it (a descendant that escaped the process group) when the run ends.
TOKEN_VARIABLE = "PLANHRC_RUN_TOKEN"


class Exit(StrEnum):
    """How a process ended."""

    EXITED = "exited"
    TIMEOUT = "timeout"
    MEMOUT = "memout"
    SIGNALLED = "signalled"


@dataclass(frozen=True)
class ProcessResult:
    """The outcome of one external run."""

    argv: tuple[str, ...]
    exit: Exit
    returncode: int | None
    stdout: str
    stderr: str
    wall_s: float
    cpu_s: float
    peak_mb: float | None = None  # the largest address space the program was seen to hold
    memory_mb: int | None = None  # the address-space limit it ran under

    @property
    def signal(self) -> int | None:
        """The signal that killed the program, if one did."""
        code = self.returncode
        return -code if self.exit is not Exit.EXITED and code is not None and code < 0 else None

    def describe_signal(self) -> str:
        """``signal 6 (SIGABRT) at 812 MB of the 4096 MB limit``: what killed it, and how near the
        memory limit it was."""
        number = self.signal or 0
        try:
            name = f" ({signal.Signals(number).name})"
        except ValueError:
            name = ""
        text = f"signal {number}{name}"
        if self.peak_mb is not None and self.memory_mb:
            text += f" at {self.peak_mb:.0f} MB of the {self.memory_mb} MB limit"
        return text

    @property
    def log(self) -> str:
        """Stdout and stderr together, for a result's log."""
        parts = [f"$ {' '.join(self.argv)}", self.stdout]
        if self.stderr.strip():
            parts += ["--- stderr ---", self.stderr]
        parts.append(f"--- {self.exit.value}, code {self.returncode}, {self.wall_s:.3f} s ---")
        return "\n".join(parts)


#: Signals a program dies of when an allocation fails (abort() on a NULL malloc, a C++
#: bad_alloc, a write through a NULL pointer): a memout when the program was at the limit.
ALLOCATION_SIGNALS = (signal.SIGABRT, signal.SIGSEGV, signal.SIGBUS)
#: "At the limit": within this share of the address-space limit (a planner allocates in chunks:
#: Madagascar 32 MB and more a horizon, so the last request that failed can be that far above).
AT_LIMIT_SHARE = 0.125

MAX_CAPTURE = 8 * 1024 * 1024  # bytes kept of each stream: its first and its last halves
GRACE_S = 5.0  # after a kill, how long the pipes may take to close


class _Capture:
    """A stream's bytes, capped: the head and the tail are kept, the middle counted."""

    def __init__(self, cap: int = MAX_CAPTURE) -> None:
        self.half = cap // 2
        self.head = bytearray()
        self.tail = bytearray()
        self.total = 0

    def add(self, data: bytes) -> None:
        self.total += len(data)
        room = self.half - len(self.head)
        if room > 0:
            self.head += data[:room]
            data = data[room:]
        if data:
            self.tail += data
            if len(self.tail) > 2 * self.half:
                del self.tail[: len(self.tail) - self.half]

    def text(self) -> str:
        tail = bytes(self.tail[-self.half :]) if self.half else b""
        dropped = self.total - len(self.head) - len(tail)
        middle = f"\n[... {dropped} bytes of output dropped ...]\n".encode() if dropped else b""
        return (bytes(self.head) + middle + tail).decode("utf-8", errors="replace")


def _cwd_error(cwd: Path, line: str) -> OSError:
    """The exception for a working directory the supervisor could not enter (``cwd ERRNO TEXT``),
    as ``subprocess.Popen`` raises it."""
    _, number, *words = [*line.split(" ", 2), ""]
    return OSError(
        int(number) if number.isdigit() else 0, " ".join(w for w in words if w), str(cwd)
    )


def _start_error(program: str, line: str) -> Exception:
    """The exception for a program the supervisor could not start (``error ERRNO TEXT``)."""
    _, number, *words = [*line.split(" ", 2), ""]
    code = int(number) if number.isdigit() else 0
    text = " ".join(w for w in words if w)
    if code == errno.ENOENT:
        return ExternalToolError(f"{program}: executable not found")
    if code in (errno.EACCES, errno.EPERM):
        return ExternalToolError(f"{program}: not executable ({text})")
    return OSError(code, text or "cannot start", program)


def run_process(
    argv: Sequence[str],
    *,
    cwd: Path,
    timeout_s: float,
    memory_mb: int | None = None,
    env: Mapping[str, str] | None = None,
    cleanup: Path | None = None,
) -> ProcessResult:
    """Run argv supervised, in its own session; on timeout or a signal kill all it started.

    ``cleanup`` is a directory the supervisor removes should planhrc die during the run. The
    run goes to the calling thread's spare supervisor when it has one (see :func:`prestart`).
    """
    if not (math.isfinite(timeout_s) and timeout_s > 0):
        raise InvalidValueError(f"timeout {timeout_s} s: must be a finite number of seconds > 0")
    if not argv:
        raise InvalidValueError("run_process: an empty argv names no program")
    token = os.urandom(12).hex()  # as secrets.token_hex, without its 10 ms of imports
    full_env = dict(os.environ if env is None else env)
    full_env[TOKEN_VARIABLE] = token
    command = _command(argv, cwd, full_env, f"{TOKEN_VARIABLE}={token}", memory_mb or 0, cleanup)
    start = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    run = None
    taken = spare.take()
    if taken is not None:  # a spare lost before it read the command started nothing: go afresh
        run = _supervised(taken, command, start + timeout_s, retry=True)
    if run is None:
        run = _supervised(spare.start(), command, start + timeout_s, retry=False)
    assert run is not None
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    spare.replenish()
    if run.cwd_error is not None:
        raise _cwd_error(cwd, run.cwd_error)
    if run.error is not None:
        raise _start_error(argv[0], run.error)
    wall = run.wall_s if run.wall_s is not None else time.perf_counter() - start
    cpu = run.cpu_s
    if cpu is None:
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    code = run.proc.returncode
    exit_kind = Exit.TIMEOUT if run.timed_out else Exit.EXITED
    if exit_kind is Exit.EXITED and code is not None and code < 0:
        exit_kind = Exit.SIGNALLED
    out, err = run.streams[0].text(), run.streams[1].text()
    if run.lost:
        err += "\n(output lost: a descendant kept the pipes open past the grace period)"
    peak = None if run.peak_kb is None else run.peak_kb / 1024
    if (
        exit_kind is not Exit.TIMEOUT
        and memory_mb is not None
        and (_looks_like_memout(code, out + err) or at_the_limit(code, peak, memory_mb))
    ):
        exit_kind = Exit.MEMOUT
    return ProcessResult(tuple(argv), exit_kind, code, out, err, wall, cpu, peak, memory_mb)


def at_the_limit(code: int | None, peak_mb: float | None, memory_mb: int) -> bool:
    """A program killed by SIGABRT, SIGSEGV or SIGBUS while it held nearly all the address
    space it may (a failed allocation, as MpC's abort at planhrc's 4 GB limit)."""
    if code is None or -code not in ALLOCATION_SIGNALS or peak_mb is None:
        return False
    return peak_mb >= memory_mb * (1 - AT_LIMIT_SHARE)


def prestart(keep: bool | None = None) -> None:
    """Start a spare supervisor for the calling thread's next run (and, with ``keep``, one after
    each run: see ``planning.spare.prestart``).

    A run then skips the supervisor's interpreter start; a caller that will validate or plan soon
    calls this first, so that the start overlaps its own work.
    """
    spare.prestart(keep)


def _supervised(
    supervisor: spare.Supervisor, command: bytes, deadline: float, retry: bool
) -> _Run | None:
    """One run on that supervisor; None (with ``retry``) if it was gone before reading it."""
    supervisor.send(command)  # if it is gone, the pipes below are closed: the run ends at once
    run = _Run(supervisor, deadline)
    try:
        run.collect()
    except BaseException:  # SIGTERM, SIGHUP, Ctrl-C (raised by planning.signals): stop the run
        run.stop()
        raise
    finally:
        run.finish()
    if retry and not run.accepted and not run.timed_out:
        return None
    return run


def _command(
    argv: Sequence[str],
    cwd: Path,
    env: Mapping[str, str],
    marker: str,
    memory_mb: int,
    cleanup: Path | None,
) -> bytes:
    """The supervisor's command (see ``supervise.py``): NUL-separated, after its length."""
    program = [os.fsencode(a) for a in argv]
    entries = []
    for key, value in env.items():
        if not key or "=" in key:
            raise ValueError(f"illegal environment variable name: {key!r}")
        entries.append(os.fsencode(key) + b"=" + os.fsencode(value))
    where = os.fsencode(Path(cwd).absolute())
    head = [marker.encode(), b"%d" % memory_mb, os.fsencode(cleanup or ""), where]
    fields = [*head, b"%d" % len(program), *program, *entries]
    if any(b"\0" in f for f in fields):
        raise ValueError("embedded null byte")
    body = b"\0".join(fields)
    return b"%08d" % len(body) + body


class _Run:
    """Reads one supervised run's pipes until they close, within its deadline and a grace."""

    def __init__(self, supervisor: spare.Supervisor, deadline: float) -> None:
        self.supervisor = supervisor
        self.proc = supervisor.proc
        self.status = supervisor.status
        self.deadline = deadline
        self.streams = (_Capture(), _Capture())
        self.status_text = b""
        self.accepted = False
        self.group: int | None = None
        self.error: str | None = None
        self.cwd_error: str | None = None
        self.cpu_s: float | None = None
        self.wall_s: float | None = None
        self.peak_kb: int | None = None
        self.timed_out = False
        self.lost = False

    def _on_status(self, data: bytes) -> None:
        self.status_text += data
        for line in self.status_text.decode(errors="replace").splitlines():
            word, _, rest = line.partition(" ")
            if word == "go":  # the supervisor has read the command
                self.accepted = True
            elif word == "pid" and rest.isdigit():
                self.group = int(rest)
            elif word == "error":
                self.error = line
            elif word == "cwd":
                self.cwd_error = line
            elif word == "rusage":  # the program's own CPU and wall time, without ours
                user, system, wall, peak = ([*rest.split(), "", "", "", ""])[:4]
                with contextlib.suppress(ValueError):
                    self.cpu_s = float(user) + float(system)
                    self.wall_s = float(wall)
                if peak.isdigit():
                    self.peak_kb = int(peak)

    def collect(self) -> None:
        """Read stdout, stderr and the status pipe until all close; kill at the deadline."""
        assert self.proc.stdout is not None and self.proc.stderr is not None
        fds = {self.proc.stdout.fileno(): 0, self.proc.stderr.fileno(): 1, self.status: 2}
        with selectors.DefaultSelector() as sel:
            for fd in fds:
                sel.register(fd, selectors.EVENT_READ)
            grace_end: float | None = None
            while sel.get_map():
                now = time.perf_counter()
                if grace_end is None and now >= self.deadline:
                    self.timed_out = True
                    self.kill()
                    grace_end = now + GRACE_S
                if grace_end is not None and now >= grace_end:
                    self.lost = True
                    return
                wait = (grace_end if grace_end is not None else self.deadline) - now
                for key, _ in sel.select(timeout=max(wait, 0.0)):
                    data = os.read(int(key.fd), 65536)
                    if not data:
                        sel.unregister(key.fd)
                    elif fds[int(key.fd)] == 2:
                        self._on_status(data)
                    else:
                        self.streams[fds[int(key.fd)]].add(data)

    def kill(self) -> None:
        """SIGKILL the program's group; the supervisor then kills what escaped it."""
        if self.group is not None:
            _kill_group(self.group)
        elif self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)

    def stop(self) -> None:
        """Kill the program now, and tell the supervisor to kill what escaped its group."""
        if self.proc.poll() is None:
            self.kill()
            self.proc.send_signal(signal.SIGTERM)

    def finish(self) -> None:
        """Reap the supervisor (killing it after a grace) and close the pipes."""
        if self.lost:
            self.stop()
        try:
            self.proc.wait(timeout=GRACE_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.supervisor.close()


def _kill_group(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)


def _looks_like_memout(code: int | None, text: str) -> bool:
    lowered = text.lower()
    return code in (-signal.SIGKILL, 137) or any(
        key in lowered for key in ("memoryerror", "bad_alloc", "out of memory", "cannot allocate")
    )
