"""A planning task: the object, its initial configuration, the goal, the formulation and motions."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property
from typing import TYPE_CHECKING

from planhrc.errors import InvalidValueError, UnsupportedError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal, require_group
from planhrc.model.rotation import MotionModel

if TYPE_CHECKING:
    from planhrc.model.physical import Geometry


class Formulation(StrEnum):
    """The paper's two PDDL models (Section 4.3): relative (Figure 6) or absolute (Figure 7)."""

    RELATIVE = "relative"
    ABSOLUTE = "absolute"

    @property
    def frame(self) -> Frame:
        """The frame in which this formulation states orientations."""
        return Frame.RELATIVE if self is Formulation.RELATIVE else Frame.ABSOLUTE


@dataclass(frozen=True)
class PlanningTask:
    """Everything a planner needs; validated so that every formulation can state it.

    ``geometry`` makes the task physical (docs/spec.md §8): plans must be free of contacts. None is
    the paper's abstract model, in which a configuration is only a vector of angles."""

    object: ArticulatedObject
    initial: Configuration
    goal: Goal
    formulation: Formulation = Formulation.RELATIVE
    motion: MotionModel | None = None
    name: str = "task"
    geometry: Geometry | None = None

    def __post_init__(self) -> None:
        if self.initial.object != self.object or self.goal.object != self.object:
            raise InvalidValueError(
                "the initial configuration and goal must be of the task's object"
            )
        if self.motion is None:
            object.__setattr__(self, "motion", MotionModel.for_object(self.object))
        if self.geometry is not None:
            from planhrc.model.physical import require_physical

            require_physical(self.object, self.moves)
        if self.formulation is Formulation.ABSOLUTE:
            require_group(self.object, "the absolute formulation")
        if not self.goal.is_full and self.goal.frame is not self.formulation.frame:
            raise UnsupportedError(
                f"a partial goal in the {self.goal.frame.value} frame needs "
                f"--formulation {self.goal.frame.value}"
            )

    @property
    def moves(self) -> MotionModel:
        """The motion model (never None after construction)."""
        assert self.motion is not None
        return self.motion

    @cached_property
    def initial_relative(self) -> Configuration:
        """The initial configuration in the relative frame (converted once: planners read it per
        joint group)."""
        return self.initial.to(Frame.RELATIVE)

    def formulation_goal(self) -> Goal:
        """The goal in the formulation's frame."""
        return self.goal.to(self.formulation.frame)
