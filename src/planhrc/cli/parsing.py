"""Argument parsing that fails with one line and exit code 2."""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from planhrc.model.articulated import DEFAULT_LENGTH, DEFAULT_WIDTH


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but an error is one line naming the problem (no usage dump), exit 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``planhrc <cmd>: error: ...`` and exit 2."""
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def csv_values(text: str) -> list[str]:
    """``0,90,*`` → ["0", "90", "*"] (empty items rejected)."""
    items = [t.strip() for t in text.split(",")]
    if any(not t for t in items):
        raise argparse.ArgumentTypeError(f"{text!r} has an empty value; write A1,A2,...,An")
    return items


def int_range(text: str) -> list[int]:
    """``4..20`` or ``4,6,8`` or ``7``."""
    try:
        if ".." in text:
            a, b = text.split("..", 1)
            return list(range(int(a), int(b) + 1))
        return [int(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not N, N..M or N,M,...") from None


def add_geometry_options(p: ArgumentParser) -> None:
    """The physical model's options (SPEC §8), shared by the commands that plan for an object."""
    g = p.add_argument_group("physical feasibility (default: plans free of contacts)")
    g.add_argument(
        "--link-length", type=float, default=DEFAULT_LENGTH, help="metres (default 0.155)"
    )
    g.add_argument("--link-width", type=float, default=DEFAULT_WIDTH, help="metres (default 0.03)")
    g.add_argument(
        "--max-fold",
        type=float,
        help="largest |θr| of j2..jn in degrees (default: anything short of folding flat back)",
    )
    g.add_argument(
        "--ignore-collisions",
        action="store_true",
        help="the paper's abstract model: a configuration is only a vector of angles",
    )
