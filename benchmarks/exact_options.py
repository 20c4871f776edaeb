"""Time the exact planner for every option at one size (prints a table of medians).

Run: .venv/bin/python benchmarks/exact_options.py [--links 200] [--orientations 72] [--tasks 30]

``plan`` is ``plan_exact`` alone (the ``time_s`` that ``planhrc plan`` reports); ``+actions``
adds writing every step as a ground action of the generated domain.
"""

from __future__ import annotations

import argparse
import platform
import random
import statistics
import time

from planhrc.bench.scale import OPTIONS, random_task
from planhrc.pddl.actions import render_plan
from planhrc.pddl.native import NativeVocabulary
from planhrc.planning.exact import plan_exact


def main() -> None:
    """Print median and max milliseconds per option combination."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--links", type=int, default=20)
    ap.add_argument("--orientations", type=int, default=12)
    ap.add_argument("--tasks", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"{args.links} links x {args.orientations} orientations, {args.tasks} random tasks")
    print(f"{'option':32} | plan median ms   max ms | +actions median ms | steps")
    plan_exact(random_task(rng, 3, args.orientations, OPTIONS[-3]))  # imports numpy once
    for opt in OPTIONS:
        plan_ms, total_ms, steps = [], [], []
        for _ in range(args.tasks):
            task = random_task(rng, args.links, args.orientations, opt)
            t0 = time.perf_counter()
            out = plan_exact(task)
            t1 = time.perf_counter()
            render_plan(NativeVocabulary(task), task.initial, out.plan or ())
            t2 = time.perf_counter()
            plan_ms.append((t1 - t0) * 1000)
            total_ms.append((t2 - t0) * 1000)
            steps.append(len(out.plan or ()))
        print(
            f"{opt.label:32} | {statistics.median(plan_ms):11.2f} {max(plan_ms):8.2f} | "
            f"{statistics.median(total_ms):18.2f} | {statistics.median(steps):5.0f}"
        )


if __name__ == "__main__":
    main()
