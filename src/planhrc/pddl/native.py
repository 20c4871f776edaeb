"""The paper's two formulations as PDDL text (Figures 6 and 7, SPEC §3), and their vocabulary.

The text is rendered from the declarative description in ``planhrc.pddl.formulations``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from planhrc.errors import PDDLError
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.actions import GroundAction, StateView
from planhrc.pddl.formulations import (
    ACTIONS,
    DomainOptions,
    describe_domain,
    fluent_preconditions,
    goal_facts,
    init_facts,
    objects,
    spell,
)
from planhrc.pddl.names import joint_name, link_name, orientation_name
from planhrc.pddl.schema import render_domain

__all__ = [
    "ACTION_NAMES",
    "DomainOptions",
    "NativeVocabulary",
    "generate_domain",
    "generate_problem",
    "normative_facts",
]

ACTION_NAMES = {
    (d, side): ACTIONS[d is Direction.CLOCKWISE, side is MovingSide.UPSTREAM].lower()
    for d in Direction
    for side in MovingSide
}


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


@dataclass(frozen=True)
class NativeVocabulary:
    """Ground actions of the generated domains: ?l1 is the moving link, ?l2 the held one."""

    task: PlanningTask

    @cached_property
    def _names(self) -> list[str]:
        return [orientation_name(a) for a in self.task.object.orientations.angles]

    @cached_property
    def _bounded(self) -> bool:
        return self.task.object.bounded

    @cached_property
    def _links(self) -> list[str]:
        return [link_name(k) for k in range(self.task.object.n + 1)]

    @cached_property
    def _joints(self) -> list[str]:
        return [joint_name(k) for k in range(self.task.object.n + 1)]

    def render(self, rotation: Rotation, state: StateView) -> GroundAction:
        """The ground action for a step from a state (O(1) look-ups of the angles it names)."""
        obj = self.task.object
        names = self._names
        k, sign = rotation.joint, rotation.direction.sign
        name = ACTION_NAMES[rotation.direction, rotation.moving]
        down = rotation.moving is MovingSide.DOWNSTREAM
        links = self._links
        held = links[k - 1] if down else links[k]
        moving = links[k] if down else links[k - 1]
        jk = self._joints[k]
        if self.task.formulation is Formulation.RELATIVE:
            rk = state.relative(k)
            if down:
                nxt = obj.ranges[k - 1].step(rk, sign)
                assert nxt is not None
                return GroundAction(name, (moving, held, jk, names[rk], names[nxt]))
            r1 = state.relative(1)
            nk = obj.ranges[k - 1].step(rk, -sign)
            n1 = obj.ranges[0].step(r1, sign)
            assert nk is not None and n1 is not None
            up_args = (moving, held, jk, "j1", names[rk], names[nk], names[r1], names[n1])
            return GroundAction(name, up_args)
        m = obj.orientations.size
        if down:
            ak = state.absolute(k)
            args = [moving, held, jk, names[ak], names[(ak + sign) % m]]
            if self._bounded:
                prev = names[state.absolute(k - 1)] if k >= 2 else names[0]
                args += [joint_name(k - 1), prev]
            return GroundAction(name, tuple(args))
        args = [moving, held, jk]
        if self._bounded:
            am, a1 = state.absolute(k - 1), state.absolute(1)
            args += [joint_name(k - 1), "j1", "j0"]
            args += [names[am], names[(am + sign) % m], names[state.absolute(k)]]
            args += [names[a1], names[(a1 + sign) % m], names[0]]
        return GroundAction(name, tuple(args))

    def interpret(self, action: GroundAction) -> Rotation:
        """The rotation of a ground action of the generated domain."""
        found = [key for key, name in ACTION_NAMES.items() if name == action.name]
        if not found:
            raise PDDLError(
                f"action {action.name!r} is not one of the domain's: " + ", ".join(ACTIONS.values())
            )
        if len(action.args) < 3 or not action.args[2].startswith("j"):
            raise PDDLError(f"{action}: the third argument must be the joint")
        try:
            k = int(action.args[2][1:])
        except ValueError:
            raise PDDLError(f"{action}: {action.args[2]!r} is not a joint j1..jn") from None
        self.task.object.check_joint(k)
        direction, side = found[0]
        return Rotation(k, direction, side)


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
