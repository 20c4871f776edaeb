"""One rotation step as a value: the joint, the direction in the order of O, the side that turns.

The lowest piece of the kinematics: :mod:`planhrc.model.chain` (the step-by-step cursor) and
:mod:`planhrc.model.rotation` (the motion model and the simulator on configurations) both build
on it, and it imports neither.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from planhrc.errors import InvalidValueError


class Direction(StrEnum):
    """Clockwise is +1 in the order of O; anticlockwise is −1."""

    CLOCKWISE = "clockwise"
    ANTICLOCKWISE = "anticlockwise"

    @property
    def sign(self) -> int:
        """+1 or −1."""
        return 1 if self is Direction.CLOCKWISE else -1

    @classmethod
    def of_sign(cls, sign: int) -> Direction:
        """The direction of a step of the given sign."""
        return cls.CLOCKWISE if sign > 0 else cls.ANTICLOCKWISE


class MovingSide(StrEnum):
    """Downstream: l(k−1) held, lk and after turn. Upstream: lk held, l(k−1) and before turn."""

    DOWNSTREAM = "downstream"
    UPSTREAM = "upstream"


@dataclass(frozen=True, order=True)
class Rotation:
    """One step of O about joint jk in a direction, turning one side of the joint."""

    joint: int
    direction: Direction
    moving: MovingSide = MovingSide.DOWNSTREAM

    def __post_init__(self) -> None:
        if self.joint < 1:
            raise InvalidValueError(f"joint j{self.joint} does not exist: joints start at j1")
        if self.moving is MovingSide.UPSTREAM and self.joint < 2:
            raise InvalidValueError("an upstream rotation about j1 would turn l0, which is held")

    def relative_delta(self) -> dict[int, int]:
        """Index change of each relative angle θr_k (1-based) this step causes."""
        s = self.direction.sign
        if self.moving is MovingSide.DOWNSTREAM:
            return {self.joint: s}
        return {1: s, self.joint: -s}

    def describe(self) -> str:
        """``j3 clockwise downstream``."""
        return f"j{self.joint} {self.direction.value} {self.moving.value}"
