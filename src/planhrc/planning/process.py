"""External binaries run once, carefully: argv list, own session, timeout, group kill, logs kept."""

from __future__ import annotations

import contextlib
import os
import resource
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

from planhrc.errors import ExternalToolError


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

    @property
    def log(self) -> str:
        """Stdout and stderr together, for a result's log."""
        parts = [f"$ {' '.join(self.argv)}", self.stdout]
        if self.stderr.strip():
            parts += ["--- stderr ---", self.stderr]
        parts.append(f"--- {self.exit.value}, code {self.returncode}, {self.wall_s:.3f} s ---")
        return "\n".join(parts)


def _limit_memory(memory_mb: int | None) -> None:
    os.setsid()
    if memory_mb is not None:
        limit = memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def run_process(
    argv: Sequence[str],
    *,
    cwd: Path,
    timeout_s: float,
    memory_mb: int | None = None,
    env: Mapping[str, str] | None = None,
) -> ProcessResult:
    """Run argv in its own session; on timeout kill the whole process group."""
    start = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        proc = subprocess.Popen(
            list(argv),
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            errors="replace",
            env=dict(env) if env is not None else None,
            preexec_fn=lambda: _limit_memory(memory_mb),
        )
    except FileNotFoundError as exc:
        raise ExternalToolError(f"{argv[0]}: executable not found") from exc
    except PermissionError as exc:
        raise ExternalToolError(f"{argv[0]}: not executable ({exc.strerror})") from exc
    exit_kind = Exit.EXITED
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        exit_kind = Exit.TIMEOUT
        _kill_group(proc.pid)
        try:
            out, err = proc.communicate(timeout=5.0)
        except subprocess.TimeoutExpired:
            # A descendant that left our session still holds the pipes: stop reading them.
            for pipe in (proc.stdout, proc.stderr):
                if pipe is not None:
                    pipe.close()
            proc.wait()
            out, err = (
                "",
                "(output lost: a descendant outside the process group kept the pipes open)",
            )
    finally:
        if proc.poll() is None:
            _kill_group(proc.pid)
            proc.wait()
    _kill_group(proc.pid)  # any grandchild left behind in the session
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    code = proc.returncode
    if exit_kind is Exit.EXITED and code is not None and code < 0:
        exit_kind = Exit.SIGNALLED
    text = (out or "") + (err or "")
    if exit_kind is not Exit.TIMEOUT and memory_mb is not None and _looks_like_memout(code, text):
        exit_kind = Exit.MEMOUT
    return ProcessResult(tuple(argv), exit_kind, code, out or "", err or "", wall, cpu)


def _kill_group(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)


def _looks_like_memout(code: int | None, text: str) -> bool:
    lowered = text.lower()
    return code in (-signal.SIGKILL, 137) or any(
        key in lowered for key in ("memoryerror", "bad_alloc", "out of memory", "cannot allocate")
    )
