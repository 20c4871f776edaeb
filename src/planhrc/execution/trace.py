"""Decisions as values, and the trace that records every perception, decision and motion."""

from __future__ import annotations

import contextlib
import io
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any, Protocol

from planhrc.execution.codec import (
    decision_doc,
    decision_of,
    perception_doc,
    perception_of,
    rotation_doc,
)
from planhrc.execution.decision import Decision, DecisionKind
from planhrc.execution.robot import MotionOutcome
from planhrc.formats import check_version
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Goal
from planhrc.model.perception import Perception

__all__ = [
    "DURABLE",
    "Decision",
    "DecisionKind",
    "EventSink",
    "Observer",
    "Trace",
    "check_versions",
    "decision_json",
    "decode_trace",
    "goal_json",
    "motion_json",
    "object_json",
    "perception_json",
    "read_trace",
    "sync",
]


class Observer(Protocol):
    """Receives everything the loop sees and does."""

    def on_perception(self, perception: Perception) -> None:
        """A reading was taken."""
        ...

    def on_decision(self, decision: Decision) -> None:
        """A decision was taken."""
        ...

    def on_motion(self, outcome: MotionOutcome) -> None:
        """A robot motion ended."""
        ...


def perception_json(p: Perception) -> dict[str, Any]:
    """A perception as a trace event: ``t`` (every event's time) and the codec's document."""
    return {"event": "perception", "t": round(p.time, 6), **perception_doc(p)}


def decision_json(d: Decision) -> dict[str, Any]:
    """A decision as a trace event (the codec's document, shared with ROS)."""
    return {"event": "decision", **decision_doc(d)}


def motion_json(o: MotionOutcome) -> dict[str, Any]:
    """A motion outcome as a JSON object."""
    return {
        "event": "motion",
        "t": round(o.start, 6),
        "end": round(o.end, 6),
        "status": o.status.value,
        "rotation": rotation_doc(o.command.rotation),
        "steps": o.command.steps,
        "first_step": o.command.first_step + 1,
        "steps_done": o.steps_done,
        "degrees_done": round(o.degrees_done, 3),
        "reason": o.reason,
        "behaviours": [
            {
                "behaviour": b.behaviour.value,
                "arm": None if b.arm is None else b.arm.value,
                "link": b.link,
                "start": round(b.start, 6),
                "end": round(b.end, 6),
                "ok": b.ok,
                "note": b.note,
            }
            for b in o.behaviours
        ],
    }


def object_json(obj: ArticulatedObject, base: tuple[float, float]) -> dict[str, Any]:
    """An object's geometry and orientation set, so that a trace can be drawn on its own."""
    return {
        "lengths": [link.length for link in obj.links],
        "widths": [link.width for link in obj.links],
        "markers": [link.marker_id for link in obj.links],
        "orientations": [float(a) for a in obj.orientations.angles],
        "anchored": obj.anchored,
        "base": [round(v, 6) for v in base],
    }


def goal_json(goal: Goal) -> dict[str, Any]:
    """A goal as targets in its frame (degrees, None = any joint or link) and its text."""
    o = goal.object.orientations
    targets = [None if t is None else float(o.angle(t)) for t in goal.targets]
    return {"frame": goal.frame.value, "targets": targets, "text": goal.describe()}


DURABLE = frozenset({"episode", "decision", "interrupted", "resume", "summary"})


def sync(stream: IO[str]) -> None:
    """Flush a stream and ask the OS to put it on disk (nothing for streams without a file)."""
    stream.flush()
    with contextlib.suppress(OSError, ValueError, io.UnsupportedOperation):
        os.fsync(stream.fileno())


#: A listener for every event the trace records (a dashboard's event bus), called in order.
EventSink = Callable[[dict[str, Any]], None]


class Trace:
    """Collects events in order and optionally streams them as JSON lines to a file."""

    def __init__(self, stream: IO[str] | None = None):
        self.events: list[dict[str, Any]] = []
        self.decisions: list[Decision] = []
        self.perceptions: list[Perception] = []
        self.motions: list[MotionOutcome] = []
        self.sinks: list[EventSink] = []
        self._stream = stream

    def add(self, event: dict[str, Any]) -> None:
        """Append a JSON-able event and hand it to every sink."""
        self.events.append(event)
        if self._stream is not None:
            # one line per event, flushed at once: a killed run keeps every line up to the kill;
            # decisions (a few per simulated second) also reach the disk (fsync)
            self._stream.write(json.dumps(event) + "\n")
            self._stream.flush()
            if event.get("event") in DURABLE:
                sync(self._stream)
        for sink in self.sinks:
            sink(event)

    def on_perception(self, perception: Perception) -> None:
        """Record a reading."""
        self.perceptions.append(perception)
        self.add(perception_json(perception))

    def on_decision(self, decision: Decision) -> None:
        """Record a decision."""
        self.decisions.append(decision)
        self.add(decision_json(decision))

    def on_motion(self, outcome: MotionOutcome) -> None:
        """Record a motion."""
        self.motions.append(outcome)
        self.add(motion_json(outcome))


#: The events whose ``schema_version`` holds for the lines after them (a trace's headers).
HEADERS = frozenset({"episode", "resume"})


def check_versions(events: list[dict[str, Any]], where: str) -> None:
    """Every header's ``schema_version`` is one this planhrc reads (1 or 2; a header without
    one was written before versions: 1 or 2, told apart by each event's fields, codec.py)."""
    for number, event in enumerate(events, start=1):
        if event.get("event") in HEADERS and "schema_version" in event:
            check_version("trace", event["schema_version"], f"{where}: line {number}")


def read_trace(path: Path) -> list[dict[str, Any]]:
    """The events of a JSONL trace, for replay and inspection (any version this planhrc reads)."""
    from planhrc.files import read_input_text

    text = read_input_text(path, "trace", limit=1 << 30)
    events = [json.loads(line) for line in text.splitlines() if line.strip()]
    check_versions(events, str(path))
    return events


def decode_trace(
    events: list[dict[str, Any]], obj: ArticulatedObject
) -> tuple[list[Perception], list[Decision]]:
    """The perceptions and decisions of a trace's events as values (any trace format)."""
    perceptions = [perception_of(obj, e) for e in events if e.get("event") == "perception"]
    decisions = [decision_of(obj, e) for e in events if e.get("event") == "decision"]
    return perceptions, decisions
