"""Configurations and goals read back from the ABox's states (a reopened or a planned ABox)."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from planhrc.errors import InvalidValueError
from planhrc.knowledge.state import State
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.task import Formulation
from planhrc.pddl.names import joint_name, orientation_name


class StateReader:
    """Reads HasOrientation facts of j1..jn as configurations of one object and formulation."""

    def __init__(self, obj: ArticulatedObject, formulation: Formulation) -> None:
        self.object = obj
        self.formulation = formulation
        self._index = {orientation_name(a): i for i, a in enumerate(obj.orientations.angles)}
        self._joints = [joint_name(k) for k in range(1, obj.n + 1)]

    def configuration(self, facts: State) -> Configuration | None:
        """The configuration the facts state, or None when a joint is missing or out of O."""
        by_joint = {f[2]: f[1] for f in facts if f[0] == "hasorientation"}
        if any(j not in by_joint or by_joint[j] not in self._index for j in self._joints):
            return None
        indices = tuple(self._index[by_joint[j]] for j in self._joints)
        try:
            return Configuration(self.object, self.formulation.frame, indices)
        except InvalidValueError:
            return None

    def configurations(
        self, expected: Sequence[State], initial: Configuration
    ) -> tuple[Configuration, ...]:
        """The configuration of each expected state, in the initial configuration's frame."""
        out = []
        for i, se in enumerate(expected):
            c = self.configuration(se)
            if c is None:
                raise InvalidValueError(f"state_e{i + 1} is not a configuration of the object")
            out.append(c.to(initial.frame))
        return tuple(out)

    def goal(self, facts: State) -> Goal:
        """The (possibly partial) goal the facts state."""
        by_joint = {f[2]: self._index[f[1]] for f in facts if f[0] == "hasorientation"}
        targets = tuple(by_joint.get(j) for j in self._joints)
        return Goal(self.object, self.formulation.frame, targets)


def degrees_of(name: str) -> Fraction | None:
    """The angle an orientation's name gives (``angle22_5`` → 22.5), for angles outside O."""
    text = name.removeprefix("angle").replace("_", ".")
    try:
        return Fraction(text)
    except ValueError:
        return None
