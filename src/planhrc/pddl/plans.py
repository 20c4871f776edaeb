"""IPC plan files: ``(a x y)`` lines, ``0: (a x y) [1]``, ``; cost`` comments, any case."""

from __future__ import annotations

import re
from collections.abc import Iterable

from planhrc.errors import PDDLError
from planhrc.pddl.actions import GroundAction

_STEP = re.compile(
    r"^\s*(?:\d+(?:\.\d+)?\s*:\s*)?\(\s*([^()\s]+)((?:\s+[^()\s]+)*)\s*\)\s*(?:\[[^\]]*\])?\s*$"
)


def parse_plan(text: str, source: str = "plan") -> tuple[GroundAction, ...]:
    """Ground actions of a plan; raises PDDLError naming the first bad line."""
    actions = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        m = _STEP.match(line)
        if m is None:
            raise PDDLError(
                f"{source}:{lineno}: {raw.strip()!r} is not a plan step; expected '(action arg ...)'"
                " optionally prefixed by 'time:' and followed by '[duration]'"
            )
        actions.append(GroundAction(m.group(1), tuple(m.group(2).split())))
    return tuple(actions)


def format_plan(actions: Iterable[GroundAction], cost: bool = True) -> str:
    """The plan in IPC format, one ``(a x y)`` per line and a ``; cost = N`` trailer."""
    lines = [str(a) for a in actions]
    if cost:
        lines.append(f"; cost = {len(lines)} (unit cost)")
    return "\n".join(lines) + "\n"
