"""Ground PDDL actions and the contract that maps them to and from rotations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from planhrc.model.configuration import Configuration
from planhrc.model.rotation import Rotation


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
