"""The one JSON codec of the loop's values: configurations, goals, rotations, facts, perceptions,
decisions and motions, used by the trace (``execution/trace.py``) and ROS (``ros/``, docs/ros.md).

Every function here is pure and has an inverse; both ends know the object from the scenario,
so documents name orientations by index (exact) and also carry degrees and a text for people and
drivers. The inverses also read the first trace format (``angles``, ``t``, ``state``, issues as
text), so old trace files keep loading.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from typing import Any

from planhrc.errors import InvalidValueError
from planhrc.execution.decision import Decision, DecisionKind
from planhrc.execution.robot import (
    Arm,
    Behaviour,
    BehaviourRecord,
    MotionCommand,
    MotionOutcome,
    MotionStatus,
)
from planhrc.knowledge.state import Fact, State
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.perception import LinkIssue, Perception
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import Direction, MovingSide, Rotation

Document = dict[str, Any]


def dumps(doc: Mapping[str, Any]) -> str:
    """Compact, key-sorted JSON (the wire form of every document)."""
    return json.dumps(doc, sort_keys=True, separators=(",", ":"))


def loads(text: str, what: str) -> Document:
    """A JSON object, or an InvalidValueError naming the document that was expected."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidValueError(f"{what}: not JSON ({exc.msg} at {exc.pos})") from None
    if not isinstance(doc, dict):
        raise InvalidValueError(f"{what}: expected a JSON object, got {type(doc).__name__}")
    return doc


def _field(doc: Mapping[str, Any], key: str, what: str) -> Any:
    if key not in doc:
        raise InvalidValueError(f"{what}: missing field {key!r} (has {sorted(doc)})")
    return doc[key]


def configuration_doc(config: Configuration) -> Document:
    """``{"frame": "relative", "indices": [0, 2], "degrees": [0.0, 90.0], "text": ...}``."""
    return {
        "frame": config.frame.value,
        "indices": list(config.indices),
        "degrees": [float(a) for a in config.angles],
        "text": config.describe(),
    }


def configuration_of(obj: ArticulatedObject, doc: Mapping[str, Any]) -> Configuration:
    """The configuration of a document: from ``indices`` if given, else exact ``degrees`` (or
    the first trace format's ``angles``)."""
    frame = Frame(_field(doc, "frame", "configuration"))
    if "indices" in doc:
        return Configuration(obj, frame, tuple(int(i) for i in doc["indices"]))
    if "degrees" not in doc and "angles" in doc:  # the first trace format: rounded floats
        return Configuration(obj, frame, tuple(_nearest(obj, float(a)) for a in doc["angles"]))
    degrees = _field(doc, "degrees", "configuration")
    return Configuration.from_angles(obj, frame, [str(d) for d in degrees])


def _nearest(obj: ArticulatedObject, degrees: float) -> int:
    """The index of the value of O a float written from it stands for."""
    angles = obj.orientations.angles
    i = min(range(len(angles)), key=lambda k: abs(float(angles[k]) - degrees))
    if abs(float(angles[i]) - degrees) > 1e-3:
        raise InvalidValueError(
            f"configuration: {degrees} deg is none of O = {obj.orientations.describe()}"
        )
    return i


def optional_configuration_of(
    obj: ArticulatedObject, doc: Mapping[str, Any] | None
) -> Configuration | None:
    """:func:`configuration_of`, or None for a null document."""
    return None if doc is None else configuration_of(obj, doc)


def goal_doc(goal: Goal) -> Document:
    """``{"frame": ..., "indices": [0, null, 3], "text": "relative(0,*,90)"}``."""
    return {"frame": goal.frame.value, "indices": list(goal.targets), "text": goal.describe()}


def goal_of(obj: ArticulatedObject, doc: Mapping[str, Any]) -> Goal:
    """Inverse of :func:`goal_doc`."""
    frame = Frame(_field(doc, "frame", "goal"))
    targets = _field(doc, "indices", "goal")
    return Goal(obj, frame, tuple(None if t is None else int(t) for t in targets))


