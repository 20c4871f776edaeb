"""``bench`` on an embedded Dask cluster: dispatch overhead, throughput on 1 and 2 workers, a fault.

Run: .venv/bin/python benchmarks/cluster_dispatch.py [--runs 40] [--spin 1.0]

- Overhead: a planner that exits at once (``true``) on one worker: how long its core stays idle
  between one run and the next (Dask's task stream), median and p90 (target: median ≤ 20 ms);
  and a run's wall time there and in this process.
- Throughput: a planner that burns ``--spin`` CPU seconds, the same grid on one worker and on two
  (target on a 2-core machine: two ≥ 1.8 × one).
- Fault: two workers, one SIGKILLed mid-run (its nanny starts it again): rows lost and repeated
  (target: 0 and 0).

Each prints the machine's load, since the machine may be shared.
"""

from __future__ import annotations

import argparse
import itertools
import os
import signal
import statistics
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

from planhrc.bench import machine
from planhrc.bench.cluster import connect, dispatch
from planhrc.bench.runner import BenchConfig, Job, Row, run_bench
from planhrc.bench.table import key_of, open_table, read_rows
from planhrc.model.task import Formulation
from planhrc.planners.registry import get_planner

SPIN = """import sys, time
end = time.process_time() + float(sys.argv[4])
while time.process_time() < end:
    pass
"""


def _config(planner: str, runs: int) -> BenchConfig:
    return BenchConfig([4], [3], 0, [Formulation.RELATIVE], [planner], runs, 60.0, validate=False)


def _on_cluster(config: BenchConfig, csv: Path, workers: int) -> tuple[float, list[float]]:
    """Wall time of the grid on ``workers`` embedded workers, and the idle gaps of their core
    between one run and the next (Dask's task stream: compute intervals on each worker)."""
    from distributed import get_task_stream

    with connect(None, workers, 30.0) as client:
        client.wait_for_workers(workers)
        client.run(lambda: None)  # warm: the workers have imported what a run needs
        with open_table(csv, config.seed) as table, get_task_stream(client) as stream:
            start = time.perf_counter()
            dispatch(client, config, table, lambda text: None)
            wall = time.perf_counter() - start
    spans: dict[str, list[tuple[float, float]]] = {}
    for task in stream.data:
        for part in task["startstops"]:
            if part["action"] == "compute":
                spans.setdefault(task["worker"], []).append((part["start"], part["stop"]))
    gaps = []
    for intervals in spans.values():
        intervals.sort()
        gaps += [b[0] - a[1] for a, b in itertools.pairwise(intervals)]
    return wall, gaps


def overhead(runs: int, tmp: Path) -> None:
    planner = "command:true {domain} {problem} {plan}"
    config = _config(planner, runs)
    local: list[float] = []
    last = [time.perf_counter()]

    def tick(job: Job, row: Row) -> None:
        now = time.perf_counter()
        local.append(now - last[0])
        last[0] = now

    run_bench(_config(planner, 3), tmp / "warm.csv", {planner: get_planner(planner)})
    last[0] = time.perf_counter()
    run_bench(config, tmp / "local.csv", {planner: get_planner(planner)}, tick)
    wall, gaps = _on_cluster(config, tmp / "one.csv", 1)
    gaps.sort()
    print(
        f"overhead: {runs} runs of `true` on one worker, {wall / runs * 1000:.1f} ms a run "
        f"(in this process {statistics.median(local) * 1000:.1f} ms); the core idle between "
        f"runs: median {statistics.median(gaps) * 1000:.1f} ms, p90 "
        f"{gaps[int(0.9 * (len(gaps) - 1))] * 1000:.1f} ms (load {machine.load():.2f})"
    )


def throughput(runs: int, spin: float, tmp: Path) -> None:
    script = tmp / "spin.py"
    script.write_text(SPIN)
    planner = f"command:{sys.executable} {script} {{domain}} {{problem}} {{plan}} {spin}"
    config = _config(planner, runs)
    one, _ = _on_cluster(config, tmp / "t1.csv", 1)
    two, _ = _on_cluster(config, tmp / "t2.csv", 2)
    print(
        f"throughput: {runs} runs of {spin:g} CPU s; one worker {runs / one:.3f} runs/s, "
        f"two workers {runs / two:.3f} runs/s: {one / two:.2f}x (load {machine.load():.2f})"
    )


def fault(runs: int, tmp: Path) -> None:
    script = tmp / "sleep.py"
    script.write_text("import sys, time\ntime.sleep(float(sys.argv[4]))\n")
    planner = f"command:{sys.executable} {script} {{domain}} {{problem}} {{plan}} 1.0"
    config = _config(planner, runs)
    csv = tmp / "fault.csv"
    with connect(None, 2, 30.0) as client:
        client.wait_for_workers(2)
        pids = client.run(os.getpid)
        victim = next(iter(pids.values()))

        def kill_later() -> None:
            time.sleep(2.5)
            os.kill(victim, signal.SIGKILL)

        threading.Thread(target=kill_later, daemon=True).start()
        with open_table(csv, config.seed) as table:
            dispatch(client, config, table, lambda text: None)
    counts = Counter(key_of(r) for r in read_rows(csv))
    lost = config.total - len(counts)
    repeated = sum(n - 1 for n in counts.values())
    tries = Counter(r["tries"] for r in read_rows(csv))
    print(f"fault: {config.total} runs, one worker SIGKILLed at 2.5 s: {lost} lost, "
          f"{repeated} repeated; tries {dict(tries)}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--spin", type=float, default=1.0, help="CPU seconds a throughput run")
    args = parser.parse_args()
    print(f"{machine.cpu_model()}, {machine.cores()} CPUs, load {machine.load():.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        overhead(args.runs, Path(tmp))
        throughput(max(8, args.runs // 2), args.spin, Path(tmp))
        fault(12, Path(tmp))


if __name__ == "__main__":
    main()
