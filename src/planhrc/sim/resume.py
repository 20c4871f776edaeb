"""Continuing a killed run: where its trace ends, what the world looked like, what is left to do.

A run's trace ends with whatever was written before the kill; every line is flushed as it is
written, so at most a partial last line is lost. The simulated world is restored from the last
ground-truth ``world`` record (the episode writes one after every robot motion), the clock from
the last event, and the human script keeps only the interventions that had not happened yet.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planhrc.errors import InvalidValueError
from planhrc.execution.trace import check_versions
from planhrc.files import read_input_bytes
from planhrc.model.pose import ObjectPose
from planhrc.sim.human import Intervention, Trigger
from planhrc.sim.scenario import Scenario


@dataclass(frozen=True)
class ResumePoint:
    """The end of a killed run: simulated time, true pose, motions started, goal first held."""

    time: float
    pose: ObjectPose
    motions: int
    goal_since: float | None
    events: int


def read_events(path: Path, repair: bool = False) -> list[dict[str, Any]]:
    """The trace's complete JSON lines; with ``repair`` a partial last line is cut off the file."""
    data = read_input_bytes(path, "trace", limit=1 << 30)
    end = data.rfind(b"\n") + 1
    events = []
    for number, line in enumerate(data[:end].splitlines(), start=1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except (json.JSONDecodeError, UnicodeDecodeError):
            event = None
        if not isinstance(event, dict) or not isinstance(event.get("event"), str):
            raise InvalidValueError(f"{path}: line {number} is not a planhrc trace event")
        events.append(event)
    check_versions(events, str(path))  # before anything is cut off it
    if repair and end < len(data):
        with path.open("r+b") as fh:
            fh.truncate(end)
    return events


def resume_point(events: list[dict[str, Any]], scenario: Scenario) -> ResumePoint:
    """The state a killed run reached, from its events."""
    obj = scenario.task.object
    pose = ObjectPose.of(scenario.task.initial, scenario.start_base)
    now, motions, goal_since = 0.0, 0, None
    for e in events:
        now = max(now, float(e.get("end", e.get("t", 0.0)) or 0.0))
        kind = e.get("event")
        if kind == "world":
            angles = tuple(float(a) for a in e["angles"])
            if len(angles) != obj.n:
                raise InvalidValueError(
                    f"a world record has {len(angles)} link angles; the object has {obj.n}"
                )
            pose = ObjectPose(obj, (float(e["base"][0]), float(e["base"][1])), angles)
        elif kind == "motion":
            motions += 1
        elif kind == "decision" and e.get("kind") == "goal_reached" and goal_since is None:
            goal_since = float(e["t"])
    return ResumePoint(now, pose, motions, goal_since, len(events))


def remaining_script(
    script: tuple[Intervention, ...], point: ResumePoint
) -> tuple[Intervention, ...]:
    """The interventions still to come: timed ones after the kill, step ones on later motions."""
    left = []
    for iv in script:
        if iv.trigger is Trigger.AT and iv.value <= point.time:
            continue
        if iv.trigger is Trigger.DURING_STEP:
            if iv.value <= point.motions:
                continue
            iv = dataclasses.replace(iv, value=iv.value - point.motions)
        if (
            iv.trigger is Trigger.AFTER_GOAL
            and point.goal_since is not None
            and point.goal_since + iv.value <= point.time
        ):
            continue
        left.append(iv)
    return tuple(left)


def run_record(scenario_text: str, source: str, overrides: dict[str, Any]) -> dict[str, Any]:
    """What ``run --resume`` needs to rebuild a run: the scenario itself and the options."""
    return {"version": 1, "source": source, "scenario": scenario_text, **overrides}


def read_run_record(directory: Path) -> dict[str, Any]:
    """The record a run left in its directory, or an error saying what is missing."""
    path = directory / "run.json"
    if not (directory / "trace.jsonl").exists() or not path.exists():
        raise InvalidValueError(
            f"--resume {directory}: not a planhrc run directory (needs trace.jsonl and run.json)"
        )
    try:
        record = json.loads(read_input_bytes(path, "run record", limit=1 << 20))
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise InvalidValueError(f"{path}: not a JSON run record") from None
    if not isinstance(record, dict) or record.get("version") != 1 or "scenario" not in record:
        raise InvalidValueError(f"{path}: not a planhrc run record (version 1)")
    return record
