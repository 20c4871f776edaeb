"""The monitor's contracts (clock, perceiver, robot, help) fulfilled over ROS topics.

No rclpy here: each proxy is given the functions that publish and the current stamp, and is fed
by the node's subscription callbacks. Every wait has a deadline, so a silent driver or camera
turns into a failure or an uncertain reading, never a monitor waiting forever.
"""

from __future__ import annotations

import collections
import dataclasses
import itertools
import math
import threading
from collections.abc import Callable, Mapping
from typing import Any

from planhrc.errors import PlanhrcError
from planhrc.execution.robot import MotionCommand, MotionOutcome, MotionStatus
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.perception import LinkIssue, Perception
from planhrc.ros.codec import perception_of
from planhrc.ros.dispatch import Dispatch, Feedback, FeedbackStatus

Stamp = Callable[[], float]


class WallClock:
    """Scenario seconds from the wall clock: ``speed`` scenario seconds pass per wall second."""

    def __init__(self, stamp: Stamp, speed: float, stop: threading.Event):
        self._stamp = stamp
        self._start = stamp()
        self.speed = speed
        self.stop = stop

    def now(self) -> float:
        """Scenario seconds since the clock was made."""
        return (self._stamp() - self._start) * self.speed

    def wait(self, seconds: float) -> None:
        """Sleep, unless the node is shutting down."""
        self.stop.wait(max(0.0, seconds) / self.speed)


class LatestPerception:
    """A Perceiver answering with the first reading stamped after the question was asked."""

    def __init__(self, obj: ArticulatedObject, stamp: Stamp, fresh_s: float, stop: threading.Event):
        self.object = obj
        self.stamp = stamp
        self.fresh_s = fresh_s
        self.stop = stop
        self._cond = threading.Condition()
        self._latest: tuple[float, Perception] | None = None

    def offer(self, doc: Mapping[str, Any]) -> None:
        """A reading arrived on the configuration topic."""
        p = perception_of(self.object, doc)
        with self._cond:
            self._latest = (float(doc.get("stamp", p.time)), p)
            self._cond.notify_all()

    def perceive(self, time: float) -> Perception:
        """The next fresh reading, re-timed to the monitor's clock; uncertain after ``fresh_s``."""
        asked = self.stamp()
        deadline = asked + self.fresh_s
        with self._cond:
            while not self.stop.is_set():
                if self._latest is not None and self._latest[0] >= asked:
                    return dataclasses.replace(self._latest[1], time=time)
                left = deadline - self.stamp()
                if left <= 0:
                    break
                self._cond.wait(min(left, 0.1))
        reason = f"no reading on the configuration topic within {self.fresh_s:g} s"
        issues = tuple(LinkIssue(k, reason) for k in range(1, self.object.n + 1))
        return Perception(time, None, (None,) * self.object.n, issues)


