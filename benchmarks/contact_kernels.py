"""The crossover of the two contact tests: pure Python against numpy, checking one plan.

Run: .venv/bin/python benchmarks/contact_kernels.py [--repeat 20]

For n links and |O| = 12, the zigzag goal of benchmarks/cli_process.py (l1 at 0°, then 30° and
330° alternately; free of contacts) from the straight chain: the collision-ignoring optimum has
n − 1 motions, and its check (the initial state, then every motion) is timed with
:class:`~planhrc.model.scalar.ScalarFeasibility` and with numpy's
:class:`~planhrc.model.geometry.Feasibility` (median of ``--repeat``, tests built anew each time).
Also a spiral goal (every joint 30°: the plan runs into a contact), an accordion (150° and
210° alternately: the chain folded tight, every link near many others), and numpy's import time in a
fresh interpreter. :func:`planhrc.model.contacts.contact_tests` uses pure Python while
links × (motions + 1) stays under ``SCALAR_WORK_COLD`` with numpy not loaded, and under
``SCALAR_WORK_WARM`` once it is.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.contacts import SCALAR_WORK_COLD, SCALAR_WORK_WARM
from planhrc.model.geometry import Feasibility
from planhrc.model.orientations import OrientationSet
from planhrc.model.scalar import ScalarFeasibility
from planhrc.model.task import PlanningTask
from planhrc.planning.exact import plan_exact
from planhrc.planning.feasible import check_plan


def _numpy_import_ms(runs: int = 5) -> float:
    code = "import time; t = time.perf_counter(); import numpy; print(time.perf_counter() - t)"
    env = {**os.environ, "_ROS_WHEELS_BOOTSTRAP_COMPLETE": "1"}
    out = [
        float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env=env, check=True).stdout) * 1000
        for _ in range(runs)
    ]  # fmt: skip
    return statistics.median(out)


def _time(
    make: type[ScalarFeasibility] | type[Feasibility], task: PlanningTask, plan: tuple, repeat: int
) -> tuple[float, object]:  # type: ignore[type-arg]
    times, verdict = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        check = check_plan(make(task.object), task.initial, plan)
        times.append((time.perf_counter() - t0) * 1000)
        verdict = (
            None if check is None else (check.index, check.contact.kind.value, check.contact.links)
        )
    return statistics.median(times), verdict


def main() -> None:
    """Print one row per object size."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--links", type=int, nargs="+", default=[3, 5, 8, 12, 20, 30, 40, 60, 80, 120])
    args = ap.parse_args()
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs")
    print(f"numpy import (fresh interpreter, median of 5): {_numpy_import_ms():.1f} ms")
    print(f"SCALAR_WORK_COLD = {SCALAR_WORK_COLD}, SCALAR_WORK_WARM = {SCALAR_WORK_WARM}")
    print(
        f"{'goal':8} {'links':>5} {'motions':>7} {'work':>6} | {'scalar ms':>9} {'numpy ms':>9} | same"
    )
    o = OrientationSet.uniform(12)
    for shape in ("zigzag", "spiral", "accordion"):
        for n in args.links:
            obj = ArticulatedObject.chain(n, o)
            if shape == "zigzag":
                goal = [0] + [1 if k % 2 else 11 for k in range(1, n)]
            elif shape == "spiral":
                goal = [0] + [1] * (n - 1)
            else:  # folded tight, 150° and 210° alternately: every link near many others
                goal = [0] + [5 if k % 2 else 7 for k in range(1, n)]
            task = PlanningTask(
                obj,
                Configuration(obj, Frame.RELATIVE, (0,) * n),
                Goal(obj, Frame.RELATIVE, tuple(goal)),
            )
            plan = plan_exact(task).plan
            assert plan is not None
            ts, vs = _time(ScalarFeasibility, task, plan, args.repeat)
            tn, vn = _time(Feasibility, task, plan, args.repeat)
            work = n * (len(plan) + 1)
            print(f"{shape:8} {n:5} {len(plan):7} {work:6} | {ts:9.2f} {tn:9.2f} | {vs == vn}")


if __name__ == "__main__":
    main()
