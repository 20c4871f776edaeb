"""The simulated cell as ROS 2 nodes: the world (camera, human, help) and the dual-arm driver.

The world's clock is paced against the wall clock (``speed`` simulated seconds per second) and
advanced by one thread only, which also carries out the driver's motions; ROS callbacks only
queue work for it, so interventions from the ``human`` topic land between ticks, also while the
robot moves (Figure 16).
"""

from __future__ import annotations

import queue
import random
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from geometry_msgs.msg import PoseArray
from rclpy.context import Context
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import String

from planhrc.errors import InvalidValueError, PlanhrcError
from planhrc.execution.robot import MotionCommand, MotionOutcome
from planhrc.model.configuration import Goal
from planhrc.model.geometry import Feasibility
from planhrc.model.geometry_spec import ANCHORED_NO_UPSTREAM
from planhrc.model.pose import ObjectPose
from planhrc.ros import graph
from planhrc.ros.core import EVENTS, LATCHED, READINGS
from planhrc.ros.dispatch import CANCEL, Dispatch, Feedback, FeedbackStatus
from planhrc.ros.messages import doc_of, image_msg, markers_of_pose, string_msg
from planhrc.sim.human import Act, Intervention, Trigger
from planhrc.sim.perceiver import PerceptionNoise, SimulatedPerceiver
from planhrc.sim.robot import Durations
from planhrc.sim.world import World

if TYPE_CHECKING:
    from planhrc.perception.render import Camera
    from planhrc.perception.sources import SimulatedFrames


class PacedWorld(World):
    """A World whose simulated time keeps pace with the wall clock; stops waiting on shutdown."""

    def __init__(
        self,
        pose: ObjectPose,
        goal: Goal,
        tick_s: float,
        speed: float,
        stop: threading.Event,
        feasibility: Feasibility | None = None,
    ):
        super().__init__(pose, goal, tick_s, feasibility=feasibility)
        if not speed > 0:
            raise InvalidValueError(f"--speed must be positive, got {speed}")
        self.speed = speed
        self.stop = stop
        self._wall0 = time.monotonic()

    def wait(self, seconds: float) -> None:
        """Advance tick by tick, sleeping until the wall clock catches up with each tick."""
        end = self.now() + max(0.0, seconds)
        while self.now() < end - 1e-9:
            step = min(self.tick_s, end - self.now())
            due = self._wall0 + (self.now() + step) / self.speed
            if self.stop.wait(max(0.0, due - time.monotonic())):
                return
            super().wait(step)


def intervention_of(
    doc: dict[str, Any], n: int, anchored: bool = False, physical: bool = False
) -> Intervention:
    """An intervention from the human topic, due at once (``{"act": "rotate", "joint": 2, ...}``);
    an upstream turn of an anchored object is refused in the physical model (docs/spec.md §8.5)."""
    try:
        act = Act(doc.get("act", ""))
    except ValueError:
        known = ", ".join(a.value for a in Act)
        raise InvalidValueError(f"human: unknown act {doc.get('act')!r}; known: {known}") from None
    joint = int(doc.get("joint", 0))
    if act is Act.ROTATE and not 1 <= joint <= n:
        raise InvalidValueError(f"human: rotate needs a joint in 1..{n}, got {joint}")
    if act is Act.ROTATE and anchored and physical and bool(doc.get("upstream", False)):
        raise InvalidValueError(f"human: {ANCHORED_NO_UPSTREAM}")
    return Intervention(
        Trigger.AT,
        0.0,
        act,
        joint=joint,
        degrees=float(doc.get("degrees", 0.0)),
        upstream=bool(doc.get("upstream", False)),
        dx=float(doc.get("dx", 0.0)),
        dy=float(doc.get("dy", 0.0)),
    )


class QueuedHuman:
    """A Human whose actions arrive from ROS callbacks and are applied at the next tick."""

    def __init__(self) -> None:
        self._queue: queue.SimpleQueue[Callable[[World], None]] = queue.SimpleQueue()

    def put(self, change: Callable[[World], None]) -> None:
        """Apply a change to the world at its next tick."""
        self._queue.put(change)

    def act(self, world: World) -> None:
        """Apply everything queued."""
        while True:
            try:
                change = self._queue.get_nowait()
            except queue.Empty:
                return
            change(world)

    def pending(self, world: World) -> bool:
        """Topic interventions never keep an episode open."""
        return False


