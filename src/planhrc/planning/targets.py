"""What the exact planner solves for: the goal as per-joint or per-group targets, and step counts.

Shared by the planner's front (:mod:`planhrc.planning.exact`) and its dynamic programmes
(:mod:`planhrc.planning.coupled`, :mod:`planhrc.planning.units`), which import it; it imports
none of them.
"""

from __future__ import annotations

from dataclasses import dataclass

from planhrc.model.configuration import Frame
from planhrc.model.orientations import JointRange
from planhrc.model.task import PlanningTask

BIG = 1 << 40  # an unbounded end of a span of step totals (a circular joint's)


@dataclass(frozen=True)
class Targets:
    """The goal as the planner sees it: relative targets per joint, or absolute groups.

    An absolute partial goal splits the joints into groups, each ending at a specified link:
    group_of[k-1] is jk's group (−1: after the last specified link), group_start its first joint,
    group_target the sum of final relative angles it needs (θa is the prefix sum of θr).
    """

    relative: tuple[int | None, ...]
    group_of: tuple[int, ...]
    group_start: tuple[int, ...]
    group_target: tuple[int, ...]

    @property
    def absolute(self) -> bool:
        """True when the goal constrains sums of relative angles (absolute groups)."""
        return bool(self.group_start)

    @classmethod
    def of(cls, task: PlanningTask) -> Targets:
        """The targets of a task's goal (a full goal is stated in relative angles)."""
        n, m = task.object.n, task.object.orientations.size
        goal = task.goal.to(Frame.RELATIVE) if task.goal.is_full else task.goal
        if goal.frame is not Frame.ABSOLUTE:
            return cls(tuple(goal.targets), (-1,) * n, (), ())
        group_of = [-1] * n
        start: list[int] = []
        target: list[int] = []
        prev_link, prev_val = 0, 0
        for link, t in enumerate(goal.targets, start=1):
            if t is None:
                continue
            for k in range(prev_link + 1, link + 1):
                group_of[k - 1] = len(start)
            start.append(prev_link + 1)
            target.append((t - prev_val) % m)
            prev_link, prev_val = link, t
        return cls((None,) * n, tuple(group_of), tuple(start), tuple(target))


def signed_min(delta: int, m: int) -> int:
    """The representative of delta mod m with the smallest magnitude (ties: clockwise)."""
    r = delta % m
    return r if r <= m // 2 else r - m


def own_steps(rng: JointRange, current: int, target: int | None, may: bool, m: int) -> int | None:
    """The fewest signed steps taking one uncoupled joint to its target (0 if free), or None."""
    if target is None:
        return 0
    if not rng.contains(target):
        return None
    if rng.circular:
        d = signed_min(target - current, m)
    else:
        d = rng.position(target) - rng.position(current)
    return d if (d == 0 or may) else None


class Deadline(Exception):
    """Raised inside the dynamic programme when its time is up (caught by :func:`plan_exact`)."""


def is_arc(rng: JointRange, m: int) -> bool:
    """True when a bounded range is an arc of the ring O: position x is (first + x) mod |O|."""
    return not rng.circular and all(
        p == (rng.positions[0] + x) % m for x, p in enumerate(rng.positions)
    )


def base_steps(
    task: PlanningTask,
    c1: int,
    g: int,
    s: int,
    targets: Targets,
) -> int | None:
    """The fewest d_1 steps that satisfy the base's constraint from θr_1 = c1 (an index, read
    once by the caller: the task's relative configuration is built anew on every read), or None."""
    obj, moves = task.object, task.moves
    m = obj.orientations.size
    rng = obj.ranges[0]
    may = 1 in moves.downstream
    target: int | None = targets.relative[0]
    if targets.group_of[0] >= 0:
        target = (targets.group_target[0] - g) % m
    if rng.circular:
        here = (c1 + s) % m
        if target is None:
            return 0
        d = signed_min(target - here, m)
        return d if (d == 0 or may) else None
    pos = rng.position(c1) + s
    if target is None:
        if 0 <= pos < rng.size:
            return 0
        if not may:
            return None
        return -pos if pos < 0 else (rng.size - 1) - pos
    if not rng.contains(target):
        return None
    d = rng.position(target) - pos
    return d if (d == 0 or may) else None
