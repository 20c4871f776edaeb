"""A run's directory: its name from a label, its record for ``--resume``, one writer at a time."""

from __future__ import annotations

import argparse
import importlib.resources
import json
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, Any

from planhrc.errors import InvalidValueError, PlanhrcError
from planhrc.files import read_input_text
from planhrc.locks import exclusive
from planhrc.planners.registry import get_planner
from planhrc.sim.resume import (
    ResumePoint,
    read_events,
    read_run_record,
    remaining_script,
    resume_point,
    run_record,
)
from planhrc.sim.scenario import Scenario, ScenarioError, load_scenario, parse_scenario


def run_label(name: str) -> str:
    """A scenario name as one safe directory name: never a path, never hidden, never empty."""
    label = re.sub(r"[^A-Za-z0-9._-]+", "-", name).strip(".-")[:64]
    return label or "scenario"


def scenario_text(name_or_path: str) -> tuple[str, str]:
    """The YAML text of a scenario file or a shipped scenario, and where it came from."""
    path = Path(name_or_path)
    if (path.exists() and not path.is_dir()) or path.suffix in (".yaml", ".yml", ".json"):
        return read_input_text(path, "scenario", limit=1 << 20), str(path)
    root = importlib.resources.files("planhrc") / "data" / "scenarios"
    entry = root / f"{name_or_path}.yaml"
    if entry.is_file():
        return entry.read_text(), f"{name_or_path}.yaml"
    load_scenario(name_or_path)  # raises the one-line "no such scenario; shipped: ..." error
    raise InvalidValueError(f"no scenario {name_or_path!r}")


@dataclass(frozen=True)
class RunPlan:
    """What a run is about to do: the scenario, where it writes, and where it resumes from."""

    scenario: Scenario
    out: Path
    record: dict[str, Any]
    resuming: bool = False
    resume: ResumePoint | None = None  # filled in once the trace is read, under the lock

    @property
    def db(self) -> Path | None:
        """The knowledge base's SQLite file, when the run keeps it on disk."""
        value = self.record.get("db")
        return Path(value) if value else None


def _finished(out: Path) -> bool:
    """True when the directory's last run wrote its summary and was not interrupted."""
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and not summary.get("interrupted", False)


def _check_planner(scenario: Scenario, source: str) -> None:
    try:
        get_planner(scenario.planner)
    except PlanhrcError as exc:
        raise ScenarioError(f"{source}: planner: {exc}") from None


def fresh_run(args: argparse.Namespace, out: Path | None) -> RunPlan:
    """A new run of ``args.scenario`` (refusing to overwrite an unfinished one silently)."""
    text, source = scenario_text(args.scenario)
    scenario = parse_scenario(text, source)
    _check_planner(scenario, source)  # refused before anything is written
    out = out if out is not None else Path("planhrc-run") / run_label(scenario.name)
    if (out / "trace.jsonl").exists() and not _finished(out) and not args.overwrite:
        raise InvalidValueError(
            f"{out} holds an unfinished run; continue it with `planhrc run --resume {out}`, "
            "or pass --overwrite to start afresh"
        )
    db = getattr(args, "db", None)
    if db is not None and args.kb == "memory":
        raise InvalidValueError("--db keeps the ontology on disk; it cannot go with --kb memory")
    if db is not None and Path(db).is_file() and Path(db).stat().st_size > 0:
        from planhrc.ontology.store import check_quadstore

        check_quadstore(Path(db))  # a foreign or damaged file: refused before anything is written
    overrides = {
        "seed": args.seed,
        "perception": args.perception,
        "world": getattr(args, "world", None),
        "ignore_collisions": bool(getattr(args, "ignore_collisions", False)),
        "kb": "ontology" if db is not None else args.kb,
        "db": str(Path(db).resolve()) if db is not None else None,
    }
    return RunPlan(scenario, out, run_record(text, source, overrides))


def resumed_run(directory: Path) -> RunPlan:
    """The run recorded in ``directory``, to continue where its trace ends."""
    record = read_run_record(directory)
    source = f"{directory / 'run.json'} (scenario {record.get('source', '?')})"
    scenario = parse_scenario(str(record["scenario"]), source)
    _check_planner(scenario, str(record.get("source", "scenario")))
    if _finished(directory):
        raise InvalidValueError(f"--resume {directory}: that run finished; nothing to resume")
    return RunPlan(scenario, directory, record, resuming=True)


def apply_overrides(scenario: Scenario, record: dict[str, Any]) -> Scenario:
    """The scenario with the recorded ``--seed``, ``--perception``, ``--world``,
    ``--ignore-collisions``."""
    if record.get("seed") is not None:
        scenario = replace(scenario, seed=int(record["seed"]))
    if record.get("perception") is not None:
        scenario = replace(scenario, perception_mode=str(record["perception"]))
    if record.get("world") is not None:
        scenario = replace(scenario, world=str(record["world"]))
    if record.get("ignore_collisions"):
        scenario = replace(scenario, task=replace(scenario.task, geometry=None))
    return scenario


@contextmanager
def open_trace(plan: RunPlan) -> Iterator[tuple[IO[str], RunPlan]]:
    """The run's trace, locked for this process: truncated for a new run, appended on resume."""
    plan.out.mkdir(parents=True, exist_ok=True)
    trace = plan.out / "trace.jsonl"
    with exclusive(trace, "the run's trace") as fd:
        if plan.resuming:
            events = read_events(trace, repair=True)
            try:
                point = resume_point(events, plan.scenario)
            except (InvalidValueError, KeyError, TypeError, ValueError) as exc:
                raise InvalidValueError(f"{trace}: cannot resume from it: {exc}") from None
            scenario = replace(plan.scenario, script=remaining_script(plan.scenario.script, point))
            plan = replace(plan, scenario=scenario, resume=point)
        else:
            os.ftruncate(fd, 0)
            (plan.out / "summary.json").unlink(missing_ok=True)
            (plan.out / "run.json").write_text(json.dumps(plan.record, indent=2) + "\n")
        with trace.open("a") as stream:
            yield stream, plan
