"""Rendering plan results: JSON for machines, a rich table for people, files for tools."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from planhrc.formats import VERSIONS
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.plans import format_plan
from planhrc.planning.quality import plan_quality
from planhrc.planning.result import PlanResult, Status

if TYPE_CHECKING:
    from rich.console import Console


def result_json(result: PlanResult, encoding: Encoding) -> dict[str, Any]:
    """The JSON object of ``plan --json`` and ``solve --json``."""
    steps: list[dict[str, Any]]
    if encoding.task is None:  # any PDDL: the plan in the file's own actions
        steps = [{"pddl": str(a)} for a in result.actions]
    else:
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
        "schema_version": VERSIONS["plan-result"],  # planhrc/data/schemas/plan-result.schema.json
        "status": result.status.value,
        "planner": result.planner,
        "length": result.length,
        "optimal": result.optimal,
        "valid": result.valid,
        "val_note": result.validation.note,
        **physical_json(result),
        "time_s": round(result.time_s, 6),
        "cpu_s": round(result.cpu_s, 6),
        "reason": result.reason,
        "encoding": encoding.kind,
        "quality": plan_quality(result.plan).as_dict()
        if result.has_plan and encoding.task is not None
        else None,
        "plan": steps,
    }


def physical_json(result: PlanResult) -> dict[str, Any]:
    """``feasible`` (None for the abstract model) and, when false, where and which links."""
    ph = result.physical
    out: dict[str, Any] = {"feasible": ph.feasible if ph is not None else None}
    if ph is not None and not ph.feasible:
        out["infeasible"] = {
            "step": None if ph.step is None or ph.step < 0 else ph.step + 1,
            "contact": ph.contact.as_dict() if ph.contact is not None else None,
            "text": ph.describe(),
        }
    if ph is not None and ph.relaxed_length is not None:
        out["collision_ignoring_length"] = ph.relaxed_length
    return out


def print_json(data: dict[str, Any]) -> None:
    """One JSON object on stdout."""
    print(json.dumps(data))


def print_human(result: PlanResult, encoding: Encoding, console: Console) -> None:
    """A table of steps and a one-line summary."""
    task = encoding.task
    if task is None:
        _print_pddl(result, encoding, console)
        return
    console.print(
        f"[bold]{task.name}[/]: {task.object.n} links, |O| = {task.object.orientations.size}, "
        f"{encoding.kind}, initial {task.initial.describe()} → goal {task.goal.describe()}"
    )
    if result.has_plan:
        from rich.table import Table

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
            + _physical_text(result)
        )
        if result.status is not Status.SOLVED_OPTIMALLY and result.reason:
            console.print(f"[yellow]{result.status.value}[/]: {result.reason}")
    else:
        console.print(f"[yellow]{result.status.value}[/] ({result.planner}): {result.reason}")


def _physical_text(result: PlanResult) -> str:
    ph = result.physical
    if ph is None:
        return "; collisions ignored (abstract model)"
    if ph.feasible:
        return "; [green]physically feasible[/]"
    return f"; [red]physically INFEASIBLE[/] ({ph.describe()})"


_VERDICT = {True: "[green]VAL: valid[/]", False: "[red]VAL: INVALID[/]", None: "VAL: no verdict"}


def _print_pddl(result: PlanResult, encoding: Encoding, console: Console) -> None:
    """A plan for PDDL that states no articulated object: its steps as the file writes them."""
    from rich.markup import escape

    console.print(f"[bold]{encoding.kind}[/]: {escape(encoding.unsupported)}")
    if not result.has_plan:
        console.print(f"[yellow]{result.status.value}[/] ({result.planner}): {result.reason}")
        return
    for i, a in enumerate(result.actions, start=1):
        console.print(f"{i:>4} {escape(str(a))}")
    console.print(
        f"{result.status.value} by {result.planner}: {result.length} steps, "
        f"{result.time_s * 1000:.2f} ms; {_VERDICT[result.valid]}"
        + (f" ({escape(result.validation.note)})" if result.validation.note else "")
    )


def write_outputs(out: Path, result: PlanResult, encoding: Encoding) -> None:
    """domain.pddl, problem.pddl and the plan (IPC) into a directory."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "domain.pddl").write_text(encoding.domain)
    (out / "problem.pddl").write_text(encoding.problem)
    if result.has_plan:
        (out / "plan.txt").write_text(format_plan(result.actions))
    (out / "result.json").write_text(json.dumps(result_json(result, encoding), indent=2) + "\n")
