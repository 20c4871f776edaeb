"""One writer per store: an advisory lock held while a run or a knowledge base is being written."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from planhrc.errors import PlanhrcError


class StoreBusyError(PlanhrcError, RuntimeError):
    """Another planhrc process is writing the same store."""


@contextmanager
def exclusive(path: Path, what: str) -> Iterator[int]:
    """Hold an exclusive lock on ``path`` (created empty when missing); refuse when it is held.

    The lock is ``flock``: it ends with the process, so a killed writer never leaves it behind.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise StoreBusyError(
                f"{what} {path} is being written by another planhrc process; "
                "wait for it to finish or choose another file"
            ) from None
        yield fd
    finally:
        os.close(fd)