class WorldNode:
    """Publishes what a perfect (or noisy) overhead camera sees; takes the human's interventions."""

    def __init__(
        self,
        context: Context,
        namespace: str,
        world: World,
        human: QueuedHuman,
        noise: PerceptionNoise,
        seed: int,
        camera_hz: float | None,
        camera: Camera | None = None,
    ):
        """``camera_hz`` None: no timers, the world's own thread publishes (the physics cell,
        whose state only that thread may read)."""
        self.node = Node(graph.Node.WORLD.value, context=context, namespace=namespace)
        self.world, self.human = world, human
        # read once, here: the physics world's pose is MuJoCo's, for the world's thread only
        self.object, self.physical = world.pose.object, world.feasibility is not None
        self.camera = SimulatedPerceiver(world, noise, random.Random(f"{seed}-perception"))
        self.interventions = 0
        self.markers = self.node.create_publisher(PoseArray, graph.MARKERS.name, READINGS)
        self.node.create_subscription(String, graph.HUMAN.name, self.on_human, EVENTS)
        self.node.create_subscription(String, graph.HELP.name, self.on_help, LATCHED)
        self.frames: SimulatedFrames | None = None
        if camera is None:
            if camera_hz is not None:
                self.node.create_timer(1.0 / camera_hz, self.publish_markers)
            return
        from planhrc.perception.camera import CAMERA_LIKE
        from planhrc.perception.sources import SimulatedFrames

        rng = np.random.default_rng(seed)
        self.frames = SimulatedFrames(lambda: world.pose, camera, imaging=CAMERA_LIKE, rng=rng)
        self.images = self.node.create_publisher(Image, graph.IMAGE.name, READINGS)
        if camera_hz is not None:
            self.node.create_timer(1.0 / camera_hz, self.publish_image)

    def publish_markers(self) -> None:
        """One camera frame: the true pose with the scenario's noise and occlusions."""
        w = self.world
        reading = self.camera.perceive(w.now())
        seen = [m is not None for m in reading.measured]
        angles = tuple(
            a if m is None else m for a, m in zip(w.pose.angles, reading.measured, strict=True)
        )
        msg: Any = markers_of_pose(ObjectPose(w.pose.object, w.pose.base, angles), seen)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.markers.publish(msg)

    def publish_image(self) -> None:
        """One rendered camera frame of the true pose (grey, as the detector reads it)."""
        assert self.frames is not None
        stamp = self.node.get_clock().now().to_msg()
        frame = self.frames.grab()
        grey = frame.image.mean(axis=2).astype(np.uint8) if frame.image.ndim == 3 else frame.image
        msg: Any = image_msg(grey, "mono8")
        msg.header.stamp, msg.header.frame_id = stamp, "camera"
        self.images.publish(msg)

    def on_human(self, msg: Any) -> None:
        """An intervention on the object, applied at the world's next tick."""
        try:
            obj = self.object
            iv = intervention_of(doc_of(msg, "human"), obj.n, obj.anchored, self.physical)
        except PlanhrcError as exc:
            self.node.get_logger().error(f"intervention ignored: {exc}")
            return
        self.interventions += 1
        self.node.get_logger().info(f"human: {iv.describe()}")
        self.human.put(iv.apply)

    def on_help(self, msg: Any) -> None:
        """The monitor asks for help (or withdraws the request)."""
        try:
            doc = doc_of(msg, "help")
        except PlanhrcError as exc:
            self.node.get_logger().error(f"help message ignored: {exc}")
            return
        reason = doc.get("reason")
        if reason is None:
            self.human.put(lambda w: w.withdraw(w.now()))
        else:
            self.human.put(lambda w: w.request(str(reason), w.now()))


class DrivenRobot(Protocol):
    """What the driver node needs of a robot: the kinematic ``SimulatedRobot`` or Baxter in the
    physics cell (``PhysicsRobot``)."""

    @property
    def world(self) -> World:
        """The world the robot acts in."""
        ...

    @property
    def durations(self) -> Durations:
        """The behaviours' nominal durations (the first estimate of a motion's length)."""
        ...

    def execute(self, command: MotionCommand) -> MotionOutcome:
        """Carry out one motion (in the world's thread)."""
        ...

    def cancel(self, reason: str) -> None:
        """Stop the motion in progress soon."""
        ...


#: Wall seconds between two renewals of "action enabled" while a motion runs.
RENEW_EVERY_S = 0.5
#: Wall seconds before the achieved rate of simulated time is trusted over ``speed``.
RATE_AFTER_S = 0.2


