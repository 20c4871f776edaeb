"""Ground PDDL actions, the contract that maps them to and from rotations, and the generated
domains' vocabulary (which needs only the actions' names, not the domains' description)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

from planhrc.errors import PDDLError
from planhrc.model.configuration import Configuration
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.names import ACTIONS, joint_name, link_name, orientation_name


class StateView(Protocol):
    """The angles of the state a step starts from, looked up one joint at a time."""

    def relative(self, k: int) -> int:
        """θr_k as an orientation index (1-based)."""
        ...

    def absolute(self, k: int) -> int:
        """θa_k as an orientation index (1-based)."""
        ...


@dataclass(frozen=True)
class GroundAction:
    """An action name and its arguments, compared case-insensitively as PDDL does."""

    name: str
    args: tuple[str, ...]

    def __post_init__(self) -> None:
        if not self.name.islower():
            object.__setattr__(self, "name", self.name.lower())
        joined = "\x00".join(self.args)
        if joined != joined.lower():
            object.__setattr__(self, "args", tuple(joined.lower().split("\x00")))

    def __str__(self) -> str:
        return "(" + " ".join((self.name, *self.args)) + ")"


class Vocabulary(Protocol):
    """How one domain writes rotations: render a step from a state, interpret a ground action."""

    def render(self, rotation: Rotation, state: StateView) -> GroundAction:
        """The ground action performing ``rotation`` from ``state``."""
        ...

    def interpret(self, action: GroundAction) -> Rotation:
        """The rotation a ground action performs; raises PDDLError if it is not one."""
        ...


def render_plan(
    vocabulary: Vocabulary, initial: Configuration, plan: tuple[Rotation, ...]
) -> tuple[GroundAction, ...]:
    """Ground actions for a whole plan, following it from the initial configuration.

    The state is updated one joint at a time (:class:`ChainState`), so the cost is linear in the
    plan's length, not links × length; a step that leaves a joint's range raises.
    """
    from planhrc.model.chain import ChainState

    out = []
    state = ChainState(initial)
    for r in plan:
        out.append(vocabulary.render(r, state))
        state.apply(r)
    return tuple(out)


#: The generated domains' action names (lower case) by direction and moving side.
ACTION_NAMES = {
    (d, side): ACTIONS[d is Direction.CLOCKWISE, side is MovingSide.UPSTREAM].lower()
    for d in Direction
    for side in MovingSide
}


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
