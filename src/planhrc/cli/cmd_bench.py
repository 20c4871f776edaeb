"""``planhrc bench`` and ``planhrc planners``: planners over the paper's instance grid (SPEC §7)."""

from __future__ import annotations

import argparse
import csv
import statistics
import time
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from planhrc.cli.parsing import csv_values, int_range
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import available_planners, get_planner
from planhrc.planning.service import plan_and_validate
from planhrc.planning.task import Formulation


def register(sub: Any) -> None:
    """Add the ``bench`` and ``planners`` subcommands."""
    p = sub.add_parser("bench", help="time planners over the paper's instance grid (SPEC §7)")
    p.add_argument("--links", type=int_range, default=list(range(4, 21)), help="e.g. 4..20")
    p.add_argument("--orientations", type=int_range, default=list(range(3, 13)), help="e.g. 3..12")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--formulations", type=csv_values, default=["relative", "absolute"])
    p.add_argument("--planners", type=csv_values, default=["builtin"])
    p.add_argument("--runs", type=int, default=10, help="repetitions per instance")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per run")
    p.add_argument("--validate", action="store_true", help="also run VAL on every plan")
    p.add_argument("--csv", type=Path, help="write one row per run")
    p.set_defaults(run=cmd_bench)
    q = sub.add_parser("planners", help="list planner backends and whether they are available")
    q.set_defaults(run=cmd_planners)


def cmd_planners(args: argparse.Namespace, console: Console) -> int:
    """``planhrc planners``."""
    table = Table("planner", "description")
    for name, desc in sorted(available_planners().items()):
        table.add_row(name, desc)
    console.print(table)
    return 0


def cmd_bench(args: argparse.Namespace, console: Console) -> int:
    """``planhrc bench``: times per instance, formulation and planner."""
    from planhrc.bench.grid import grid

    formulations = [Formulation(f) for f in args.formulations]
    backends = [get_planner(p) for p in args.planners]
    instances = list(grid(args.links, args.orientations, args.seed))
    rows: list[dict[str, object]] = []
    total = len(instances) * len(formulations) * len(backends) * args.runs
    with Progress(console=console, transient=True) as progress:
        bar = progress.add_task("benchmark", total=total)
        for inst in instances:
            for f in formulations:
                enc = Encoding.native(inst.task(f))
                for b in backends:
                    for run in range(args.runs):
                        t0 = time.perf_counter()
                        res = plan_and_validate(enc, b, args.timeout, validate=args.validate)
                        wall = time.perf_counter() - t0
                        rows.append(
                            {
                                "instance": inst.label,
                                "links": inst.links,
                                "orientations": inst.orientations,
                                "formulation": f.value,
                                "planner": b.name,
                                "run": run,
                                "status": res.status.value,
                                "time_s": res.time_s,
                                "wall_s": wall,
                                "length": res.length,
                                "valid": res.valid,
                            }
                        )
                        progress.advance(bar)
    if args.csv is not None:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with args.csv.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    table = Table("formulation", "planner", "solved", "mean ms", "median ms", "max ms", "var ms²")
    for f in formulations:
        for b in backends:
            sel = [r for r in rows if r["formulation"] == f.value and r["planner"] == b.name]
            times = [float(str(r["time_s"])) * 1000 for r in sel]
            solved = {r["instance"] for r in sel if str(r["status"]).startswith("solved")}
            table.add_row(
                f.value,
                b.name,
                f"{len(solved)}/{len(instances)}",
                f"{statistics.fmean(times):.3f}",
                f"{statistics.median(times):.3f}",
                f"{max(times):.3f}",
                f"{statistics.pvariance(times):.5f}",
            )
    console.print(table)
    return 0
