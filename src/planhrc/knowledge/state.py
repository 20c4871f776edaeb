"""States as sets of ground predicates (eq. 15, 24), in the names of the generated PDDL.

A state s is compatible with s′ — D(s) ⊑ D(s′) — when every ground predicate s′ asserts holds
in s (SPEC §4). Expected states se_1..se_(N+1) follow eq. 6–7; here they are computed by
replaying the plan in the kinematic simulator, which the ontology's eq. 6–7 construction must
match (tested in the ontology's tests).
"""

from __future__ import annotations

from collections.abc import Sequence

from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import OrientationSet
from planhrc.model.rotation import MovingSide, Rotation, replay
from planhrc.pddl.names import joint_name, link_name, orientation_name
from planhrc.planning.task import Formulation

Fact = tuple[str, ...]
State = frozenset[Fact]


def _orientation(o: OrientationSet, index: int) -> str:
    return orientation_name(o.angle(index))


def structure_facts(config: Configuration) -> State:
    """The object's topology: Connected facts (eq. 20)."""
    obj = config.object
    facts: set[Fact] = set()
    if obj.anchored:
        facts.add(("connected", "j1", link_name(0)))
    facts.add(("connected", "j1", "l1"))
    for k in range(2, obj.n + 1):
        facts.add(("connected", joint_name(k), link_name(k - 1)))
        facts.add(("connected", joint_name(k), link_name(k)))
    return frozenset(facts)


def orientation_facts(config: Configuration, formulation: Formulation) -> State:
    """HasOrientation facts in the formulation's frame (eq. 22)."""
    c = config.to(formulation.frame)
    o = config.object.orientations
    return frozenset(
        ("hasorientation", _orientation(o, i), joint_name(k)) for k, i in enumerate(c.indices, 1)
    )


def state_of(config: Configuration, formulation: Formulation) -> State:
    """The full state of a configuration: structure plus orientations."""
    return structure_facts(config) | orientation_facts(config, formulation)


def goal_facts(goal: Goal, formulation: Formulation) -> State:
    """The predicates a goal asserts (partial goals assert fewer)."""
    g = goal.to(formulation.frame)
    o = goal.object.orientations
    return frozenset(
        ("hasorientation", _orientation(o, t), joint_name(k))
        for k, t in enumerate(g.targets, 1)
        if t is not None
    )


def compatible(state: State, required: State) -> bool:
    """D(s) ⊑ D(s′): every predicate of ``required`` holds in ``state``."""
    return required <= state


def expected_states(
    initial: Configuration, plan: Sequence[Rotation], formulation: Formulation
) -> tuple[State, ...]:
    """se_1 = s_c, …, se_(N+1) (eq. 26), one per step boundary."""
    return tuple(state_of(c, formulation) for c in replay(initial, plan))


def precondition_facts(
    rotation: Rotation, before: Configuration, formulation: Formulation
) -> State:
    """The fluent (normative) preconditions of a step's ground action from a state (Section 4.2).

    These are the HasOrientation atoms of the generated domain's precondition on j1..jn (the
    reference joint j0 of bounded absolute problems is static and never perceived).
    """
    o = before.object.orientations
    k = rotation.joint

    def has(joint: int, index: int) -> Fact:
        return ("hasorientation", _orientation(o, index), joint_name(joint))

    if formulation is Formulation.RELATIVE:
        r = before.relative_indices()
        facts = {has(k, r[k - 1])}
        if rotation.moving is MovingSide.UPSTREAM:
            facts.add(has(1, r[0]))
        return frozenset(facts)
    a = before.to(Frame.ABSOLUTE).indices
    bounded = before.object.bounded
    if rotation.moving is MovingSide.DOWNSTREAM:
        facts = {has(k, a[k - 1])}
        if bounded and k >= 2:
            facts.add(has(k - 1, a[k - 2]))
        return frozenset(facts)
    if not bounded:
        return frozenset()
    return frozenset({has(k - 1, a[k - 2]), has(k, a[k - 1]), has(1, a[0])})
