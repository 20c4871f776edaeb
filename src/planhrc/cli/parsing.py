"""Argument parsing that fails with one line and exit code 2."""

from __future__ import annotations

import argparse
import re
import sys
from typing import Any, NoReturn

from planhrc.errors import InvalidValueError, shorten
from planhrc.model.articulated import DEFAULT_LENGTH, DEFAULT_WIDTH
from planhrc.model.configuration import MAX_ITEM, MAX_VALUES, split_values

# A value that starts with "-" and a digit is a value, not an option: -90,270,180 and -90:90.
_NEGATIVE_VALUE = re.compile(r"^-\.?\d[\w.,:+\-*=]*$")


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but an error is one line naming the problem (no usage dump), exit 2."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_VALUE

    def error(self, message: str) -> NoReturn:
        """Print ``planhrc <cmd>: error: ...`` and exit 2."""
        sys.stderr.write(shorten(f"{self.prog}: error: {message}") + "\n")
        raise SystemExit(2)


def csv_values(text: str) -> list[str]:
    """``0,90,*`` → ["0", "90", "*"] (empty, overlong and too many items rejected)."""
    try:
        return split_values(text)
    except InvalidValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def int_range(text: str) -> list[int]:
    """``4..20`` or ``4,6,8`` or ``7`` (small non-negative integers, at least one)."""
    if len(text) > MAX_ITEM * 4 or text.count(",") >= MAX_VALUES:
        raise argparse.ArgumentTypeError(f"{text[:40]!r}... is too long for N, N..M or N,M,...")
    try:
        if ".." in text:
            a, b = (int(t) for t in text.split("..", 1))
            if b < a:
                raise argparse.ArgumentTypeError(f"{text!r}: the range is empty; write LOW..HIGH")
            if b - a >= MAX_VALUES:
                raise argparse.ArgumentTypeError(f"{text!r}: more than {MAX_VALUES} values")
            return list(range(a, b + 1))
        return [int(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not N, N..M or N,M,...") from None


def add_geometry_options(p: ArgumentParser) -> None:
    """The physical model's options (docs/spec.md §8) of the commands that plan for an object."""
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
