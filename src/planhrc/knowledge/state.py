"""States as sets of ground predicates (eq. 15, 24), in the names of the generated PDDL.

A state s is compatible with s′ — D(s) ⊑ D(s′) — when every ground predicate s′ asserts holds in s
(docs/spec.md §4.1). Expected states se_1..se_(N+1) follow eq. 6–7; here they are computed by
replaying the plan in the kinematic simulator, which the ontology's eq. 6–7 construction must match
(tested in the ontology's tests). Along a plan the pieces every state shares (structure, names, the
vocabulary) are made once.
"""

from __future__ import annotations

from collections.abc import Sequence

from planhrc.model.chain import ChainState
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.rotation import Rotation, replay
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl import formulations as desc
from planhrc.pddl.native import NativeVocabulary, normative_facts

Fact = tuple[str, ...]
State = frozenset[Fact]


def structure_facts(config: Configuration) -> State:
    """The object's topology: Connected facts (eq. 20)."""
    return frozenset(desc.connected_facts(config.object))


def orientation_facts(config: Configuration, formulation: Formulation) -> State:
    """HasOrientation facts in the formulation's frame (eq. 22)."""
    return frozenset(desc.orientation_facts(config, formulation))


def state_of(config: Configuration, formulation: Formulation) -> State:
    """The full state of a configuration: structure plus orientations."""
    return structure_facts(config) | orientation_facts(config, formulation)


def goal_facts(goal: Goal, formulation: Formulation) -> State:
    """The predicates a goal asserts (partial goals assert fewer)."""
    return frozenset(desc.goal_facts(goal, formulation))


def compatible(state: State, required: State) -> bool:
    """D(s) ⊑ D(s′): every predicate of ``required`` holds in ``state``."""
    return required <= state


def expected_states(
    initial: Configuration, plan: Sequence[Rotation], formulation: Formulation
) -> tuple[State, ...]:
    """se_1 = s_c, …, se_(N+1) (eq. 26), one per step boundary."""
    return states_along(replay(initial, plan), formulation)


def states_along(configs: Sequence[Configuration], formulation: Formulation) -> tuple[State, ...]:
    """:func:`state_of` of each configuration of one object: the structure facts made once and
    shared, the orientation names formatted once."""
    if not configs:
        return ()
    structure = structure_facts(configs[0])
    return tuple(
        structure | frozenset(facts) for facts in desc.orientation_facts_along(configs, formulation)
    )


def precondition_facts(
    rotation: Rotation, before: Configuration, formulation: Formulation
) -> State:
    """The fluent (normative) preconditions of a step's ground action from a state (Section 4.2).

    They are read off the action's schema in the domain description, grounded with the step's
    arguments: its HasOrientation atoms on j1..jn.
    """
    return preconditions_along(before, (rotation,), formulation)[0]


def preconditions_along(
    initial: Configuration, plan: Sequence[Rotation], formulation: Formulation
) -> tuple[State, ...]:
    """:func:`precondition_facts` of every step of a plan, in order: one vocabulary, and the
    state followed one joint at a time (:class:`ChainState`) instead of rebuilt per step."""
    task = PlanningTask(initial.object, initial, Goal.of(initial), formulation)
    vocabulary = NativeVocabulary(task)
    cursor = ChainState(initial)
    out = []
    for r in plan:
        out.append(normative_facts(vocabulary, r, cursor))
        cursor.apply(r)
    return tuple(out)
