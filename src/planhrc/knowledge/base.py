"""The knowledge-base contract the monitor consults, and its in-memory implementation.

The ontology (``planhrc.ontology``) implements the same contract on OWL individuals in an
SQLite quadstore; this in-memory one serves tests, soak runs and anyone without owlready2.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

from planhrc.errors import InvalidValueError
from planhrc.knowledge.state import (
    State,
    compatible,
    goal_facts,
    preconditions_along,
    state_of,
    states_along,
)
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.rotation import Rotation, replay
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.actions import GroundAction, NativeVocabulary, Vocabulary, render_plan
from planhrc.pddl.encoding import Encoding


class KnowledgeBase(Protocol):
    """What the monitor asks: the goal, the perceived state, the encoding to plan with, the plan
    and its expected states. The knowledge base owns the plan; the monitor only follows it."""

    def set_goal(self, goal: Goal, formulation: Formulation) -> None:
        """A new goal c_g enters the knowledge base (Section 4.1)."""
        ...

    def perceive(self, config: Configuration, time: float) -> State:
        """Record a perceived configuration (ABox update); return its state."""
        ...

    def goal_state(self) -> State:
        """The predicates of the goal."""
        ...

    def encoding(self, task: PlanningTask) -> Encoding:
        """The PDDL to plan the task with, and the source it comes from (``Encoding.kind``)."""
        ...

    def store_plan(
        self,
        initial: Configuration,
        plan: Sequence[Rotation],
        actions: Sequence[GroundAction] | None = None,
    ) -> None:
        """Write a plan (its ground actions as the planner returned them, rendered if None) and
        its expected states se_1..se_(N+1)."""
        ...

    def plan(self) -> tuple[Rotation, ...]:
        """The current plan."""
        ...

    def actions(self) -> tuple[GroundAction, ...]:
        """The current plan's ground actions, as stored."""
        ...

    def expected_configurations(self) -> tuple[Configuration, ...]:
        """The configurations of se_1..se_(N+1), in the frame of the plan's initial state."""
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


def checked_actions(
    vocabulary: Vocabulary,
    initial: Configuration,
    plan: tuple[Rotation, ...],
    actions: Sequence[GroundAction] | None,
) -> tuple[GroundAction, ...]:
    """The plan's ground actions: the given ones, checked to perform the plan, or rendered."""
    if actions is None:
        return render_plan(vocabulary, initial, plan)
    if len(actions) != len(plan):
        raise InvalidValueError(f"{len(actions)} ground actions for a plan of {len(plan)} steps")
    for j, (a, r) in enumerate(zip(actions, plan, strict=True), 1):
        if vocabulary.interpret(a) != r:
            raise InvalidValueError(f"step {j}: {a} does not perform {r.describe()}")
    return tuple(actions)


@dataclass
class MemoryKnowledgeBase:
    """Plain Python sets; no reasoner. Plans with the PDDL generated from the description."""

    formulation: Formulation = Formulation.RELATIVE
    _goal: State = field(default_factory=frozenset)
    _current: State = field(default_factory=frozenset)
    _plan: tuple[Rotation, ...] = ()
    _actions: tuple[GroundAction, ...] = ()
    _configs: tuple[Configuration, ...] = ()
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

    def encoding(self, task: PlanningTask) -> Encoding:
        """The PDDL generated from the domain description (``native-…``)."""
        if task.formulation is not self.formulation:
            raise InvalidValueError(
                f"the task is {task.formulation.value}, the goal was stated "
                f"{self.formulation.value}"
            )
        return Encoding.native(task)

    def store_plan(
        self,
        initial: Configuration,
        plan: Sequence[Rotation],
        actions: Sequence[GroundAction] | None = None,
    ) -> None:
        """Plan, ground actions, expected states and preconditions."""
        steps = tuple(plan)
        states = replay(initial, steps)
        task = _vocabulary_task(initial, self.formulation)
        self._actions = checked_actions(NativeVocabulary(task), initial, steps, actions)
        self._plan = steps
        self._configs = tuple(states)
        self._expected = states_along(states, self.formulation)
        self._pre = preconditions_along(initial, steps, self.formulation)

    def plan(self) -> tuple[Rotation, ...]:
        """The stored plan."""
        return self._plan

    def actions(self) -> tuple[GroundAction, ...]:
        """The stored ground actions."""
        return self._actions

    def expected_configurations(self) -> tuple[Configuration, ...]:
        """The configurations of se_1..se_(N+1)."""
        return self._configs

    def expected(self) -> tuple[State, ...]:
        """se_1..se_(N+1)."""
        return self._expected

    def preconditions(self, step: int) -> State:
        """pre(a_step)."""
        return self._pre[step]


def _vocabulary_task(initial: Configuration, formulation: Formulation) -> PlanningTask:
    """A task that names the object and formulation, for the vocabulary of its ground actions."""
    return PlanningTask(initial.object, initial, Goal.of(initial), formulation)
