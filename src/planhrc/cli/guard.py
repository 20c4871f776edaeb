"""The one place where a command's failure becomes one line on stderr and an exit code.

2: bad usage or input (the line names the item and what would be valid); 1: the command ran but
failed (no plan, goal not reached: the command returns it); 128 + N: killed by signal N after
cleaning up; 70: an unexpected internal error (one line; ``--debug`` shows the traceback).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from planhrc.cli.paths import check_outputs, command_path
from planhrc.cli.ranges import check_ranges
from planhrc.errors import PlanhrcError, shorten
from planhrc.planning.signals import exit_code, signal_name, signals_as_exceptions

USAGE, INTERNAL = 2, 70
DEBUG_HINT = "run with --debug for the traceback"


def _say(prefix: str, message: str) -> None:
    sys.stderr.write(shorten(f"{prefix}: {message}") + "\n")
    sys.stderr.flush()


def _os_error(exc: OSError) -> str:
    what = exc.strerror or type(exc).__name__
    if exc.filename is not None:
        return f"{exc.filename}: {what}"
    return f"{what}: {exc}"


def _foreign(exc: BaseException) -> str | None:
    """The message of a third-party error that bad input causes (OpenCV, SQLite), else None."""
    sqlite3 = sys.modules.get("sqlite3")  # not imported: no SQLite error can have happened
    if sqlite3 is not None and isinstance(exc, sqlite3.DatabaseError):
        return f"not a usable planhrc knowledge base (SQLite: {exc})"
    if type(exc).__module__ == "cv2":
        return f"OpenCV refused the input: {str(exc).strip().splitlines()[-1:] or exc}"
    return None


def run_guarded(args: argparse.Namespace, handler: Callable[[], int], debug: bool = False) -> int:
    """Check the outputs and numbers, run the handler, and map whatever happens to an exit code."""
    prefix = f"planhrc {command_path(args)}"
    try:
        with signals_as_exceptions():
            check_ranges(args)
            check_outputs(args)
            return handler()
    except KeyboardInterrupt as exc:  # SIGINT, SIGTERM, SIGHUP: cleanup already ran
        _say(prefix, f"interrupted by {signal_name(exc)}")
        return exit_code(exc)
    except PlanhrcError as exc:
        if debug:
            raise
        _say(f"{prefix}: error", str(exc))
        return USAGE
    except (OSError, UnicodeError, MemoryError) as exc:
        if debug:
            raise
        if isinstance(exc, OSError):
            message = _os_error(exc)
        elif isinstance(exc, MemoryError):
            message = "out of memory; try a smaller problem"
        else:
            message = f"{exc}"
        _say(f"{prefix}: error", message)
        return USAGE
    except Exception as exc:
        if debug:
            raise
        foreign = _foreign(exc)
        if foreign is not None:
            _say(f"{prefix}: error", foreign)
            return USAGE
        _say(
            f"{prefix}: internal error",
            f"{type(exc).__name__}: {shorten(str(exc), 200)} ({DEBUG_HINT})",
        )
        return INTERNAL
