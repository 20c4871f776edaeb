"""The feasible search's outcomes as values (no numpy: the command line reports them)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from planhrc.model.physical import Contact
from planhrc.model.rotation import Rotation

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