class RobotNode:
    """The simulated dual-arm robot as an action_dispatch driver with ROSPlan feedback.

    ``planning_s``: wall seconds allowed, on top of the nominal durations, before a motion
    starts (Baxter in physics plans every arm path by IK first, at whatever speed the CPU has).
    """

    def __init__(
        self,
        context: Context,
        namespace: str,
        robot: DrivenRobot,
        speed: float,
        planning_s: float = 0.0,
    ):
        self.node = Node(graph.Node.ROBOT.value, context=context, namespace=namespace)
        self.robot, self.speed, self.planning_s = robot, speed, planning_s
        # read once, before the world's thread starts: the physics world's pose is MuJoCo's,
        # which only that thread may read
        self.object = robot.world.pose.object
        self.feedback = self.node.create_publisher(String, graph.FEEDBACK.name, EVENTS)
        self.node.create_subscription(String, graph.DISPATCH.name, self.on_dispatch, EVENTS)
        self.work: queue.SimpleQueue[tuple[Dispatch, MotionCommand]] = queue.SimpleQueue()
        self.busy: Dispatch | None = None
        self.renewals = 0
        self._lock = threading.Lock()
        self._renew_at = 0.0
        self._since: tuple[int, float, float] | None = None  # action, wall and sim at its start

    def _send(self, fb: Feedback) -> None:
        self.feedback.publish(string_msg(fb.doc()))

    def expected_s(self, command: MotionCommand) -> float:
        """Wall seconds the motion should take at this speed."""
        d = self.robot.durations
        sim = d.grasp_hold_s + d.grasp_move_s + d.rotation(command.relative_delta) + d.release_s
        return sim / self.speed + self.planning_s

    def renew(self, world: World, wall: float) -> None:
        """In the world's thread, while a motion runs: "action enabled" again with the wall
        seconds left of the motion as the robot planned it (``world.activity``), at the rate
        simulated time has actually kept since the motion began (physics under load runs
        slower than ``speed``). Nothing once the planned time is up: a motion that overruns its
        plan meets the executor's deadline."""
        with self._lock:
            d = self.busy
        a = world.activity
        if d is None or a is None or wall < self._renew_at:
            return
        now = world.now()
        if self._since is None or self._since[0] != d.action_id:
            self._since = (d.action_id, wall, now)
        _, wall0, sim0 = self._since
        left = a.start + a.duration - now
        if left <= 0:
            return
        rate = self.speed
        if wall - wall0 > RATE_AFTER_S:
            rate = min(self.speed, max((now - sim0) / (wall - wall0), 1e-3))
        self._renew_at = wall + RENEW_EVERY_S
        self.renewals += 1
        info = {"expected_duration_s": left / rate, "renewed": True}
        self._send(Feedback(d.action_id, d.plan_id, FeedbackStatus.ENABLED, info))

    def cancel_current(self, reason: str) -> bool:
        """Cancel the motion in progress (shutdown); True if there was one."""
        with self._lock:
            if self.busy is None:
                return False
            self.robot.cancel(reason)
            return True

    def on_dispatch(self, msg: Any) -> None:
        """Accept a motion (action enabled), refuse it (precondition false), or cancel one."""
        try:
            d = Dispatch.of(doc_of(msg, "action_dispatch"))
        except PlanhrcError as exc:
            self.node.get_logger().error(f"dispatch ignored: {exc}")
            return
        with self._lock:
            if d.name == CANCEL:
                if self.busy is not None and self.busy.action_id == d.action_id:
                    self.robot.cancel(str(d.parameters.get("reason", "cancelled")))
                return
            refuse = self._refusal(d)
            if refuse is not None:
                info = {"reason": refuse}
                self._send(
                    Feedback(d.action_id, d.plan_id, FeedbackStatus.PRECONDITION_FALSE, info)
                )
                return
            command = d.command(self.object)
            self.busy = d
        self._send(
            Feedback(
                d.action_id,
                d.plan_id,
                FeedbackStatus.ENABLED,
                {"expected_duration_s": self.expected_s(command)},
            )
        )
        self.work.put((d, command))

    def _refusal(self, d: Dispatch) -> str | None:
        if self.busy is not None:
            return f"busy with action {self.busy.action_id}"
        try:
            command = d.command(self.object)
            self.object.check_joint(command.rotation.joint)
        except PlanhrcError as exc:
            return str(exc)
        return None

    def carry_out(self, d: Dispatch, command: MotionCommand) -> None:
        """Run the motion on the simulated robot (in the world's thread) and report it."""
        outcome = self.robot.execute(command)
        with self._lock:
            self.busy = None
        self._send(Feedback.of_outcome(d, outcome))


def run_world(world: World, robot: RobotNode | None, stop: threading.Event) -> str | None:
    """The world's only thread: carry out queued motions, otherwise let time pass in ticks.
    Returns why the world cannot go on (an unsound physics simulation), or None on shutdown."""
    while not stop.is_set():
        if world.failure is not None:  # the physics stands still from now on
            return world.failure
        if robot is not None:
            try:
                d, command = robot.work.get_nowait()
            except queue.Empty:
                pass
            else:
                robot.carry_out(d, command)
                continue
        world.wait(world.tick_s)
    return None
