"""ROSPlan's action_dispatch / action_feedback protocol, as JSON in std_msgs/String (docs/ros.md).

Fields follow rosplan_dispatch_msgs: ActionDispatch (action_id, plan_id, name, parameters,
duration, dispatch_time) and ActionFeedback (action_id, plan_id, status, information). The
status strings and codes are ROSPlan's (ACTION_ENABLED = DISPATCHED_TO_GOAL_STATE = 1, ...).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from planhrc.errors import InvalidValueError
from planhrc.execution.robot import MotionCommand, MotionOutcome, MotionStatus
from planhrc.model.articulated import ArticulatedObject
from planhrc.ros.codec import Document, command_doc, command_of, outcome_doc, outcome_of

ROTATE = "rotate"
CANCEL = "cancel_action"


class FeedbackStatus(StrEnum):
    """What a driver says about a dispatched action (ROSPlan's four outcomes)."""

    PRECONDITION_FALSE = "action precondition false"
    ENABLED = "action enabled"
    ACHIEVED = "action achieved"
    FAILED = "action failed"

    @property
    def code(self) -> int:
        """ROSPlan's integer constant."""
        return _CODES[self]

    @property
    def final(self) -> bool:
        """True when no further feedback on the action is to come."""
        return self is not FeedbackStatus.ENABLED


_CODES = {
    FeedbackStatus.PRECONDITION_FALSE: 0,
    FeedbackStatus.ENABLED: 1,
    FeedbackStatus.ACHIEVED: 2,
    FeedbackStatus.FAILED: 10,
}


@dataclass(frozen=True)
class Dispatch:
    """One action sent to the driver: a motion to carry out, or a request to cancel one."""

    action_id: int
    plan_id: int
    name: str
    parameters: Mapping[str, Any] = field(default_factory=dict)
    duration: float = 0.0
    dispatch_time: float = 0.0

    def __post_init__(self) -> None:
        if self.name not in (ROTATE, CANCEL):
            raise InvalidValueError(f"unknown action {self.name!r}; known: {ROTATE}, {CANCEL}")

    @classmethod
    def rotate(
        cls, action_id: int, plan_id: int, command: MotionCommand, duration: float, now: float
    ) -> Dispatch:
        """Dispatch a motion."""
        return cls(action_id, plan_id, ROTATE, command_doc(command), duration, now)

    @classmethod
    def cancel(cls, action_id: int, plan_id: int, reason: str, now: float) -> Dispatch:
        """Ask the driver to stop an action (ROSPlan's ``cancel_action``)."""
        return cls(action_id, plan_id, CANCEL, {"reason": reason}, 0.0, now)

    def command(self, obj: ArticulatedObject | None = None) -> MotionCommand:
        """The motion of a ``rotate`` dispatch (with the pose it was decided on, given the
        object)."""
        if self.name != ROTATE:
            raise InvalidValueError(f"action {self.action_id} is {self.name!r}, not a motion")
        return command_of(self.parameters, obj)

    def doc(self) -> Document:
        """The wire document."""
        return {
            "action_id": self.action_id,
            "plan_id": self.plan_id,
            "name": self.name,
            "parameters": dict(self.parameters),
            "duration": self.duration,
            "dispatch_time": self.dispatch_time,
        }

    @classmethod
    def of(cls, doc: Mapping[str, Any]) -> Dispatch:
        """Inverse of :meth:`doc`."""
        try:
            return cls(
                int(doc["action_id"]),
                int(doc.get("plan_id", 0)),
                str(doc["name"]),
                dict(doc.get("parameters", {})),
                float(doc.get("duration", 0.0)),
                float(doc.get("dispatch_time", 0.0)),
            )
        except KeyError as exc:
            raise InvalidValueError(f"action_dispatch: missing field {exc.args[0]!r}") from None


@dataclass(frozen=True)
class Feedback:
    """A driver's report on one action; ``information`` holds the motion outcome when final."""

    action_id: int
    plan_id: int
    status: FeedbackStatus
    information: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def of_outcome(cls, dispatch: Dispatch, outcome: MotionOutcome) -> Feedback:
        """The final feedback for a motion's outcome: achieved only if every step was done."""
        status = (
            FeedbackStatus.ACHIEVED
            if outcome.status is MotionStatus.SUCCEEDED
            else FeedbackStatus.FAILED
        )
        return cls(dispatch.action_id, dispatch.plan_id, status, outcome_doc(outcome))

    def outcome(self, command: MotionCommand, now: float) -> MotionOutcome:
        """The outcome this feedback reports for the dispatched command."""
        if "motion" in self.information:
            return outcome_of(self.information)
        status = (
            MotionStatus.SUCCEEDED
            if self.status is FeedbackStatus.ACHIEVED
            else MotionStatus.FAILED
        )
        reason = str(self.information.get("reason", self.status.value))
        done = command.steps if status is MotionStatus.SUCCEEDED else 0
        degrees = command.relative_delta if status is MotionStatus.SUCCEEDED else 0.0
        return MotionOutcome(command, status, done, degrees, (), now, now, reason)

    def doc(self) -> Document:
        """The wire document."""
        return {
            "action_id": self.action_id,
            "plan_id": self.plan_id,
            "status": self.status.value,
            "code": self.status.code,
            "information": dict(self.information),
        }

    @classmethod
    def of(cls, doc: Mapping[str, Any]) -> Feedback:
        """Inverse of :meth:`doc`."""
        try:
            return cls(
                int(doc["action_id"]),
                int(doc.get("plan_id", 0)),
                FeedbackStatus(doc["status"]),
                dict(doc.get("information", {})),
            )
        except KeyError as exc:
            raise InvalidValueError(f"action_feedback: missing field {exc.args[0]!r}") from None
        except ValueError:
            known = ", ".join(s.value for s in FeedbackStatus)
            raise InvalidValueError(
                f"action_feedback: unknown status {doc.get('status')!r}; known: {known}"
            ) from None
