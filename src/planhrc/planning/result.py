"""Planning outcomes as values: a status, the plan, the VAL verdict, logs and times."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING

from planhrc.model.rotation import Rotation
from planhrc.pddl.actions import GroundAction

if TYPE_CHECKING:
    from planhrc.model.physical import Contact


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
class Physical:
    """Whether a plan is physically feasible (docs/spec.md §8.6); if not, the first bad step."""

    feasible: bool
    step: int | None = None
    contact: Contact | None = None
    relaxed_length: int | None = None
    relaxed_feasible: bool | None = None

    def describe(self) -> str:
        """``feasible`` or ``step 5: l5 overlaps l1``."""
        if self.feasible:
            return "feasible"
        where = (
            "the initial state" if self.step is None or self.step < 0 else f"step {self.step + 1}"
        )
        text = self.contact.describe() if self.contact is not None else "infeasible"
        return f"{where}: {text}"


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
    physical: Physical | None = None

    @property
    def has_plan(self) -> bool:
        """True when a plan came back: solved, or the best plan of a search that ran out of time."""
        return self.status.solved or (self.status is Status.TIMEOUT and bool(self.plan))

    @property
    def length(self) -> int | None:
        """Number of steps (ground actions for PDDL that states no object), or None without a plan."""
        return max(len(self.plan), len(self.actions)) if self.has_plan else None

    @property
    def feasible(self) -> bool | None:
        """The physical verdict: None when the task has no geometry or there is no plan."""
        return self.physical.feasible if self.physical is not None else None

    @property
    def valid(self) -> bool | None:
        """The VAL verdict."""
        return self.validation.valid
