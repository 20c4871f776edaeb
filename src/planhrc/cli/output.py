"""Rendering plan results: JSON for machines, a rich table for people, files for tools."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from planhrc.pddl.encoding import Encoding
from planhrc.pddl.plans import format_plan
from planhrc.planning.quality import plan_quality
from planhrc.planning.result import PlanResult


def result_json(result: PlanResult, encoding: Encoding) -> dict[str, Any]:
    """The JSON object of ``plan --json`` and ``solve --json``."""
    steps = [
        {
            "joint": r.joint,
            "direction": r.direction.value,
            "moving": r.moving.value,
            "pddl": str(a),
        }
        for r, a in zip(result.plan, result.actions, strict=True)
    ]
    return {
        "status": result.status.value,
        "planner": result.planner,
        "length": result.length,
        "optimal": result.optimal,
        "valid": result.valid,
        "val_note": result.validation.note,
        "time_s": round(result.time_s, 6),
        "cpu_s": round(result.cpu_s, 6),
        "reason": result.reason,
        "encoding": encoding.kind,
        "quality": plan_quality(result.plan).as_dict() if result.status.solved else None,
        "plan": steps,
    }


def print_json(data: dict[str, Any]) -> None:
    """One JSON object on stdout."""
    print(json.dumps(data))


def print_human(result: PlanResult, encoding: Encoding, console: Console) -> None:
    """A table of steps and a one-line summary."""
    task = encoding.task
    console.print(
        f"[bold]{task.name}[/]: {task.object.n} links, |O| = {task.object.orientations.size}, "
        f"{encoding.kind}, initial {task.initial.describe()} → goal {task.goal.describe()}"
    )
    if result.status.solved:
        table = Table(show_header=True, header_style="bold")
        for col in ("#", "joint", "direction", "moving", "PDDL"):
            table.add_column(col)
        for i, (r, a) in enumerate(zip(result.plan, result.actions, strict=True), start=1):
            table.add_row(str(i), f"j{r.joint}", r.direction.value, r.moving.value, str(a))
        if result.plan:
            console.print(table)
        q = plan_quality(result.plan)
        val = {True: "[green]VAL: valid[/]", False: "[red]VAL: INVALID[/]", None: "VAL: no verdict"}
        console.print(
            f"{result.status.value} by {result.planner}: {q.length} steps, {q.runs} runs, "
            f"{q.reversals} reversals, {result.time_s * 1000:.2f} ms; {val[result.valid]}"
            + (f" ({result.validation.note})" if result.validation.note else "")
        )
    else:
        console.print(f"[yellow]{result.status.value}[/] ({result.planner}): {result.reason}")


def write_outputs(out: Path, result: PlanResult, encoding: Encoding) -> None:
    """domain.pddl, problem.pddl and the plan (IPC) into a directory."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "domain.pddl").write_text(encoding.domain)
    (out / "problem.pddl").write_text(encoding.problem)
    if result.status.solved:
        (out / "plan.txt").write_text(format_plan(result.actions))
    (out / "result.json").write_text(json.dumps(result_json(result, encoding), indent=2) + "\n")
