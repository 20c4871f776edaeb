"""How long VAL takes to judge the built-in planner's plans as links grow (both formulations).

Run: .venv/bin/python benchmarks/val_absolute.py [--links 5,10,20,50,100,200] [--orientations 72]
     [--timeout 120]

One random full-goal task per size (seeded); VAL runs once per plan, in segments if the plan is
longer than VAL can read. The absolute formulation's conditional effects make VAL's time grow
much faster than the plan: each step's forall ranges over every joint and orientation.
"""

from __future__ import annotations

import argparse
import platform
import random
import time

from planhrc.bench.scale import Option, random_task
from planhrc.model.configuration import Frame
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.val import validate_plan


def main() -> None:
    """Print VAL's wall time per size and formulation."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--links", default="5,10,20,50,100,200")
    ap.add_argument("--orientations", type=int, default=72)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--formulations", default="absolute,relative")
    args = ap.parse_args()
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print("formulation links steps problem_kB | VAL s  verdict")
    for name in args.formulations.split(","):
        frame = Frame(name)
        for n in (int(x) for x in args.links.split(",")):
            task = random_task(
                random.Random(n), n, args.orientations, Option(False, frame, False, False, False)
            )
            enc = Encoding.native(task)
            result = BuiltinPlanner().solve(enc, 60)
            t0 = time.perf_counter()
            v = validate_plan(enc.domain, enc.problem, result.actions, timeout_s=args.timeout)
            wall = time.perf_counter() - t0
            verdict = {True: "valid", False: "INVALID", None: f"none ({v.note})"}[v.valid]
            print(
                f"{name:11} {n:5} {result.length:5} {len(enc.problem) / 1000:10.0f} | "
                f"{wall:6.2f} {verdict}",
                flush=True,
            )
            if v.valid is None:
                break


if __name__ == "__main__":
    main()
