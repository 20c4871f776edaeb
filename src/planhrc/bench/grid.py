"""The paper's benchmark instances x−y, x links and y orientations, seeded (docs/spec.md §7)."""

from __future__ import annotations

import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.geometry import Feasibility, Geometry
from planhrc.model.orientations import OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.model.task import Formulation, PlanningTask


@dataclass(frozen=True)
class Instance:
    """One x−y instance: the same task stated in both formulations."""

    links: int
    orientations: int
    seed: int
    initial: tuple[int, ...]
    goal: tuple[int, ...]
    physical: bool = False

    @property
    def label(self) -> str:
        """``8-4`` (``8-4f`` for the feasible variant, planned with the physical model)."""
        return f"{self.links}-{self.orientations}" + ("f" if self.physical else "")

    def task(self, formulation: Formulation) -> PlanningTask:
        """The task in a formulation; relative joint angles drawn at random, base j1 kept."""
        obj = ArticulatedObject.chain(self.links, OrientationSet.uniform(self.orientations))
        init = Configuration(obj, Frame.RELATIVE, self.initial)
        goal = Goal(obj, Frame.RELATIVE, self.goal)
        if formulation is Formulation.ABSOLUTE:
            init, goal = init.to(Frame.ABSOLUTE), goal.to(Frame.ABSOLUTE)
        return PlanningTask(
            obj,
            init,
            goal,
            formulation,
            MotionModel.for_object(obj),
            name=f"i{self.label}",
            geometry=Geometry() if self.physical else None,
        )


def make_instance(links: int, orientations: int, seed: int, physical: bool = False) -> Instance:
    """Random initial and goal configurations; the free base link l1 keeps its angle.

    ``physical`` draws both free of contacts (docs/spec.md §7, §8.1): each joint's angle is drawn
    among those that keep the links so far feasible, and a chain that runs into a dead end is drawn
    afresh.
    """
    rng = random.Random(f"planhrc-{links}-{orientations}-{seed}" + ("-f" if physical else ""))
    base = rng.randrange(orientations)
    if not physical:
        init = (base, *(rng.randrange(orientations) for _ in range(links - 1)))
        goal = (base, *(rng.randrange(orientations) for _ in range(links - 1)))
        return Instance(links, orientations, seed, init, goal)
    init = feasible_configuration(links, orientations, base, rng)
    goal = feasible_configuration(links, orientations, base, rng)
    return Instance(links, orientations, seed, init, goal, physical=True)


def feasible_configuration(
    links: int, orientations: int, base: int, rng: random.Random
) -> tuple[int, ...]:
    """Relative indices of a contact-free chain grown link by link (restarting at dead ends)."""
    o = OrientationSet.uniform(orientations)
    checks = [Feasibility(ArticulatedObject.chain(k, o)) for k in range(1, links + 1)]
    deg = [float(a) for a in o.angles]
    for _ in range(10_000):
        rel = [base]
        while len(rel) < links:
            k = len(rel) + 1
            options = list(range(orientations))
            rng.shuffle(options)
            for choice in options:
                angles, total = [], 0.0
                for r in (*rel, choice):
                    total = (total + deg[r]) % 360.0
                    angles.append(total)
                if checks[k - 1].state_contact(angles, (0.0, 0.0)) is None:
                    rel.append(choice)
                    break
            else:
                break
        if len(rel) == links:
            return tuple(rel)
    raise InvalidValueError(f"no contact-free {links}-link chain found with |O| = {orientations}")


def grid(
    links: Sequence[int] = range(4, 21),
    orientations: Sequence[int] = range(3, 13),
    seed: int = 0,
    physical: bool = False,
) -> Iterator[Instance]:
    """The 17 × 10 = 170 instances of the paper's protocol (or any sub-grid)."""
    for x in links:
        for y in orientations:
            yield make_instance(x, y, seed, physical)
