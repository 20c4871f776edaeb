"""The live-loop benchmark: one ABox update per perception plus every compatibility check."""

from __future__ import annotations

import random
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import OrientationSet
from planhrc.model.rotation import (
    Direction,
    MotionModel,
    Rotation,
    apply_rotation,
    can_apply,
    replay,
)
from planhrc.model.task import Formulation
from planhrc.ontology.kb import OntologyKnowledgeBase


@dataclass(frozen=True)
class LoopTiming:
    """Milliseconds per iteration (perceive + compare against se_1..se_(N+1) and pre(a_j))."""

    links: int
    steps: int
    iterations: int
    median_ms: float
    p95_ms: float
    max_ms: float
    checks: int

    def describe(self) -> str:
        """One line."""
        return (
            f"{self.links} links, {self.steps}-step plan: {self.iterations} iterations, "
            f"median {self.median_ms:.3f} ms, p95 {self.p95_ms:.3f} ms, max {self.max_ms:.3f} ms "
            f"({self.checks} compatibility checks each)"
        )


def _walk(obj: ArticulatedObject, steps: int, rng: random.Random) -> tuple[Rotation, ...]:
    moves = [Rotation(k, d) for k in range(2, obj.n + 1) for d in Direction]
    config = Configuration(obj, Frame.RELATIVE, (0,) * obj.n)
    plan = []
    for _ in range(steps):
        r = rng.choice([m for m in moves if can_apply(config, m)])
        plan.append(r)
        config = apply_rotation(config, r)
    return tuple(plan)


def time_loop(
    links: int = 20,
    orientations: int = 12,
    steps: int = 40,
    iterations: int = 500,
    formulation: Formulation = Formulation.ABSOLUTE,
    path: Path | None = None,
    seed: int = 0,
) -> LoopTiming:
    """Time perceive() plus the checks against every expected state and the step's preconditions."""
    rng = random.Random(seed)
    obj = ArticulatedObject.chain(links, OrientationSet.uniform(orientations))
    plan = _walk(obj, steps, rng)
    configs = replay(Configuration(obj, Frame.RELATIVE, (0,) * links), plan)
    kb = OntologyKnowledgeBase(
        obj, path, formulation=formulation, motion=MotionModel.for_object(obj)
    )
    kb.set_goal(Goal.of(configs[-1]), formulation)
    kb.store_plan(configs[0], plan)
    expected = kb.expected()
    times = []
    for i in range(iterations):
        j = i % steps
        t0 = time.perf_counter()
        kb.perceive(configs[j], float(i))
        hits = [kb.compatible(se) for se in expected]
        kb.compatible(kb.preconditions(j))
        times.append((time.perf_counter() - t0) * 1000)
        assert hits[j], "the perceived state must be compatible with its expected state"
    kb.close()
    times.sort()
    return LoopTiming(
        links,
        steps,
        iterations,
        statistics.median(times),
        times[int(0.95 * (len(times) - 1))],
        times[-1],
        len(expected) + 1,
    )
