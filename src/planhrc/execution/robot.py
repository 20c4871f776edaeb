"""The robot contract: one rotation as grasp-and-hold, grasp-and-move, rotate (Section 5.3)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol

from planhrc.errors import InvalidValueError
from planhrc.model.configuration import Configuration
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import MovingSide, Rotation, apply_rotation


class Behaviour(StrEnum):
    """The three scripted behaviours that carry out one rotation."""

    GRASP_HOLD = "grasp_and_hold"
    GRASP_MOVE = "grasp_and_move"
    ROTATE = "rotate"


class Arm(StrEnum):
    """The two arms, named from the robot's point of view."""

    LEFT = "left"
    RIGHT = "right"

    @property
    def letter(self) -> str:
        """``L`` or ``R``, as in Figure 14."""
        return "L" if self is Arm.LEFT else "R"

    @property
    def other(self) -> Arm:
        """The other arm."""
        return Arm.RIGHT if self is Arm.LEFT else Arm.LEFT


class MotionStatus(StrEnum):
    """How a motion ended: all steps done, none, some, stopped on request, at a contact, or
    because the human took hold of a link a gripper held (docs/spec.md §8.7)."""

    SUCCEEDED = "succeeded"
    FAILED = "failed"
    PARTIAL = "partial"
    CANCELLED = "cancelled"
    OBSTRUCTED = "obstructed"
    DISTURBED = "disturbed"


@dataclass(frozen=True)
class MotionCommand:
    """One robot motion: ``steps`` equal plan steps from plan index ``first_step``, merged;
    ``seen`` is the pose the motion was decided on, as perceived (where a robot that grasps
    looks for the links), when the perceiver measured one."""

    rotation: Rotation
    steps: int
    first_step: int
    held_link: int
    moving_link: int
    relative_delta: float
    target_relative: float
    seen: ObjectPose | None = None

    def __post_init__(self) -> None:
        if self.steps < 1:
            raise InvalidValueError(f"a motion needs at least one step, got {self.steps}")

    def describe(self) -> str:
        """``j3 clockwise downstream x2 (hold l2, move l3)``."""
        times = f" x{self.steps}" if self.steps > 1 else ""
        return (
            f"{self.rotation.describe()}{times} (hold l{self.held_link}, move l{self.moving_link})"
        )

    @property
    def moving_degrees(self) -> float:
        """How far the moving side turns in the table frame (upstream: against θr_k's change)."""
        return -self.relative_delta if self.moving_link < self.held_link else self.relative_delta


def command_for(
    before: Configuration,
    rotation: Rotation,
    steps: int,
    first_step: int,
    seen: ObjectPose | None = None,
) -> MotionCommand:
    """The motion for ``steps`` repetitions of a rotation from a configuration (Section 3
    merging); ``seen``: the perceived pose it starts from."""
    obj = before.object
    k = rotation.joint
    o = obj.orientations
    config = before
    delta = 0.0
    for _ in range(steps):
        after = apply_rotation(config, rotation)
        a = float(o.angle(config.relative_indices()[k - 1]))
        b = float(o.angle(after.relative_indices()[k - 1]))
        sign = rotation.direction.sign
        if rotation.moving is MovingSide.UPSTREAM:
            sign = -sign
        delta += (b - a) % 360.0 if sign > 0 else -((a - b) % 360.0)
        config = after
    if rotation.moving is MovingSide.DOWNSTREAM:
        held, moving = k - 1, k
    else:
        held, moving = k, k - 1
    target = float(o.angle(config.relative_indices()[k - 1]))
    return MotionCommand(rotation, steps, first_step, held, moving, delta, target, seen)


@dataclass(frozen=True)
class BehaviourRecord:
    """One behaviour as carried out: by which arm, on which link, when, and whether it worked."""

    behaviour: Behaviour
    arm: Arm | None
    link: int
    start: float
    end: float
    ok: bool
    note: str = ""


@dataclass(frozen=True)
class MotionOutcome:
    """The result of a motion: status, whole steps done, the joint's turn in degrees, why."""

    command: MotionCommand
    status: MotionStatus
    steps_done: int
    degrees_done: float
    behaviours: tuple[BehaviourRecord, ...]
    start: float
    end: float
    reason: str = ""

    def describe(self) -> str:
        """One line for people."""
        arms = ", ".join(
            f"{b.behaviour.value} l{b.link} {b.arm.letter if b.arm else '-'}"
            for b in self.behaviours
        )
        text = f"{self.status.value}: {self.command.describe()}, turned {self.degrees_done:.1f} deg"
        return text + (f" [{arms}]" if arms else "") + (f"; {self.reason}" if self.reason else "")


class Robot(Protocol):
    """A manipulator that carries out one motion at a time and can be asked to stop."""

    def execute(self, command: MotionCommand) -> MotionOutcome:
        """Grasp and hold, grasp and move, rotate; return how it went (never raises on failure)."""
        ...

    def cancel(self, reason: str) -> None:
        """Stop the motion in progress at the next opportunity."""
        ...
