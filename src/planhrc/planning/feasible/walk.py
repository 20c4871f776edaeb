"""One walk of a plan's motions, and the plan checks built on it, for either contact tests.

The walk is index arithmetic and kinematics on plain floats (no numpy), so a command line that
only checks a plan on a small object can do it with the pure-Python tests of
:mod:`planhrc.model.scalar`; the search's checks (:mod:`.space`) walk the same way with numpy's.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import NamedTuple

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame
from planhrc.model.contacts import ContactTests
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.scalar import turned
from planhrc.planning.feasible.outcome import StepCheck


class Motion(NamedTuple):
    """One step of a plan as a motion: the pose it starts from and the turn."""

    angles: Sequence[float]
    base: tuple[float, float]
    joint: int
    degrees: float
    upstream: bool


def orientation_degrees(obj: ArticulatedObject) -> list[float]:
    """The angles of O in degrees, by index."""
    return [float(a) for a in obj.orientations.angles]


def pose(deg: Sequence[float], rel: Sequence[int]) -> list[float]:
    """Absolute angles (degrees, in [0, 360)) of the relative configuration ``rel``."""
    out, total = [], 0.0
    for x in rel:
        total += deg[x]
        out.append(total % 360.0)
    return out


def next_indices(
    obj: ArticulatedObject, rel: tuple[int, ...], rot: Rotation
) -> tuple[int, ...] | None:
    """The relative indices after one step, or None when it leaves a range."""
    out = list(rel)
    for k, d in rot.relative_delta().items():
        nxt = obj.ranges[k - 1].step(rel[k - 1], d)
        if nxt is None:
            return None
        out[k - 1] = nxt
    return tuple(out)


def turn_degrees(
    obj: ArticulatedObject, deg: Sequence[float], rel: tuple[int, ...], rot: Rotation
) -> float:
    """The signed angle the moving side turns by in this step."""
    k = 1 if rot.moving is MovingSide.UPSTREAM else rot.joint
    cur = rel[k - 1]
    nxt = obj.ranges[k - 1].step(cur, rot.direction.sign)
    assert nxt is not None
    span = (deg[nxt] - deg[cur]) % 360.0
    return float(span if rot.direction is Direction.CLOCKWISE else span - 360.0)


def motions(
    obj: ArticulatedObject,
    rel: tuple[int, ...],
    angles: Sequence[float],
    base: tuple[float, float],
    plan: Sequence[Rotation],
) -> Iterator[Motion | None]:
    """Each step's motion from the pose the previous ones leave; None, and no more, at a step
    that leaves a joint's range."""
    deg = orientation_degrees(obj)
    for rot in plan:
        nxt = next_indices(obj, rel, rot)
        if nxt is None:
            yield None
            return
        d = turn_degrees(obj, deg, rel, rot)
        up = rot.moving is MovingSide.UPSTREAM
        yield Motion(angles, base, rot.joint, d, up)
        angles, base = turned(obj, angles, base, rot.joint, d, up)
        rel = nxt


def check_plan(
    tests: ContactTests, initial: Configuration, plan: tuple[Rotation, ...]
) -> StepCheck | None:
    """The first state or motion along the plan that is infeasible, or None when all are."""
    obj = tests.object
    rel = initial.to(Frame.RELATIVE).indices
    angles, base = pose(orientation_degrees(obj), rel), tests.geometry.base
    contact = tests.state_contact(angles, base)
    if contact is not None:
        return StepCheck(-1, contact)
    for i, m in enumerate(motions(obj, rel, angles, base, plan)):
        if m is None:
            raise ValueError(f"step {i + 1} ({plan[i].describe()}) leaves a joint's range")
        contact = tests.motion_contact(*m, check_start=False)
        if contact is not None:
            return StepCheck(i, contact)
    return None


def motions_clear(
    tests: ContactTests,
    rel: tuple[int, ...],
    angles: Sequence[float],
    base: tuple[float, float],
    plan: tuple[Rotation, ...],
) -> bool:
    """True when every motion of the plan from a feasible state is free of contacts."""
    return all(
        m is not None and tests.motion_contact(*m, check_start=False) is None
        for m in motions(tests.object, rel, angles, base, plan)
    )
