"""Termination signals as exceptions, so every ``finally`` and ``with`` cleans up before exit.

SIGTERM and SIGHUP (what ``timeout``, systemd, docker and a closed terminal send) raise
:class:`SignalInterrupt` in the main thread, as SIGINT raises ``KeyboardInterrupt``: a running
external planner's group is then killed and its temporary directory removed on the way out.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

TERMINATING = (signal.SIGTERM, signal.SIGHUP)


class SignalInterrupt(KeyboardInterrupt):
    """A termination signal received by planhrc (a ``KeyboardInterrupt``, so cleanup runs)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by {signal.Signals(signum).name}")
        self.signum = signum

    @property
    def name(self) -> str:
        """``SIGTERM``."""
        return signal.Signals(self.signum).name


def signal_name(exc: BaseException) -> str:
    """The signal behind an interruption: ``SIGTERM``, ``SIGHUP``, or ``SIGINT`` for Ctrl-C."""
    return exc.name if isinstance(exc, SignalInterrupt) else "SIGINT"


def exit_code(exc: BaseException) -> int:
    """The shell's code for death by that signal: 128 + its number."""
    return 128 + (exc.signum if isinstance(exc, SignalInterrupt) else signal.SIGINT)


class _Handler:
    """Raises once; a second signal during cleanup is noted, not raised (cleanup is bounded)."""

    def __init__(self) -> None:
        self.raised = False

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self.raised:
            return
        self.raised = True
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise SignalInterrupt(signum)


@contextmanager
def signals_as_exceptions() -> Iterator[None]:
    """Within the block, SIGTERM/SIGHUP/SIGINT raise (once) in the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handler = _Handler()
    # a signal ignored on purpose (nohup, a background job's SIGINT) stays ignored
    wanted = [s for s in (*TERMINATING, signal.SIGINT) if signal.getsignal(s) != signal.SIG_IGN]
    previous = {s: signal.signal(s, handler) for s in wanted}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
