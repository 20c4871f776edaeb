"""The paper's two formulations as PDDL text (Figures 6 and 7, docs/spec.md §3).

The text is rendered from the declarative description in ``planhrc.pddl.formulations``; the
vocabulary of their ground actions (re-exported here) lives in :mod:`planhrc.pddl.actions`.
"""

from __future__ import annotations

from planhrc.model.rotation import MovingSide, Rotation
from planhrc.model.task import PlanningTask
from planhrc.pddl.actions import ACTION_NAMES, NativeVocabulary, StateView
from planhrc.pddl.formulations import (
    DomainOptions,
    describe_domain,
    fluent_preconditions,
    goal_facts,
    init_facts,
    objects,
    spell,
)
from planhrc.pddl.schema import render_domain

__all__ = [
    "ACTION_NAMES",
    "DomainOptions",
    "NativeVocabulary",
    "generate_domain",
    "generate_problem",
    "normative_facts",
]


def generate_domain(opts: DomainOptions) -> str:
    """The PDDL domain for a formulation and options, rendered from its description."""
    return render_domain(describe_domain(opts))


def generate_problem(task: PlanningTask) -> str:
    """The PDDL problem: topology, orientation order, initial and goal state (and static facts)."""
    links, joints, names = objects(task)
    init = [spell(f) for f in init_facts(task)]
    goals = [spell(f) for f in goal_facts(task.goal, task.formulation)]
    return (
        f"(define (problem {task.name})\n"
        f"  (:domain {DomainOptions.of(task).domain_name})\n"
        "  (:objects\n"
        f"    {' '.join(links)} - Link\n"
        f"    {' '.join(joints)} - Joint\n"
        f"    {' '.join(names)} - Orientation)\n"
        "  (:init\n    " + "\n    ".join(init) + ")\n"
        "  (:goal (and\n    " + "\n    ".join(goals) + ")))\n"
    )


def normative_facts(
    vocabulary: NativeVocabulary, rotation: Rotation, state: StateView
) -> frozenset[tuple[str, ...]]:
    """pre(a) on the perceived predicates: the schema's HasOrientation atoms on j1..jn, grounded
    with the step's arguments (the reference joint j0 of bounded absolute problems is static)."""
    task = vocabulary.task
    action = vocabulary.render(rotation, state)
    upstream = rotation.moving is MovingSide.UPSTREAM
    opts = DomainOptions(task.formulation, upstream, task.object.bounded)
    schema = describe_domain(opts).action(action.name)
    return fluent_preconditions(schema, action.args, task.object.n)
