"""One VAL run of a 5-link plan: plain ``subprocess.run``, ``run_process`` fresh, and on a spare.

Run: .venv/bin/python benchmarks/val_process.py [--runs 30] [--pause-ms 60]

``run_process`` starts a supervisor (``planning/supervise.py``) per run; after ``prestart()`` a
thread's run goes to a supervisor started ahead (a *spare*) and the next one is started after it.
The three variants run interleaved (plain, fresh, spare, plain, …) after one warm-up round, so a
drift of the shared machine's speed falls on all alike; ``--pause-ms`` between runs is the time a
spare has to start (a cooperation loop's decisions are that far apart, or farther). "program"
is VAL's own wall time as the supervisor measured it (from its fork to the program's exit).
"""

from __future__ import annotations

import argparse
import os
import platform
import queue
import random
import statistics
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

from planhrc.bench.scale import Option, random_task
from planhrc.model.configuration import Frame
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.plans import format_plan
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.process import ProcessResult, prestart, run_process
from planhrc.planning.val import VAL_MEMORY_MB, val_binary


class _SpareThread:
    """A thread that asked for spares; runs are handed to it (a spare serves its own thread)."""

    def __init__(self) -> None:
        self.jobs: queue.Queue[Callable[[], object] | None] = queue.Queue()
        self.done: queue.Queue[object] = queue.Queue()
        self.thread = threading.Thread(target=self._loop, name="spare-runs")
        self.thread.start()

    def _loop(self) -> None:
        prestart()
        while (job := self.jobs.get()) is not None:
            self.done.put(job())

    def call(self, job: Callable[[], object]) -> object:
        self.jobs.put(job)
        return self.done.get()

    def close(self) -> None:
        self.jobs.put(None)
        self.thread.join()


def _stats(values: list[float]) -> str:
    ordered = sorted(values)
    p95 = ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]
    return f"{statistics.median(ordered):7.1f} {p95:7.1f}"


def main() -> None:
    """Print median and p95 milliseconds per variant."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--pause-ms", type=float, default=60.0)
    args = ap.parse_args()
    task = random_task(
        random.Random(5), 5, 12, Option(False, Frame("relative"), False, False, False)
    )
    enc = Encoding.native(task)
    plan = BuiltinPlanner().solve(enc, 60)
    with tempfile.TemporaryDirectory(prefix="planhrc-bench-") as tmp:
        d = Path(tmp)
        (d / "domain.pddl").write_text(enc.domain)
        (d / "problem.pddl").write_text(enc.problem)
        (d / "plan").write_text(format_plan(plan.actions))
        argv = [str(val_binary()), "domain.pddl", "problem.pddl", "plan"]

        def supervised() -> ProcessResult:
            return run_process(argv, cwd=d, timeout_s=60, memory_mb=VAL_MEMORY_MB, cleanup=d)

        spare_thread = _SpareThread()
        variants: dict[str, Callable[[], object]] = {
            "subprocess.run (no supervisor)": lambda: subprocess.run(
                argv, cwd=d, capture_output=True
            ),
            "run_process, fresh supervisor": supervised,
            "run_process, spare supervisor": lambda: spare_thread.call(supervised),
        }
        times: dict[str, list[float]] = {name: [] for name in variants}
        program: dict[str, list[float]] = {name: [] for name in variants}
        try:
            for i in range(args.runs + 1):
                for name, run in variants.items():
                    time.sleep(args.pause_ms / 1000)
                    t0 = time.perf_counter()
                    res = run()
                    wall = (time.perf_counter() - t0) * 1000
                    if i:
                        times[name].append(wall)
                        if isinstance(res, ProcessResult):
                            program[name].append(res.wall_s * 1000)
        finally:
            spare_thread.close()
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs, {args.runs} runs each")
    print(f"{'variant':32} | median ms  p95 ms | program: median ms  p95 ms")
    for name in variants:
        prog = _stats(program[name]) if program[name] else "      -       -"
        print(f"{name:32} | {_stats(times[name]):>16} | {prog:>24}")


if __name__ == "__main__":
    main()
