"""The feasible search's ground: outcomes, plan checks, index arithmetic, the lower bound."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from planhrc.model.configuration import Configuration, Frame
from planhrc.model.geometry import Contact, Feasibility
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.sweep import Array
from planhrc.model.task import PlanningTask
from planhrc.planning.feasible.motion import MotionTest, Shape

#: Default cap on configurations A* takes off its open list (memory guard).
NODE_LIMIT = 400_000


class SearchStatus(StrEnum):
    """How a feasibility search ended."""

    OPTIMAL = "optimal"
    FOUND = "found"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class FeasibleOutcome:
    """The result of a feasible search, with what it learnt about the collision-ignoring optimum."""

    status: SearchStatus
    plan: tuple[Rotation, ...] | None
    reason: str = ""
    relaxed_length: int | None = None
    relaxed_feasible: bool | None = None
    contact: Contact | None = None
    expanded: int = 0
    lower_bound: int | None = None  # the search's proven lower bound on any feasible plan

    @property
    def optimal(self) -> bool:
        """True when the plan is proven shortest among feasible plans."""
        return self.status is SearchStatus.OPTIMAL


@dataclass(frozen=True)
class StepCheck:
    """The first infeasible step of a plan (index into the plan; -1 = the initial state)."""

    index: int
    contact: Contact


class Motion(NamedTuple):
    """One step of a plan as a motion: the pose it starts from and the turn."""

    angles: Array
    base: tuple[float, float]
    joint: int
    degrees: float
    upstream: bool


def motions(
    space: Space,
    rel: tuple[int, ...],
    angles: Array,
    base: tuple[float, float],
    plan: tuple[Rotation, ...],
) -> Iterator[Motion | None]:
    """Each step's motion from the pose the previous ones leave; None, and no more, at a step
    that leaves a joint's range."""
    for rot in plan:
        nxt = space.apply(rel, rot)
        if nxt is None:
            yield None
            return
        deg = space.degrees(rel, rot)
        up = rot.moving is MovingSide.UPSTREAM
        yield Motion(angles, base, rot.joint, deg, up)
        angles, b = space.feasibility.rotated(angles, base, rot.joint, deg, up)
        base = (float(b[0]), float(b[1]))
        rel = nxt


def check_plan(
    feasibility: Feasibility, initial: Configuration, plan: tuple[Rotation, ...]
) -> StepCheck | None:
    """The first state or motion along the plan that is infeasible, or None when all are."""
    space = Space(feasibility, initial)
    rel = initial.to(Frame.RELATIVE).indices
    angles, base = space.pose(rel, space.base0)
    contact = feasibility.state_contact(angles, base)
    if contact is not None:
        return StepCheck(-1, contact)
    for i, m in enumerate(motions(space, rel, angles, base, plan)):
        if m is None:
            raise ValueError(f"step {i + 1} ({plan[i].describe()}) leaves a joint's range")
        contact = feasibility.motion_contact(*m, check_start=False)
        if contact is not None:
            return StepCheck(i, contact)
    return None


def check_plan_from(
    space: Space,
    rel: tuple[int, ...],
    angles: Array,
    base: tuple[float, float],
    plan: tuple[Rotation, ...],
) -> bool:
    """True when every motion of the plan from a feasible state is free of contacts."""
    feas = space.feasibility
    return all(
        m is not None and feas.motion_contact(*m, check_start=False) is None
        for m in motions(space, rel, angles, base, plan)
    )


def plan_clear(space: Space, rel: tuple[int, ...], plan: tuple[Rotation, ...]) -> bool:
    """True when every motion of the plan from the (feasible) configuration ``rel`` is free of
    contacts: :func:`check_plan_from` with the search's motion test."""
    angles, base = space.pose(rel, space.base0)
    test = space.motion
    return all(
        m is not None and test.clear(test.shape(m.angles, m.base), *m)
        for m in motions(space, rel, angles, base, plan)
    )


class Space:
    """Index arithmetic of the task's configurations and the motions between them."""

    def __init__(self, feasibility: Feasibility, initial: Configuration):
        obj = feasibility.object
        self.obj = obj
        self.feasibility = feasibility
        self.base0 = feasibility.geometry.base
        o = obj.orientations
        self.deg = np.array([float(a) for a in o.angles])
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
        out = list(rel)
        for k, d in rot.relative_delta().items():
            nxt = self.obj.ranges[k - 1].step(rel[k - 1], d)
            if nxt is None:
                return None
            out[k - 1] = nxt
        return tuple(out)

    def degrees(self, rel: tuple[int, ...], rot: Rotation) -> float:
        """The signed angle the moving side turns by in this step."""
        k = 1 if rot.moving is MovingSide.UPSTREAM else rot.joint
        cur = rel[k - 1]
        nxt = self.obj.ranges[k - 1].step(cur, rot.direction.sign)
        assert nxt is not None
        span = (self.deg[nxt] - self.deg[cur]) % 360.0
        return float(span if rot.direction is Direction.CLOCKWISE else span - 360.0)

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
