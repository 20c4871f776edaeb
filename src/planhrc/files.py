"""Input files read safely: regular files only, never blocking, size-capped, decoding errors named."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from planhrc.errors import InvalidValueError

DEFAULT_LIMIT = 16 * 1024 * 1024  # 16 MiB: far above any PDDL, scenario or plan planhrc reads


class InputFileError(InvalidValueError):
    """An input file that cannot be read: missing, not a regular file, too large, not text."""


def _size(n: int) -> str:
    return f"{n / 1048576:.1f} MiB" if n >= 1048576 else f"{n} bytes"


def read_input_bytes(path: str | Path, what: str = "input", limit: int = DEFAULT_LIMIT) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; FIFOs and devices are refused."""
    p = Path(path)
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; we refuse it just after.
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputFileError(f"{p}: no such {what} file") from None
    except IsADirectoryError:
        raise InputFileError(f"{what} file {p}: is a directory; give a file") from None
    except OSError as exc:
        raise InputFileError(f"{what} file {p}: cannot open ({exc.strerror or exc})") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise InputFileError(f"{what} file {p}: is a directory; give a file")
        if not stat.S_ISREG(info.st_mode):
            kind = "a FIFO" if stat.S_ISFIFO(info.st_mode) else "a device or socket"
            raise InputFileError(f"{what} file {p}: is {kind}, not a regular file")
        if info.st_size > limit:
            raise InputFileError(
                f"{what} file {p}: {_size(info.st_size)} is larger than the {_size(limit)} allowed"
            )
        chunks: list[bytes] = []
        total = 0
        while True:  # the file may grow while we read: never read past the limit
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise InputFileError(
                    f"{what} file {p}: grew past the {_size(limit)} allowed while being read"
                )
        return b"".join(chunks)
    except OSError as exc:
        raise InputFileError(f"{what} file {p}: cannot read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)


def decode_text(data: bytes, source: str) -> str:
    """UTF-8 text (a BOM allowed); an invalid byte is reported with its line and column."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        byte = data[exc.start : exc.start + 1].hex()
        raise InputFileError(
            f"{source}: not UTF-8 text (byte 0x{byte} at line {line}, column {col}); "
            "save it as UTF-8"
        ) from None


def read_input_text(path: str | Path, what: str = "input", limit: int = DEFAULT_LIMIT) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes (see ``read_input_bytes``)."""
    return decode_text(read_input_bytes(path, what, limit), f"{what} file {path}")
