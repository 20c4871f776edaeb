"""The paper's benchmark instances x−y: x links (4..20), y orientations (3..12), seeded (SPEC §7)."""

from __future__ import annotations

import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.planning.task import Formulation, PlanningTask


@dataclass(frozen=True)
class Instance:
    """One x−y instance: the same task stated in both formulations."""

    links: int
    orientations: int
    seed: int
    initial: tuple[int, ...]
    goal: tuple[int, ...]

    @property
    def label(self) -> str:
        """``8-4``."""
        return f"{self.links}-{self.orientations}"

    def task(self, formulation: Formulation) -> PlanningTask:
        """The task in a formulation; relative joint angles drawn at random, base j1 kept."""
        obj = ArticulatedObject.chain(self.links, OrientationSet.uniform(self.orientations))
        init = Configuration(obj, Frame.RELATIVE, self.initial)
        goal = Goal(obj, Frame.RELATIVE, self.goal)
        if formulation is Formulation.ABSOLUTE:
            init, goal = init.to(Frame.ABSOLUTE), goal.to(Frame.ABSOLUTE)
        return PlanningTask(
            obj, init, goal, formulation, MotionModel.for_object(obj), name=f"i{self.label}"
        )


def make_instance(links: int, orientations: int, seed: int) -> Instance:
    """Random initial and goal configurations; the free base link l1 keeps its angle."""
    rng = random.Random(f"planhrc-{links}-{orientations}-{seed}")
    base = rng.randrange(orientations)
    init = (base, *(rng.randrange(orientations) for _ in range(links - 1)))
    goal = (base, *(rng.randrange(orientations) for _ in range(links - 1)))
    return Instance(links, orientations, seed, init, goal)


def grid(
    links: Sequence[int] = range(4, 21),
    orientations: Sequence[int] = range(3, 13),
    seed: int = 0,
) -> Iterator[Instance]:
    """The 17 × 10 = 170 instances of the paper's protocol (or any sub-grid)."""
    for x in links:
        for y in orientations:
            yield make_instance(x, y, seed)
