"""The knowledge-base contract the monitor consults, and its in-memory implementation.

The ontology (``planhrc.ontology``) implements the same contract on OWL individuals in an
SQLite quadstore; this in-memory one serves tests, soak runs and anyone without owlready2.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

from planhrc.knowledge.state import (
    State,
    compatible,
    expected_states,
    goal_facts,
    precondition_facts,
    state_of,
)
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.rotation import Rotation, replay
from planhrc.planning.task import Formulation


class KnowledgeBase(Protocol):
    """What the monitor asks: the goal, the perceived state, the plan and its expected states."""

    def set_goal(self, goal: Goal, formulation: Formulation) -> None:
        """A new goal c_g enters the knowledge base (Section 4.1)."""
        ...

    def perceive(self, config: Configuration, time: float) -> State:
        """Record a perceived configuration (ABox update); return its state."""
        ...

    def goal_state(self) -> State:
        """The predicates of the goal."""
        ...

    def store_plan(self, initial: Configuration, plan: Sequence[Rotation]) -> None:
        """Write a plan and its expected states se_1..se_(N+1)."""
        ...

    def plan(self) -> tuple[Rotation, ...]:
        """The current plan."""
        ...

    def expected(self) -> tuple[State, ...]:
        """se_1..se_(N+1) of the current plan."""
        ...

    def preconditions(self, step: int) -> State:
        """pre(a_step) (0-based step), the action's normative predicates."""
        ...


def first_compatible(state: State, expected: Sequence[State], start: int = 0) -> int | None:
    """The index of the first expected state (from ``start``) the state is compatible with."""
    for i in range(start, len(expected)):
        if compatible(state, expected[i]):
            return i
    return None


@dataclass
class MemoryKnowledgeBase:
    """Plain Python sets; no reasoner."""

    formulation: Formulation = Formulation.RELATIVE
    _goal: State = field(default_factory=frozenset)
    _current: State = field(default_factory=frozenset)
    _plan: tuple[Rotation, ...] = ()
    _expected: tuple[State, ...] = ()
    _pre: tuple[State, ...] = ()
    history: list[tuple[float, State]] = field(default_factory=list)

    def set_goal(self, goal: Goal, formulation: Formulation) -> None:
        """Store the goal's predicates."""
        self.formulation = formulation
        self._goal = goal_facts(goal, formulation)

    def perceive(self, config: Configuration, time: float) -> State:
        """Replace the perceived state."""
        self._current = state_of(config, self.formulation)
        self.history.append((time, self._current))
        return self._current

    def goal_state(self) -> State:
        """The goal's predicates."""
        return self._goal

    def store_plan(self, initial: Configuration, plan: Sequence[Rotation]) -> None:
        """Plan, expected states and preconditions."""
        self._plan = tuple(plan)
        self._expected = expected_states(initial, plan, self.formulation)
        states = replay(initial, plan)
        self._pre = tuple(
            precondition_facts(r, s, self.formulation) for r, s in zip(plan, states, strict=False)
        )

    def plan(self) -> tuple[Rotation, ...]:
        """The stored plan."""
        return self._plan

    def expected(self) -> tuple[State, ...]:
        """se_1..se_(N+1)."""
        return self._expected

    def preconditions(self, step: int) -> State:
        """pre(a_step)."""
        return self._pre[step]
