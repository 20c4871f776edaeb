"""The feasible search's ground: its space of configurations, plan checks, index arithmetic.

The outcome values live in :mod:`.outcome` and the walk of a plan in :mod:`.walk` (no numpy);
both are served from here too."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planhrc.model.configuration import Configuration
from planhrc.model.geometry import Feasibility
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.sweep import Array
from planhrc.model.task import PlanningTask
from planhrc.planning.feasible.motion import MotionTest, Shape
from planhrc.planning.feasible.outcome import NODE_LIMIT, FeasibleOutcome, SearchStatus, StepCheck
from planhrc.planning.feasible.walk import (
    check_plan,
    motions,
    motions_clear,
    next_indices,
    orientation_degrees,
    turn_degrees,
)

__all__ = [
    "NODE_LIMIT",
    "FeasibleOutcome",
    "Node",
    "SearchStatus",
    "Space",
    "Step",
    "StepCheck",
    "check_plan",
    "check_plan_from",
    "plan_clear",
    "rotations_of",
    "state_key",
    "unwind",
]


def check_plan_from(
    space: Space,
    rel: tuple[int, ...],
    angles: Array,
    base: tuple[float, float],
    plan: tuple[Rotation, ...],
) -> bool:
    """True when every motion of the plan from a feasible state is free of contacts."""
    return motions_clear(space.feasibility, rel, angles.tolist(), base, plan)


def plan_clear(space: Space, rel: tuple[int, ...], plan: tuple[Rotation, ...]) -> bool:
    """True when every motion of the plan from the (feasible) configuration ``rel`` is free of
    contacts: :func:`check_plan_from` with the search's motion test."""
    angles, base = space.pose(rel, space.base0)
    test = space.motion
    return all(
        m is not None and test.clear(test.shape(m.angles, m.base), *m)
        for m in motions(space.obj, rel, angles.tolist(), base, plan)
    )


class Space:
    """Index arithmetic of the task's configurations and the motions between them."""

    def __init__(self, feasibility: Feasibility, initial: Configuration):
        obj = feasibility.object
        self.obj = obj
        self.feasibility = feasibility
        self.base0 = feasibility.geometry.base
        o = obj.orientations
        self.degs = orientation_degrees(obj)
        self.deg = np.array(self.degs)
        self.m = o.size
        self.initial = initial
        self.base_matters = False  # True when upstream turns move j1 within a workspace
        self.motion = MotionTest(feasibility)
        self.steps: list[Step] = []  # the same, as index tables (see :meth:`prepare`)

    def prepare(self, rotations: list[Rotation], lines: list[dict[int, list[int]]] | None) -> None:
        """Tabulate the search's rotations: for every joint a step changes, the index it leads to
        from each index (−1 past a bound or, given the joints' lines, off its line), the angle
        turned and whether the step unfolds the joint."""
        self.steps = []
        m = self.m
        fold = [abs((float(d) + 180.0) % 360.0 - 180.0) for d in self.deg]
        for rot in rotations:
            changes = []
            for k, d in rot.relative_delta().items():
                rng = self.obj.ranges[k - 1]
                table = [-1] * m
                for x in rng.positions:
                    y = rng.step(x, d)
                    if y is not None and (lines is None or y in lines[k - 1][x]):
                        table[x] = y
                changes.append((k - 1, tuple(table)))
            turn = 0 if rot.moving is MovingSide.UPSTREAM else rot.joint - 1
            ranges = self.obj.ranges[turn]
            degrees = tuple(
                self._turn(x, ranges.step(x, rot.direction.sign), rot) if ranges.contains(x) else 0.0
                for x in range(m)
            )  # fmt: skip
            j = rot.joint - 1
            own = dict(changes).get(j)
            opens = tuple(
                own is not None and own[x] >= 0 and fold[own[x]] < fold[x] for x in range(m)
            )
            self.steps.append(Step(rot, tuple(changes), turn, degrees, j, opens))

    def pose(
        self, rel: tuple[int, ...], base: tuple[float, float]
    ) -> tuple[Array, tuple[float, float]]:
        """Absolute angles (degrees) of a relative configuration; the base as given."""
        return np.mod(np.cumsum(self.deg[list(rel)]), 360.0), base

    def apply(self, rel: tuple[int, ...], rot: Rotation) -> tuple[int, ...] | None:
        """The relative indices after one step, or None when it leaves a range."""
        return next_indices(self.obj, rel, rot)

    def degrees(self, rel: tuple[int, ...], rot: Rotation) -> float:
        """The signed angle the moving side turns by in this step."""
        return turn_degrees(self.obj, self.degs, rel, rot)

    def _turn(self, x: int, y: int | None, rot: Rotation) -> float:
        if y is None:
            return 0.0
        span = (self.deg[y] - self.deg[x]) % 360.0
        return float(span if rot.direction is Direction.CLOCKWISE else span - 360.0)


def rotations_of(task: PlanningTask) -> list[Rotation]:
    """Every rotation the task's motion model admits."""
    out = []
    for k in sorted(task.moves.downstream):
        for d in Direction:
            out.append(Rotation(k, d, MovingSide.DOWNSTREAM))
    for k in sorted(task.moves.upstream):
        for d in Direction:
            out.append(Rotation(k, d, MovingSide.UPSTREAM))
    return out


@dataclass(frozen=True)
class Step:
    """A rotation as index tables (built by :meth:`Space.prepare`)."""

    rotation: Rotation
    changes: tuple[tuple[int, tuple[int, ...]], ...]  # (joint 0-based, next index or −1 per index)
    turn: int  # the joint (0-based) whose index gives the angle turned: j1 for upstream steps
    degrees: tuple[float, ...]  # the angle turned, per index of that joint
    joint: int  # the rotation's joint, 0-based
    opens: tuple[bool, ...]  # per index of the joint: the step unfolds it


@dataclass
class Node:
    """One configuration reached by the search: its pose, cost, parent and bound's state."""

    rel: tuple[int, ...]
    angles: Array
    base: tuple[float, float]
    g: int
    parent: int
    step: Rotation | None
    hstate: tuple[int, int] = (0, 0)
    checked: bool = True  # False: the motion into this node is still to be tested
    shape: Shape | None = None  # the state's geometry, once a motion out of it is tested


def state_key(space: Space, rel: tuple[int, ...], base: tuple[float, float]) -> object:
    """A state's identity: the configuration, and where j1 is when a workspace makes that matter."""
    if space.base_matters:
        return (rel, round(base[0], 7), round(base[1], 7))
    return rel


def unwind(nodes: list[Node], idx: int) -> tuple[Rotation, ...]:
    """The plan from the root to a node, following the parents."""
    steps: list[Rotation] = []
    while idx > 0:
        node = nodes[idx]
        assert node.step is not None
        steps.append(node.step)
        idx = node.parent
    return tuple(reversed(steps))
