"""The executor's deadlines and ROSPlan statuses, driven by a scripted driver thread (no ROS needed)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from planhrc.execution.robot import MotionStatus, command_for
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame
from planhrc.model.orientations import OrientationSet
from planhrc.model.perception import quantize
from planhrc.model.rotation import Direction, Rotation
from planhrc.ros.codec import perception_doc
from planhrc.ros.dispatch import Dispatch, Feedback, FeedbackStatus
from planhrc.ros.proxies import DispatchingRobot, LatestPerception, PublishedHelp

OBJ = ArticulatedObject.chain(3, OrientationSet.uniform(4))
BEFORE = Configuration.from_angles(OBJ, Frame.RELATIVE, [0, 90, 90])
COMMAND = command_for(BEFORE, Rotation(2, Direction.ANTICLOCKWISE), 1, 0)


def _robot(
    answer: Callable[[DispatchingRobot, Dispatch], None] | None, **kw: Any
) -> tuple[DispatchingRobot, list[Dispatch], list[Feedback]]:
    sent: list[Dispatch] = []
    reports: list[Feedback] = []
    box: list[DispatchingRobot] = []

    def publish(d: Dispatch) -> None:
        sent.append(d)
        if answer is not None and d.name == "rotate":
            threading.Thread(target=answer, args=(box[0], d), daemon=True).start()

    robot = DispatchingRobot(publish, reports.append, time.monotonic, threading.Event(), **kw)
    box.append(robot)
    return robot, sent, reports


def test_achieved_after_enabled() -> None:
    def driver(robot: DispatchingRobot, d: Dispatch) -> None:
        robot.on_feedback(
            Feedback(d.action_id, 0, FeedbackStatus.ENABLED, {"expected_duration_s": 0.1})
        )
        time.sleep(0.05)
        robot.on_feedback(Feedback(d.action_id, 0, FeedbackStatus.ACHIEVED))

    robot, sent, reports = _robot(driver)
    outcome = robot.execute(COMMAND)
    assert outcome.status is MotionStatus.SUCCEEDED and outcome.steps_done == 1
    assert [d.name for d in sent] == ["rotate"] and not reports


def test_silent_driver_times_out_with_a_failure_on_feedback() -> None:
    robot, sent, reports = _robot(None, ack_timeout_s=0.2)
    t0 = time.monotonic()
    outcome = robot.execute(COMMAND)
    assert 0.2 <= time.monotonic() - t0 < 10  # waited for the deadline, not forever
    assert outcome.status is MotionStatus.FAILED and "did not acknowledge" in outcome.reason
    assert [d.name for d in sent] == ["rotate", "cancel_action"]
    (fb,) = reports
    assert fb.status is FeedbackStatus.FAILED and fb.information["timeout"] is True


def test_driver_dying_mid_motion_is_a_failure_within_the_budget() -> None:
    def driver(robot: DispatchingRobot, d: Dispatch) -> None:
        robot.on_feedback(
            Feedback(d.action_id, 0, FeedbackStatus.ENABLED, {"expected_duration_s": 0.2})
        )

    robot, _, reports = _robot(driver, slack=1.5, margin_s=0.1)
    t0 = time.monotonic()
    outcome = robot.execute(COMMAND)
    assert 0.35 <= time.monotonic() - t0 < 10  # 1.5 x 0.2 s + 0.1 s, not forever
    assert outcome.status is MotionStatus.FAILED and "no result" in outcome.reason
    assert reports[0].information["source"] == "executor"


def test_a_renewed_enabled_extends_the_deadline_and_its_silence_ends_it() -> None:
    """A physics driver says "action enabled" again while the motion runs: the deadline counts
    from the last renewal, so a motion longer than first announced still ends well; once the
    renewals stop, the budget of the last one runs out."""

    def renewing(robot: DispatchingRobot, d: Dispatch) -> None:
        for _ in range(6):  # 0.6 s in all, past the first budget of 1.5 x 0.1 s + 0.1 s
            robot.on_feedback(
                Feedback(d.action_id, 0, FeedbackStatus.ENABLED, {"expected_duration_s": 0.1})
            )
            time.sleep(0.1)
        robot.on_feedback(Feedback(d.action_id, 0, FeedbackStatus.ACHIEVED))

    robot, _, reports = _robot(renewing, slack=1.5, margin_s=0.1)
    outcome = robot.execute(COMMAND)
    assert outcome.status is MotionStatus.SUCCEEDED and not reports
    assert robot.renewals == 5

    def falls_silent(robot: DispatchingRobot, d: Dispatch) -> None:
        for _ in range(3):
            robot.on_feedback(
                Feedback(d.action_id, 0, FeedbackStatus.ENABLED, {"expected_duration_s": 0.1})
            )
            time.sleep(0.1)

    robot, _, reports = _robot(falls_silent, slack=1.5, margin_s=0.1)
    t0 = time.monotonic()
    outcome = robot.execute(COMMAND)
    assert 0.45 <= time.monotonic() - t0 < 10  # the last renewal at 0.2 s, then 0.25 s
    assert outcome.status is MotionStatus.FAILED and "of its last renewal" in outcome.reason
    assert reports[0].information["source"] == "executor"


def test_precondition_false_and_stray_feedback() -> None:
    def driver(robot: DispatchingRobot, d: Dispatch) -> None:
        robot.on_feedback(Feedback(d.action_id + 5, 0, FeedbackStatus.ACHIEVED))  # someone else's
        robot.on_feedback(
            Feedback(d.action_id, 0, FeedbackStatus.PRECONDITION_FALSE, {"reason": "busy"})
        )

    robot, _, _ = _robot(driver)
    outcome = robot.execute(COMMAND)
    assert outcome.status is MotionStatus.FAILED and outcome.reason == "precondition false: busy"
    assert [f.action_id for f in robot.ignored] == [6]


def test_no_driver_subscribed_is_a_failure_without_dispatching() -> None:
    robot, sent, _ = _robot(None, ack_timeout_s=0.2, drivers=lambda: 0)
    outcome = robot.execute(COMMAND)
    assert "no driver subscribed" in outcome.reason and [d.name for d in sent] == ["cancel_action"]


def test_perceiver_waits_for_a_fresh_reading_then_gives_up() -> None:
    stop = threading.Event()
    p = LatestPerception(OBJ, time.monotonic, 0.2, stop)
    old = perception_doc(quantize(OBJ, 0.0, BEFORE.absolute_degrees()))
    p.offer({**old, "stamp": time.monotonic() - 1.0})  # taken before the question
    t0 = time.monotonic()
    stale = p.perceive(7.0)
    assert not stale.certain and time.monotonic() - t0 >= 0.2 and "within 0.2 s" in stale.describe()

    def later() -> None:
        time.sleep(0.05)
        p.offer({**old, "stamp": time.monotonic()})

    threading.Thread(target=later, daemon=True).start()
    fresh = p.perceive(8.0)
    assert fresh.certain and fresh.time == 8.0 and fresh.configuration == BEFORE.to(Frame.ABSOLUTE)


def test_help_is_published_once_per_reason() -> None:
    docs: list[dict[str, object]] = []
    h = PublishedHelp(docs.append)
    h.request("no plan", 1.0)
    h.request("no plan", 2.0)
    h.withdraw(3.0)
    h.withdraw(4.0)
    assert docs == [{"reason": "no plan", "time": 1.0}, {"reason": None, "time": 3.0}]


def test_malformed_driver_documents_are_a_failure_not_a_crash() -> None:
    def driver(robot: DispatchingRobot, d: Dispatch) -> None:
        robot.on_feedback(
            Feedback(d.action_id, 0, FeedbackStatus.ENABLED, {"expected_duration_s": "soon"})
        )
        robot.on_feedback(Feedback(d.action_id, 0, FeedbackStatus.ACHIEVED, {"motion": "garbage"}))

    robot, _, _ = _robot(driver)
    outcome = robot.execute(COMMAND)
    assert outcome.status is MotionStatus.FAILED
    assert outcome.reason.startswith("unreadable feedback for action 1")