class DispatchingRobot:
    """The Robot contract over action_dispatch / action_feedback, with ROSPlan's statuses.

    A dispatched action must be acknowledged ("action enabled") within ``ack_timeout_s`` and end
    within its expected duration (from the acknowledgement) times ``slack`` plus ``margin_s``;
    otherwise the robot reports the action failed on action_feedback and returns a failure. A
    driver may say "action enabled" again while the action runs, with what is left of it: the
    deadline then counts from that renewal (a physics driver knows a motion's length only once
    it has planned it, and its simulation may run slower than the wall clock asks).
    """

    def __init__(
        self,
        publish: Callable[[Dispatch], None],
        report: Callable[[Feedback], None],
        stamp: Stamp,
        stop: threading.Event,
        *,
        ack_timeout_s: float = 2.0,
        default_duration_s: float = 30.0,
        slack: float = 1.5,
        margin_s: float = 2.0,
        drivers: Callable[[], int] | None = None,
    ):
        self.publish = publish
        self.report = report
        self.stamp = stamp
        self.stop = stop
        self.ack_timeout_s = ack_timeout_s
        self.default_duration_s = default_duration_s
        self.slack = slack
        self.margin_s = margin_s
        self.drivers = drivers
        self.plan_id = 0
        self._ids = itertools.count(1)
        self._cond = threading.Condition()
        self._current: Dispatch | None = None
        self._enabled: Feedback | None = None
        self._enabled_at = 0.0
        self._final: Feedback | None = None
        self.renewals = 0
        self.ignored: collections.deque[Feedback] = collections.deque(maxlen=100)

    def on_feedback(self, fb: Feedback) -> None:
        """Feedback arrived; anything but the current action's is kept aside (the last 100)."""
        with self._cond:
            cur = self._current
            if (
                cur is None
                or fb.action_id != cur.action_id
                or fb.information.get("source") == "executor"
            ):
                self.ignored.append(fb)
                return
            if fb.status is FeedbackStatus.ENABLED:
                if self._enabled is not None:
                    self.renewals += 1
                self._enabled, self._enabled_at = fb, self.stamp()
            else:
                self._final = fb
            self._cond.notify_all()

    def _await(self, until: Callable[[], bool], seconds: float) -> bool:
        deadline = self.stamp() + seconds
        while not until():
            left = deadline - self.stamp()
            if left <= 0 or self.stop.is_set():
                return until()
            self._cond.wait(min(left, 0.1))
        return True

    def execute(self, command: MotionCommand) -> MotionOutcome:
        """Dispatch one motion and wait, with deadlines, for how it ended."""
        start = self.stamp()
        d = Dispatch.rotate(next(self._ids), self.plan_id, command, 0.0, start)
        with self._cond:
            self._current, self._enabled, self._final = d, None, None
            self.renewals = 0
            drivers = self.drivers
            if drivers is not None and not self._await(lambda: drivers() > 0, self.ack_timeout_s):
                why = f"no driver subscribed to action_dispatch within {self.ack_timeout_s:g} s"
                return self._timeout(d, command, start, why)
            self.publish(d)
            acked = self._await(
                lambda: self._enabled is not None or self._final is not None, self.ack_timeout_s
            )
            if not acked:
                why = f"the driver did not acknowledge action {d.action_id} within {self.ack_timeout_s:g} s"
                return self._timeout(d, command, start, why)
            while self._final is None:
                enabled, since = self._enabled, self._enabled_at
                assert enabled is not None
                budget = self._expected_s(enabled) * self.slack + self.margin_s
                left = since + budget - self.stamp()
                if not self._await(self._ended_or_renewed(enabled), left):
                    why = f"no result for action {d.action_id} within {budget:.1f} s of its " + (
                        "last renewal" if self.renewals else "start"
                    )
                    return self._timeout(d, command, start, why)
            final = self._final
            self._current = None
        assert final is not None
        if final.status is FeedbackStatus.PRECONDITION_FALSE:
            reason = (
                f"precondition false: {final.information.get('reason', 'refused by the driver')}"
            )
            return MotionOutcome(
                command, MotionStatus.FAILED, 0, 0.0, (), start, self.stamp(), reason
            )
        try:
            return final.outcome(command, self.stamp())
        except (PlanhrcError, ValueError, TypeError, KeyError) as exc:  # a driver's bad document
            reason = f"unreadable feedback for action {d.action_id}: {exc}"
            return MotionOutcome(
                command, MotionStatus.FAILED, 0, 0.0, (), start, self.stamp(), reason
            )

    def _ended_or_renewed(self, enabled: Feedback) -> Callable[[], bool]:
        """Until the action ends, or the driver renews it with another "action enabled"."""
        return lambda: self._final is not None or self._enabled is not enabled

    def _expected_s(self, enabled: Feedback) -> float:
        """The driver's expected duration; the default when absent, unreadable or not finite."""
        raw = enabled.information.get("expected_duration_s", self.default_duration_s)
        try:
            expected = float(raw)
        except (TypeError, ValueError):
            return self.default_duration_s
        return expected if math.isfinite(expected) and expected >= 0 else self.default_duration_s

    def _timeout(
        self, d: Dispatch, command: MotionCommand, start: float, why: str
    ) -> MotionOutcome:
        """Give up on an action: cancel it, say so on action_feedback, report a failure."""
        self._current = None
        if self.stop.is_set():
            why = "the executor is shutting down"
        self.publish(Dispatch.cancel(d.action_id, d.plan_id, why, self.stamp()))
        info = {"reason": why, "source": "executor", "timeout": not self.stop.is_set()}
        self.report(Feedback(d.action_id, d.plan_id, FeedbackStatus.FAILED, info))
        status = MotionStatus.CANCELLED if self.stop.is_set() else MotionStatus.FAILED
        return MotionOutcome(command, status, 0, 0.0, (), start, self.stamp(), why)

    def cancel(self, reason: str) -> None:
        """Ask the driver to stop the action in progress (ROSPlan's cancel_action)."""
        with self._cond:
            if self._current is not None:
                d = self._current
                self.publish(Dispatch.cancel(d.action_id, d.plan_id, reason, self.stamp()))


class PublishedHelp:
    """The monitor's HelpChannel as a latched topic: a reason, or null once withdrawn."""

    def __init__(self, publish: Callable[[dict[str, Any]], None]):
        self.publish = publish
        self.reason: str | None = None

    def request(self, reason: str, time: float) -> None:
        """Ask the human to intervene."""
        if reason != self.reason:
            self.reason = reason
            self.publish({"reason": reason, "time": time})

    def withdraw(self, time: float) -> None:
        """Help is no longer needed."""
        if self.reason is not None:
            self.reason = None
            self.publish({"reason": None, "time": time})
