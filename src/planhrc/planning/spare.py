"""Supervisors started ahead of need: a warm spare for each thread that asks for one.

A supervisor (``planning/supervise.py``) spends an interpreter start and its imports (tens of
milliseconds) before it can run anything. A *spare* is one started ahead: it has done that start
and waits on its command pipe. :func:`prestart` asks for one for the calling thread; the thread's
next run takes it, and after each run :func:`replenish` starts the next if the thread keeps one
(a fork and an exec in the calling thread; the interpreter's start goes on beside planhrc).

A spare is tied to the thread that started it, since the kernel's parent-death signal follows
that thread: only that thread gives it a run, while it blocks until the run is over. A spare
whose thread has ended (dead of the signal, or still waiting) is retired by the next call here.
A spare never outlives planhrc: it dies with it (the death signal, and the end of file on its
command pipe), and at interpreter exit every idle spare is killed and reaped (an idle one has
started nothing). A child forked from planhrc forgets its parent's spares.
"""

from __future__ import annotations

import atexit
import contextlib
import fcntl
import os
import subprocess
import sys
import threading
from pathlib import Path

SUPERVISOR = Path(__file__).with_name("supervise.py")


class Supervisor:
    """A started supervisor awaiting its one run: its process and planhrc's ends of its pipes."""

    def __init__(self, proc: subprocess.Popen[bytes], command: int, status: int) -> None:
        self.proc = proc
        self.command = command
        self.status = status

    def send(self, message: bytes) -> bool:
        """Write the run's command (then close the pipe); False if the supervisor is gone."""
        try:
            if len(message) > 65536:  # a pipe's default capacity: make room, so it goes at once
                with contextlib.suppress(OSError):
                    fcntl.fcntl(self.command, fcntl.F_SETPIPE_SZ, len(message))
            view = memoryview(message)
            while view:
                view = view[os.write(self.command, view) :]
        except BrokenPipeError:
            return False
        finally:
            self._close_command()
        return True

    def _close_command(self) -> None:
        if self.command >= 0:
            os.close(self.command)
            self.command = -1

    def close(self) -> None:
        """Close planhrc's ends of the pipes (after the supervisor has been reaped)."""
        self._close_command()
        for pipe in (self.proc.stdout, self.proc.stderr):
            if pipe is not None:
                pipe.close()
        if self.status >= 0:
            os.close(self.status)
            self.status = -1

    def discard(self) -> None:
        """Kill an idle supervisor (it has started nothing), reap it and close its pipes."""
        self._close_command()
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self.close()


def start() -> Supervisor:
    """A new supervisor, started from (and tied to) the calling thread, waiting for its command."""
    status_r, status_w = os.pipe()
    command_r, command_w = os.pipe()
    try:
        proc = subprocess.Popen(
            [sys.executable, "-I", "-S", "-B", str(SUPERVISOR), "--parent", str(os.getpid()),
             "--status", str(status_w), "--command", str(command_r)],
            cwd="/", stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            pass_fds=(status_w, command_r),
        )  # fmt: skip
    except BaseException:
        os.close(status_r)
        os.close(command_w)
        raise
    finally:
        os.close(status_w)
        os.close(command_r)
    return Supervisor(proc, command_w, status_r)


class _Slot:
    """A thread that asked for spares: its idle spare, and whether it wants one after each run."""

    def __init__(self, keep: bool) -> None:
        self.spare: Supervisor | None = None
        self.keep = keep


_lock = threading.Lock()
_slots: dict[threading.Thread, _Slot] = {}
_closed = False  # set at interpreter exit: no more spares
_inherited: list[Supervisor] = []  # a forked child's copies of its parent's spares: never used


def take() -> Supervisor | None:
    """The calling thread's spare if it has a live one (it is then no longer a spare)."""
    with _lock:
        slot = _slots.get(threading.current_thread())
        if slot is None or slot.spare is None:
            return None
        spare, slot.spare = slot.spare, None
    if spare.proc.poll() is not None:  # killed by someone: reap it, start afresh
        spare.discard()
        return None
    return spare


def prestart(keep: bool | None = None) -> None:
    """Have a spare supervisor ready for the calling thread's next run.

    ``keep``: whether the thread also gets a new spare after each run (a loop that validates
    every decision) or not (a command that runs VAL once); None keeps the thread's earlier
    choice, and is True for a thread that has not chosen.
    """
    with _lock:
        slot = _slots.setdefault(threading.current_thread(), _Slot(keep is not False))
        if keep is not None:
            slot.keep = keep
    _sweep()
    _fill(want_keep=False)


def release() -> None:
    """The calling thread keeps no spare any more: its idle one, if any, is retired."""
    with _lock:
        slot = _slots.pop(threading.current_thread(), None)
    if slot is not None and slot.spare is not None:
        slot.spare.discard()


def replenish() -> None:
    """After a run: start the calling thread's next spare if it keeps one (and retire the spares
    of threads that have ended)."""
    _sweep()
    _fill(want_keep=True)


def _fill(want_keep: bool) -> None:
    """Start a spare for the calling thread if it has a slot (that keeps spares) but no spare."""
    thread = threading.current_thread()

    def empty() -> bool:
        slot = _slots.get(thread)
        return (
            not _closed and slot is not None and slot.spare is None and (slot.keep or not want_keep)
        )

    with _lock:
        if not empty():
            return
    try:
        spare = start()
    except OSError:  # no process or descriptor to spare now: a spare only saves time, so the run
        return  # (or the one just finished) goes on, and a run without one starts its own
    with _lock:
        if empty():
            _slots[thread].spare = spare
            return
    spare.discard()


def _sweep() -> None:
    """Retire the spares of threads that have ended."""
    with _lock:
        ended = [t for t in _slots if not t.is_alive()]
        idle = [s.spare for s in (_slots.pop(t) for t in ended) if s.spare is not None]
    for spare in idle:
        spare.discard()


def _retire_all() -> None:
    """At interpreter exit: kill and reap every idle spare; start none after."""
    global _closed
    with _lock:
        _closed = True
        idle = [s.spare for s in _slots.values() if s.spare is not None]
        _slots.clear()
    for spare in idle:
        spare.discard()


def _forget_in_child() -> None:
    """In a forked child: the spares are the parent's (its children, tied to its threads)."""
    global _lock
    _lock = threading.Lock()
    for slot in _slots.values():
        if slot.spare is not None:
            slot.spare._close_command()
            _inherited.append(slot.spare)  # kept, so that no finaliser of the child touches it
    _slots.clear()


atexit.register(_retire_all)
os.register_at_fork(after_in_child=_forget_in_child)
