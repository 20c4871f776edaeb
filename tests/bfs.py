"""Brute-force breadth-first search over relative configurations: the optimality oracle."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from planhrc.model.configuration import Configuration, Frame
from planhrc.model.rotation import Direction, MovingSide, Rotation, apply_rotation, can_apply
from planhrc.model.task import PlanningTask


def all_rotations(task: PlanningTask) -> list[Rotation]:
    """Every rotation the task's motion model admits."""
    out = []
    for k in sorted(task.moves.downstream):
        out += [Rotation(k, d) for d in Direction]
    for k in sorted(task.moves.upstream):
        out += [Rotation(k, d, MovingSide.UPSTREAM) for d in Direction]
    return out


def bfs_length(
    task: PlanningTask,
    step_ok: Callable[[Configuration, Rotation], bool] | None = None,
    limit: int | None = None,
) -> int | None:
    """The optimal plan length by exhaustive search, or None when the goal is unreachable
    (or ``limit`` configurations were seen); ``step_ok`` may forbid steps (e.g. contacts)."""
    start = task.initial.to(Frame.RELATIVE)
    moves = all_rotations(task)
    seen = {start.indices}
    queue: deque[tuple[Configuration, int]] = deque([(start, 0)])
    while queue and (limit is None or len(seen) < limit):
        c, d = queue.popleft()
        if task.goal.satisfied_by(c):
            return d
        for r in moves:
            if not can_apply(c, r):
                continue
            nxt = apply_rotation(c, r)
            if nxt.indices not in seen and (step_ok is None or step_ok(c, r)):
                seen.add(nxt.indices)
                queue.append((nxt, d + 1))
    return None
