"""Planning outcomes as values: a status, the plan, the VAL verdict, logs and times."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from planhrc.model.rotation import Rotation
from planhrc.pddl.actions import GroundAction


class Status(StrEnum):
    """What a planner run ended with (after unified-planning's statuses)."""

    SOLVED_OPTIMALLY = "solved_optimally"
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    MEMOUT = "memout"
    ERROR = "error"
    UNSUPPORTED = "unsupported"

    @property
    def solved(self) -> bool:
        """True for the two solved statuses."""
        return self in (Status.SOLVED_OPTIMALLY, Status.SOLVED)


@dataclass(frozen=True)
class Validation:
    """VAL's verdict on a plan: valid, invalid, or None when VAL could not judge."""

    valid: bool | None
    log: str = ""
    note: str = ""


@dataclass(frozen=True)
class PlanResult:
    """One planner run on one task."""

    status: Status
    planner: str
    plan: tuple[Rotation, ...] = ()
    actions: tuple[GroundAction, ...] = ()
    optimal: bool | None = None
    validation: Validation = field(default_factory=lambda: Validation(None))
    time_s: float = 0.0
    cpu_s: float = 0.0
    reason: str = ""
    log: str = ""

    @property
    def length(self) -> int | None:
        """Number of steps, or None without a plan."""
        return len(self.plan) if self.status.solved else None

    @property
    def valid(self) -> bool | None:
        """The VAL verdict."""
        return self.validation.valid
