"""Ground PDDL actions and the contract that maps them to and from rotations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from planhrc.model.configuration import Configuration
from planhrc.model.rotation import Rotation


@dataclass(frozen=True)
class GroundAction:
    """An action name and its arguments, compared case-insensitively as PDDL does."""

    name: str
    args: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", self.name.lower())
        object.__setattr__(self, "args", tuple(a.lower() for a in self.args))

    def __str__(self) -> str:
        return "(" + " ".join((self.name, *self.args)) + ")"


class Vocabulary(Protocol):
    """How one domain writes rotations: render a step from a state, interpret a ground action."""

    def render(self, rotation: Rotation, state: Configuration) -> GroundAction:
        """The ground action performing ``rotation`` from ``state``."""
        ...

    def interpret(self, action: GroundAction) -> Rotation:
        """The rotation a ground action performs; raises PDDLError if it is not one."""
        ...


def render_plan(
    vocabulary: Vocabulary, initial: Configuration, plan: tuple[Rotation, ...]
) -> tuple[GroundAction, ...]:
    """Ground actions for a whole plan, replaying it from the initial configuration."""
    from planhrc.model.rotation import apply_rotation

    out = []
    state = initial
    for r in plan:
        out.append(vocabulary.render(r, state))
        state = apply_rotation(state, r)
    return tuple(out)
