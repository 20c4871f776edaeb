"""The project's exception hierarchy: one root, subclasses that also inherit the matching builtin."""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator

MAX_MESSAGE = 400  # characters of an error line; a longer one is cut (a value may be huge)


class PlanhrcError(Exception):
    """Root of every error planhrc raises on misuse or bad input."""


class InvalidValueError(PlanhrcError, ValueError):
    """A value that cannot be built: an angle outside O, a joint out of range, a bad option."""


class OrientationError(InvalidValueError):
    """An angle that is not in the orientation set (or outside a joint's limits)."""


class PDDLError(PlanhrcError, ValueError):
    """A PDDL file or plan that cannot be read or does not fit the model."""


class UnsupportedError(PlanhrcError, ValueError):
    """A combination of options that a component does not support."""


class PlannerError(PlanhrcError, RuntimeError):
    """A planner backend that cannot be used (unknown, not installed)."""


class ExternalToolError(PlanhrcError, RuntimeError):
    """An external binary that is missing or could not be run."""


class DeprecatedInputWarning(FutureWarning):
    """An old form of a file's key, still read: the one-line message says what to write instead
    (a FutureWarning, so that users of the command line see it, not only developers)."""


@contextlib.contextmanager
def deprecations_held() -> Iterator[None]:
    """Deprecation warnings of an input file held back until it has been read: a file that is
    also wrong shows its error alone (one line); a good one, its warnings. Other warnings pass."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DeprecatedInputWarning)
        try:
            yield
        except BaseException:
            _replay([w for w in caught if not issubclass(w.category, DeprecatedInputWarning)])
            raise
    _replay(caught)


def _replay(caught: list[warnings.WarningMessage]) -> None:
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)


def shorten(message: str, limit: int = MAX_MESSAGE) -> str:
    """One line of at most ``limit`` characters (newlines folded, the middle elided)."""
    line = " ".join(message.split())
    if len(line) <= limit:
        return line
    keep = limit - 5
    return f"{line[: keep - keep // 4]} ... {line[-(keep // 4) :]}"
