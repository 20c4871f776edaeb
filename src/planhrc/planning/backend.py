"""The planner backend contract and the built-in exact backend."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

from planhrc.errors import PlannerError
from planhrc.pddl.actions import render_plan
from planhrc.pddl.encoding import Encoding
from planhrc.planning.exact import plan_exact
from planhrc.planning.result import PlanResult, Status
from planhrc.planning.task import Formulation


@dataclass(frozen=True)
class Capabilities:
    """What a backend supports."""

    formulations: frozenset[Formulation] = frozenset(Formulation)
    conditional_effects: bool = True
    optimal: bool = False
    published: bool = True


class PlannerBackend(Protocol):
    """One planner: a name, what it supports, and one method."""

    @property
    def name(self) -> str:
        """The registry name."""
        ...

    @property
    def capabilities(self) -> Capabilities:
        """What the backend supports."""
        ...

    def solve(self, encoding: Encoding, timeout_s: float) -> PlanResult:
        """Plan for the encoding (VAL is applied by the caller)."""
        ...


@dataclass(frozen=True)
class BuiltinPlanner:
    """The exact planner of :mod:`planhrc.planning.exact`: optimal, milliseconds."""

    name: str = "builtin"
    capabilities: Capabilities = field(default_factory=lambda: Capabilities(optimal=True))

    def solve(self, encoding: Encoding, timeout_s: float) -> PlanResult:
        """The optimal plan written in the encoding's vocabulary."""
        start, cpu0 = time.perf_counter(), time.process_time()
        outcome = plan_exact(encoding.task)
        elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu0
        if outcome.plan is None:
            return PlanResult(
                Status.UNSOLVABLE,
                self.name,
                optimal=None,
                time_s=elapsed,
                cpu_s=cpu,
                reason=outcome.reason,
            )
        actions = render_plan(encoding.vocabulary, encoding.task.initial, outcome.plan)
        return PlanResult(
            Status.SOLVED_OPTIMALLY,
            self.name,
            outcome.plan,
            actions,
            optimal=True,
            time_s=elapsed,
            cpu_s=cpu,
        )


def available_planners() -> dict[str, str]:
    """Planner names and a one-line description each."""
    return {"builtin": "exact dynamic programme over the joints (optimal, any option)"}


def get_planner(name: str) -> PlannerBackend:
    """The backend of a name; raises naming the valid names."""
    if name == "builtin":
        return BuiltinPlanner()
    raise PlannerError(
        f"unknown planner {name!r}; available: " + ", ".join(sorted(available_planners()))
    )
