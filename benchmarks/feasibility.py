"""The feasible planner on the paper's 170-instance grid, start and goal drawn free of contacts.

    python benchmarks/feasibility.py [--timeout 1] [--seed 0] [--csv out.csv] [--picture out.png]

Prints, per the issue-10 targets: how many instances are solved optimally-feasible within the
budget, the median and p95 time in process, how many collision-ignoring optima were infeasible,
and the mean extra length of the feasible optimum over the collision-ignoring one.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import time
from pathlib import Path

from rich.progress import track

from planhrc.bench.grid import grid
from planhrc.model.geometry import Feasibility
from planhrc.model.task import Formulation
from planhrc.planning.feasible import SearchStatus, plan_feasible


def main() -> None:
    """Run the grid and print the numbers."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=1.0, help="seconds per instance")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--links", type=int, nargs=2, default=(4, 20), metavar=("LO", "HI"))
    ap.add_argument("--csv", type=Path)
    ap.add_argument("--picture", type=Path, help="PNG: time per instance against links")
    args = ap.parse_args()
    lo, hi = args.links
    rows = []
    load_before = os.getloadavg()[0]
    for inst in track(
        list(grid(range(lo, hi + 1), range(3, 13), args.seed, physical=True)), "instances"
    ):
        task = inst.task(Formulation.RELATIVE)
        assert task.geometry is not None
        feas = Feasibility(task.object, task.geometry)
        t0, c0 = time.perf_counter(), time.process_time()
        out = plan_feasible(task, feas, args.timeout)
        dt, cpu = time.perf_counter() - t0, time.process_time() - c0
        rows.append(
            {
                "instance": inst.label,
                "links": inst.links,
                "orientations": inst.orientations,
                "status": out.status.value,
                "time_s": dt,
                "cpu_s": cpu,
                "length": len(out.plan) if out.plan is not None else None,
                "relaxed_length": out.relaxed_length,
                "relaxed_feasible": out.relaxed_feasible,
                "lower_bound": out.lower_bound,
                "expanded": out.expanded,
            }
        )
    n = len(rows)
    optimal = [r for r in rows if r["status"] == SearchStatus.OPTIMAL.value]
    times = sorted(r["time_s"] for r in rows)
    infeasible_relaxed = [r for r in rows if r["relaxed_feasible"] is False]
    extra = [
        r["length"] - r["relaxed_length"]
        for r in optimal
        if r["length"] is not None and r["relaxed_length"] is not None
    ]
    print(
        f"machine: {_cpu_name()}, {os.cpu_count()} CPUs, python {platform.python_version()}; "
        f"load average {load_before:.2f} before, {os.getloadavg()[0]:.2f} after"
    )
    print(f"instances: {n} (links {lo}..{hi} x orientations 3..12, seed {args.seed})")
    print(
        f"solved optimally-feasible within {args.timeout:g} s: {len(optimal)}/{n} "
        f"({100 * len(optimal) / n:.1f} %)"
    )
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    print("statuses:", ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())))
    print(
        f"time per instance: median {1000 * statistics.median(times):.1f} ms, "
        f"p95 {1000 * times[int(0.95 * (n - 1))]:.1f} ms, max {1000 * times[-1]:.1f} ms "
        f"(process CPU time: median {1000 * statistics.median(r['cpu_s'] for r in rows):.1f} ms)"
    )
    print(
        f"collision-ignoring optimum infeasible: {len(infeasible_relaxed)}/{n}; "
        f"feasible optimum longer on {sum(1 for e in extra if e > 0)}; "
        f"mean extra length {statistics.fmean(extra) if extra else 0:.2f} steps "
        f"(over the {len(extra)} proven optima)"
    )
    at_bound = sum(1 for r in optimal if r["length"] == r["lower_bound"])
    print(
        f"proven optima as long as the fold-cut lower bound: {at_bound}/{len(optimal)} "
        f"(the rest longer by a proof of A*)"
    )
    found = [r for r in rows if r["status"] == SearchStatus.FOUND.value and r["relaxed_length"]]
    if found:
        ratio = statistics.fmean(r["length"] / r["relaxed_length"] for r in found)
        print(
            f"not proven but a feasible plan returned: {len(found)}; its length / the "
            f"collision-ignoring lower bound: mean {ratio:.2f}"
        )
    by_links: dict[int, list[dict[str, object]]] = {}
    for r in rows:
        by_links.setdefault(int(r["links"]), []).append(r)
    print("links: proven/instances, median ms")
    for k, rs in sorted(by_links.items()):
        ok = sum(1 for r in rs if r["status"] == SearchStatus.OPTIMAL.value)
        med = statistics.median(float(r["time_s"]) for r in rs)  # type: ignore[arg-type]
        print(f"  {k:2d}: {ok}/{len(rs)}, {1000 * med:.1f}")
    print("link bands: proven/instances")
    for a, b in ((4, 5), (6, 9), (10, 20)):
        rs = [r for r in rows if a <= int(r["links"]) <= b]  # type: ignore[call-overload]
        if rs:
            ok = sum(1 for r in rs if r["status"] == SearchStatus.OPTIMAL.value)
            print(f"  {a}-{b}: {ok}/{len(rs)}")
    if args.csv is not None:
        with args.csv.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    if args.picture is not None:
        _picture(rows, args.picture, args.timeout)


def _cpu_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what ``platform`` knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _picture(rows: list[dict[str, object]], path: Path, timeout: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    colours = {"optimal": "#2e7d32", "found": "#f9a825", "timeout": "#c62828", "unsolvable": "#555"}
    for status, colour in colours.items():
        sel = [r for r in rows if r["status"] == status]
        ax.scatter(
            [int(r["links"]) for r in sel],  # type: ignore[call-overload]
            [float(r["time_s"]) for r in sel],  # type: ignore[arg-type]
            s=12,
            c=colour,
            label=f"{status} ({len(sel)})",
        )
    ax.axhline(timeout, color="#999", linestyle="--", linewidth=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("links")
    ax.set_ylabel("time (s)")
    ax.set_title("Feasible planner on the 170-instance grid (relative)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
