"""Time the exact planner at 20 links × 12 orientations for every option (prints a table).

Run: .venv/bin/python benchmarks/exact_options.py [--tasks 30] [--seed 1]
"""

from __future__ import annotations

import argparse
import platform
import random
import statistics
import time

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.planning.exact import plan_exact
from planhrc.planning.task import Formulation, PlanningTask

CASES = [
    # upstream, frame, partial, anchored, bounded
    (False, Frame.RELATIVE, False, False, False),
    (True, Frame.RELATIVE, False, False, False),
    (True, Frame.RELATIVE, True, False, False),
    (False, Frame.ABSOLUTE, False, False, False),
    (True, Frame.ABSOLUTE, False, False, False),
    (True, Frame.ABSOLUTE, True, False, False),
    (True, Frame.ABSOLUTE, True, True, True),
    (False, Frame.RELATIVE, True, True, True),
]


def _task(
    rng: random.Random, up: bool, frame: Frame, partial: bool, anchored: bool, bounded: bool
) -> PlanningTask:
    o = OrientationSet.uniform(12)
    limits = [None] + [JointLimits.parse("-90:90")] * 19 if bounded else None
    obj = ArticulatedObject.chain(20, o, anchored=anchored, limits=limits)
    init = [rng.choice(r.positions) for r in obj.ranges]
    goal = [rng.choice(r.positions) for r in obj.ranges]
    if not up and not anchored:
        goal[0] = init[0]
    c = Configuration(obj, Frame.RELATIVE, tuple(init))
    g = Goal(obj, Frame.RELATIVE, tuple(goal))
    if frame is Frame.ABSOLUTE:
        c, g = c.to(Frame.ABSOLUTE), g.to(Frame.ABSOLUTE)
    if partial:
        g = Goal(obj, g.frame, tuple(t if k % 3 == 0 else None for k, t in enumerate(g.targets)))
    f = Formulation.ABSOLUTE if frame is Frame.ABSOLUTE else Formulation.RELATIVE
    return PlanningTask(obj, c, g, f, MotionModel.for_object(obj, upstream=up))


def main() -> None:
    """Print median and max milliseconds per option combination."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print("upstream frame    partial anchored bounded | median ms   max ms")
    for case in CASES:
        times = []
        for _ in range(args.tasks):
            task = _task(rng, *case)
            t0 = time.perf_counter()
            plan_exact(task)
            times.append((time.perf_counter() - t0) * 1000)
        up, frame, partial, anchored, bounded = case
        print(
            f"{up!s:8} {frame.value:9} {partial!s:7} {anchored!s:8} {bounded!s:7} | "
            f"{statistics.median(times):9.2f} {max(times):8.2f}"
        )


if __name__ == "__main__":
    main()
