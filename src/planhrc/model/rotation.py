"""Rotations and their physics on configurations: the kinematic simulator (docs/spec.md §2)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from planhrc.errors import InvalidValueError, UnsupportedError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.chain import ChainState
from planhrc.model.configuration import Configuration, Frame
from planhrc.model.step import Direction, MovingSide, Rotation

__all__ = [
    "Direction",
    "MotionModel",
    "MovingSide",
    "Rotation",
    "apply_rotation",
    "can_apply",
    "merge_rotations",
    "replay",
]


@dataclass(frozen=True)
class MotionModel:
    """Which rotations an object admits: downstream about some joints, upstream about others."""

    downstream: frozenset[int]
    upstream: frozenset[int]

    @classmethod
    def for_object(cls, obj: ArticulatedObject, upstream: bool = False) -> MotionModel:
        """Downstream about j2..jn (and j1 when anchored); upstream about j2..jn if asked."""
        first = 1 if obj.anchored else 2
        down = frozenset(range(first, obj.n + 1))
        up = frozenset(range(2, obj.n + 1)) if upstream else frozenset()
        if up and not obj.orientations.is_uniform:
            raise UnsupportedError(
                "upstream rotations need equally spaced orientations (one step of jk must be "
                f"one step of j1); O = {obj.orientations.describe()}"
            )
        return cls(down, up)

    def allows(self, rotation: Rotation) -> bool:
        """True when the rotation is one this model admits."""
        joints = self.downstream if rotation.moving is MovingSide.DOWNSTREAM else self.upstream
        return rotation.joint in joints

    @property
    def has_upstream(self) -> bool:
        """True when some upstream rotation is admitted."""
        return bool(self.upstream)


def apply_rotation(config: Configuration, rotation: Rotation) -> Configuration:
    """The configuration after one rotation; raises if it leaves a joint's range."""
    obj = config.object
    obj.check_joint(rotation.joint)
    rel = list(config.relative_indices())
    for k, d in rotation.relative_delta().items():
        nxt = obj.ranges[k - 1].step(rel[k - 1], d)
        if nxt is None:
            raise InvalidValueError(
                f"{rotation.describe()} takes j{k} past its limit from "
                f"{obj.orientations.angle(rel[k - 1])}"
            )
        rel[k - 1] = nxt
    return Configuration(obj, Frame.RELATIVE, tuple(rel)).to(config.frame)


def can_apply(config: Configuration, rotation: Rotation) -> bool:
    """True when the rotation keeps every joint within its range."""
    rel = config.relative_indices()
    obj = config.object
    if not 1 <= rotation.joint <= obj.n:
        return False
    return all(
        obj.ranges[k - 1].step(rel[k - 1], d) is not None
        for k, d in rotation.relative_delta().items()
    )


def replay(config: Configuration, plan: Iterable[Rotation]) -> list[Configuration]:
    """Every configuration along a plan, the initial one first (the expected states).

    Followed one joint at a time (:class:`planhrc.model.chain.ChainState`); for long plans on
    long chains, :class:`planhrc.model.chain.ExpectedStates` keeps them in memory linear in
    the plan instead.
    """
    cursor = ChainState(config)
    states = [config]
    for i, r in enumerate(plan, start=1):
        if not cursor.can_apply(r):
            apply_rotation(states[-1], r)  # raises, naming the joint and its limit
            raise AssertionError(f"step {i}: the cursor and apply_rotation disagree")
        cursor.apply(r)
        states.append(cursor.configuration(config.frame))
    return states


def merge_rotations(plan: Sequence[Rotation]) -> list[tuple[Rotation, int]]:
    """Consecutive equal steps merged into (rotation, steps) for execution (Section 3)."""
    merged: list[tuple[Rotation, int]] = []
    for r in plan:
        if merged and merged[-1][0] == r:
            merged[-1] = (r, merged[-1][1] + 1)
        else:
            merged.append((r, 1))
    return merged