def parse_goal(obj: ArticulatedObject, text: str) -> Goal:
    """A goal written as ``relative(0,*,90)`` or ``absolute(...)`` (the form ``describe`` prints)."""
    head, sep, rest = text.strip().partition("(")
    if not sep or not rest.endswith(")") or head not in {f.value for f in Frame}:
        raise InvalidValueError(
            f"goal {text!r} must read relative(A1,...,An) or absolute(A1,...,An), '*' = any"
        )
    values = [v.strip() for v in rest[:-1].split(",")]
    return Goal.from_angles(obj, Frame(head), [None if v == "*" else v for v in values])


def rotation_doc(rotation: Rotation) -> Document:
    """``{"joint": 3, "direction": "clockwise", "moving": "downstream"}``."""
    return {
        "joint": rotation.joint,
        "direction": rotation.direction.value,
        "moving": rotation.moving.value,
    }


def rotation_of(doc: Mapping[str, Any]) -> Rotation:
    """Inverse of :func:`rotation_doc`."""
    return Rotation(
        int(_field(doc, "joint", "rotation")),
        Direction(_field(doc, "direction", "rotation")),
        MovingSide(doc.get("moving", MovingSide.DOWNSTREAM.value)),
    )


def fact_text(fact: Fact) -> str:
    """``(hasorientation angle90 j3)``."""
    return "(" + " ".join(fact) + ")"


def fact_of(text: str) -> Fact:
    """Inverse of :func:`fact_text`."""
    body = text.strip()
    if not (body.startswith("(") and body.endswith(")")) or not body[1:-1].split():
        raise InvalidValueError(f"fact {text!r} must read (predicate arg ...)")
    return tuple(body[1:-1].split())


def state_doc(state: State) -> list[str]:
    """A state as its ground predicates, sorted."""
    return sorted(fact_text(f) for f in state)


def state_of_doc(facts: Sequence[str]) -> State:
    """Inverse of :func:`state_doc`."""
    return frozenset(fact_of(t) for t in facts)


def perception_doc(p: Perception) -> Document:
    """A perception: time, configuration or null, measured θa per link, issues."""
    return {
        "time": p.time,
        "certain": p.certain,
        "configuration": None if p.configuration is None else configuration_doc(p.configuration),
        "measured": list(p.measured),
        "issues": [{"link": i.link, "reason": i.reason} for i in p.issues],
        "text": p.describe(),
        "base": None if p.base is None else list(p.base),
    }


def perception_of(obj: ArticulatedObject, doc: Mapping[str, Any]) -> Perception:
    """Inverse of :func:`perception_doc` (also of the first trace format's perception)."""
    old = "time" not in doc and "t" in doc
    cfg = doc.get("state") if old else doc.get("configuration")
    return Perception(
        float(_field(doc, "t" if old else "time", "perception")),
        optional_configuration_of(obj, cfg),
        tuple(None if m is None else float(m) for m in doc.get("measured", ())),
        tuple(_issue(i) for i in doc.get("issues", ())),
        _base(doc.get("base")),
    )


def _issue(value: Any) -> LinkIssue:
    """``{"link": 3, "reason": ...}``, or the first trace format's ``"l3: reason"``."""
    if isinstance(value, Mapping):
        return LinkIssue(int(value["link"]), str(value["reason"]))
    head, sep, reason = str(value).partition(": ")
    if not sep or not head.startswith("l") or not head[1:].isdigit():
        raise InvalidValueError(f"perception issue {value!r} must read 'lK: reason'")
    return LinkIssue(int(head[1:]), reason)


def _base(value: Any) -> tuple[float, float] | None:
    if value is None:
        return None
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise InvalidValueError(f"perception: base must be [x, y] or null, got {value!r}")
    return (float(value[0]), float(value[1]))


def command_doc(command: MotionCommand) -> Document:
    """A motion as ActionDispatch parameters; with ``seen`` (the perceived pose it was decided
    on: j1's base in metres, θa in degrees) when there is one, which a driver that grasps the
    links where they were seen needs (Baxter in physics)."""
    doc: Document = {
        **rotation_doc(command.rotation),
        "steps": command.steps,
        "first_step": command.first_step,
        "held_link": command.held_link,
        "moving_link": command.moving_link,
        "relative_delta": command.relative_delta,
        "target_relative": command.target_relative,
    }
    if command.seen is not None:
        doc["seen"] = {"base": list(command.seen.base), "angles": list(command.seen.angles)}
    return doc


