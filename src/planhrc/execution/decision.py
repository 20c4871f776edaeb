"""Decisions as values: what the monitor decided, when, from what state, why (docs/spec.md §5.8)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from planhrc.model.configuration import Configuration
from planhrc.model.rotation import Rotation


class DecisionKind(StrEnum):
    """What the monitor decided (Figure 5, docs/spec.md §5)."""

    PLAN = "plan"
    EXECUTE = "execute"
    RESUME = "resume"
    REPLAN = "replan"
    WAIT = "wait"
    GOAL_REACHED = "goal_reached"
    MONITOR = "monitor"
    RESTORE = "restore"


@dataclass(frozen=True)
class Decision:
    """One decision with its time, the perceived and expected states, and the reason."""

    time: float
    kind: DecisionKind
    reason: str
    state: Configuration | None
    step: int | None = None
    expected: Configuration | None = None
    plan: tuple[Rotation, ...] = ()
    wall_s: float = 0.0
    normative: bool | None = None
    source: str | None = None  # where a new plan's PDDL came from (``Encoding.kind``)

    def describe(self) -> str:
        """``t=12.0 execute a3: ...``."""
        step = f" a{self.step + 1}" if self.step is not None else ""
        return f"t={self.time:.1f} {self.kind.value}{step}: {self.reason}"
