"""Output paths checked before any work: a directory where one is written, a file where a file is."""

from __future__ import annotations

import argparse
import os
import stat
from enum import Enum
from pathlib import Path

from planhrc.errors import InvalidValueError


class Kind(Enum):
    """What an output option names."""

    DIR = "directory"
    FILE = "file"


IMAGES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
CHARTS = (".png", ".svg", ".pdf")
# (command path, dest) → what the option names and the file suffixes it may have.
OUTPUTS: dict[tuple[str, str], tuple[Kind, tuple[str, ...]]] = {
    ("plan", "out"): (Kind.DIR, ()),
    ("plan", "picture"): (Kind.FILE, (".png", ".svg")),
    ("solve", "out"): (Kind.DIR, ()),
    ("run", "out"): (Kind.DIR, ()),
    ("run", "db"): (Kind.FILE, ()),
    ("demo", "out"): (Kind.DIR, ()),
    ("soak", "out"): (Kind.FILE, ()),
    ("bench", "csv"): (Kind.FILE, (".csv",)),
    ("bench", "plots"): (Kind.DIR, ()),
    ("bench", "markdown"): (Kind.FILE, ()),
    ("bench report", "out"): (Kind.DIR, ()),
    ("perceive-render", "out"): (Kind.FILE, IMAGES),
    ("perceive-bench", "csv"): (Kind.FILE, (".csv",)),
    ("perceive-bench", "chart"): (Kind.FILE, CHARTS),
    ("ontology plan", "db"): (Kind.FILE, ()),
    ("ontology bench", "db"): (Kind.FILE, ()),
    ("ontology export", "out"): (Kind.FILE, ()),
    ("ros run", "trace"): (Kind.FILE, ()),
}


def command_path(args: argparse.Namespace) -> str:
    """``plan``, ``ontology export``, ``ros run``: the subcommand and its own subcommand."""
    command = str(getattr(args, "command", ""))
    inner = getattr(args, f"{command.replace('-', '_')}_command", None)
    return f"{command} {inner}" if inner else command


def _writable_dir(path: Path, option: str) -> None:
    """The nearest existing ancestor must be a writable directory (the rest is created)."""
    probe = path
    while not os.path.lexists(probe):
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise InvalidValueError(f"{option} {path}: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InvalidValueError(f"{option} {path}: directory {probe} is not writable")


def check_output_dir(path: Path, option: str) -> None:
    """A directory that exists and is writable, or that can be created."""
    if os.path.lexists(path) and not path.is_dir():
        raise InvalidValueError(f"{option} {path}: exists and is not a directory; give a directory")
    _writable_dir(path, option)


def check_output_file(path: Path, option: str, suffixes: tuple[str, ...] = ()) -> None:
    """A writable regular file (or one that can be created) with one of the given suffixes."""
    if suffixes and path.suffix.lower() not in suffixes:
        raise InvalidValueError(
            f"{option} {path}: give a file name ending in {' or '.join(suffixes)}"
        )
    if os.path.lexists(path):
        try:
            mode = os.stat(path).st_mode
        except OSError as exc:
            raise InvalidValueError(f"{option} {path}: {exc.strerror}") from None
        if stat.S_ISDIR(mode):
            raise InvalidValueError(f"{option} {path}: is a directory; give a file name")
        if not stat.S_ISREG(mode):
            raise InvalidValueError(f"{option} {path}: is not a regular file")
        if not os.access(path, os.W_OK):
            raise InvalidValueError(f"{option} {path}: the file is not writable")
    _writable_dir(path.parent, option)


def check_outputs(args: argparse.Namespace) -> None:
    """Every output option of the parsed command line, before the command does anything."""
    where = command_path(args)
    for (command, dest), (kind, suffixes) in OUTPUTS.items():
        value = getattr(args, dest, None)
        if command != where or value is None:
            continue
        option = "OUT" if where == "ontology export" else f"--{dest}"
        path = Path(value)
        if kind is Kind.DIR:
            check_output_dir(path, option)
        else:
            check_output_file(path, option, suffixes)