def command_of(doc: Mapping[str, Any], obj: ArticulatedObject | None = None) -> MotionCommand:
    """Inverse of :func:`command_doc`; ``seen`` is read only when the object is given."""
    what = "motion parameters"
    command = MotionCommand(
        rotation_of(doc),
        int(_field(doc, "steps", what)),
        int(_field(doc, "first_step", what)),
        int(_field(doc, "held_link", what)),
        int(_field(doc, "moving_link", what)),
        float(_field(doc, "relative_delta", what)),
        float(_field(doc, "target_relative", what)),
    )
    raw = doc.get("seen")
    if obj is None or raw is None:
        return command
    try:
        x, y = (float(v) for v in raw["base"])
        seen = ObjectPose(obj, (x, y), tuple(float(a) for a in raw["angles"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise InvalidValueError(f"{what}: unreadable seen pose {raw!r} ({exc})") from None
    return dataclasses.replace(command, seen=seen)


def behaviour_doc(b: BehaviourRecord) -> Document:
    """One behaviour as carried out."""
    return {
        "behaviour": b.behaviour.value,
        "arm": None if b.arm is None else b.arm.value,
        "link": b.link,
        "start": b.start,
        "end": b.end,
        "ok": b.ok,
        "note": b.note,
    }


def behaviour_of(doc: Mapping[str, Any]) -> BehaviourRecord:
    """Inverse of :func:`behaviour_doc`."""
    arm = doc.get("arm")
    return BehaviourRecord(
        Behaviour(doc["behaviour"]),
        None if arm is None else Arm(arm),
        int(doc["link"]),
        float(doc["start"]),
        float(doc["end"]),
        bool(doc["ok"]),
        str(doc.get("note", "")),
    )


def outcome_doc(outcome: MotionOutcome) -> Document:
    """A motion's outcome, as ActionFeedback information."""
    return {
        "motion": command_doc(outcome.command),
        "status": outcome.status.value,
        "steps_done": outcome.steps_done,
        "degrees_done": outcome.degrees_done,
        "behaviours": [behaviour_doc(b) for b in outcome.behaviours],
        "start": outcome.start,
        "end": outcome.end,
        "reason": outcome.reason,
    }


def outcome_of(doc: Mapping[str, Any]) -> MotionOutcome:
    """Inverse of :func:`outcome_doc`."""
    what = "motion outcome"
    return MotionOutcome(
        command_of(_field(doc, "motion", what)),
        MotionStatus(_field(doc, "status", what)),
        int(_field(doc, "steps_done", what)),
        float(_field(doc, "degrees_done", what)),
        tuple(behaviour_of(b) for b in doc.get("behaviours", ())),
        float(doc.get("start", 0.0)),
        float(doc.get("end", 0.0)),
        str(doc.get("reason", "")),
    )


def decision_doc(d: Decision) -> Document:
    """A decision: time, kind, reason, 1-based step, states, plan, checks and the plan's source."""
    return {
        "t": round(d.time, 6),
        "kind": d.kind.value,
        "reason": d.reason,
        "step": None if d.step is None else d.step + 1,
        "state": None if d.state is None else configuration_doc(d.state),
        "expected": None if d.expected is None else configuration_doc(d.expected),
        "plan": [rotation_doc(r) for r in d.plan],
        "normative_ok": d.normative,
        "source": d.source,
        "wall_ms": round(d.wall_s * 1000, 3),
    }


def decision_of(obj: ArticulatedObject, doc: Mapping[str, Any]) -> Decision:
    """Inverse of :func:`decision_doc` (also of the first trace format, without ``source``)."""
    what = "decision"
    step = doc.get("step")
    return Decision(
        float(_field(doc, "t", what)),
        DecisionKind(_field(doc, "kind", what)),
        str(_field(doc, "reason", what)),
        optional_configuration_of(obj, doc.get("state")),
        None if step is None else int(step) - 1,
        optional_configuration_of(obj, doc.get("expected")),
        tuple(rotation_of(r) for r in doc.get("plan", ())),
        float(doc.get("wall_ms", 0.0)) / 1000,
        doc.get("normative_ok"),
        doc.get("source"),
    )
