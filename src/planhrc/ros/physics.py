"""The physics cell (``--world physics``) behind the world and robot nodes.

MuJoCo's model and data belong to the world's thread: it steps them, carries out Baxter's
motions, and is the only one to read them. So everything taken from the cell is published from
that thread, by an observer the physics world calls every control period, each at its own rate
in simulated time: Baxter's joint states, the camera (marker poses from the true pose, or the
head camera rendered by MuJoCo), and the driver's renewals of "action enabled". Simulated time
keeps to the wall clock times ``speed`` through a per-tick hook (``WallClockPacer``); when the
physics steps slower than that it simply runs as fast as it can.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image, JointState

from planhrc.perception.convention import Homography
from planhrc.ros import graph
from planhrc.ros.core import READINGS
from planhrc.ros.messages import image_msg
from planhrc.ros.sim import RobotNode, WorldNode
from planhrc.sim.physics.camera import PhysicsFrames
from planhrc.sim.physics.joints import JointSample
from planhrc.sim.physics.world import PhysicsWorld
from planhrc.sim.scenario import Scenario

#: The head camera's frame, as a real Baxter names it.
HEAD_FRAME = "head_camera"
#: Wall seconds a physics motion may spend planning (IK for every path) before it moves.
PLANNING_S = 5.0


class Rate:
    """Due every ``period`` simulated seconds; a slow world skips what it missed, never bursts."""

    def __init__(self, hz: float, start: float) -> None:
        self.period = 1.0 / hz
        self.due = start

    def ready(self, now: float) -> bool:
        """True (and the next one scheduled) when the next publication is due."""
        if now < self.due - 1e-9:
            return False
        self.due += self.period
        if self.due <= now:
            self.due = now + self.period
        return True


def joint_state_msg(sample: JointSample, stamp: Any) -> Any:
    """A sensor_msgs/JointState of one sample (joint states carry no frame)."""
    msg: Any = JointState()
    msg.header.stamp = stamp
    msg.name = list(sample.names)
    msg.position = list(sample.positions)
    msg.velocity = list(sample.velocities)
    msg.effort = list(sample.efforts)
    return msg


class CellPublisher:
    """The world thread's observer of the physics cell: joint states at ``joint_hz``, marker
    poses or head-camera frames at ``camera_hz`` (simulated time), and the driver's renewals."""

    def __init__(
        self,
        world_node: WorldNode,
        world: PhysicsWorld,
        robot: RobotNode | None,
        joint_hz: float,
        camera_hz: float,
        frames: PhysicsFrames | None,
    ) -> None:
        self.world_node, self.robot, self.frames = world_node, robot, frames
        self.node: Node = world_node.node
        self.joints = self.node.create_publisher(JointState, graph.JOINT_STATES.name, READINGS)
        self.images = (
            None
            if frames is None
            else self.node.create_publisher(Image, graph.IMAGE.name, READINGS)
        )
        now = world.now()
        self.joint_rate, self.camera_rate = Rate(joint_hz, now), Rate(camera_hz, now)
        self.published = {"joint_states": 0, "markers": 0, "images": 0}
        self.closed = False

    def __call__(self, world: PhysicsWorld) -> None:
        """One control period has passed."""
        if self.closed:  # shutting down: the nodes are about to go
            return
        now = world.now()
        if self.joint_rate.ready(now):
            stamp = self.node.get_clock().now().to_msg()
            self.joints.publish(joint_state_msg(world.engine.joint_states(), stamp))
            self.published["joint_states"] += 1
        if self.camera_rate.ready(now):
            if self.frames is None:
                self.world_node.publish_markers()
                self.published["markers"] += 1
            else:
                self.publish_frame(self.frames)
        if self.robot is not None:
            self.robot.renew(world, time.monotonic())

    def publish_frame(self, frames: PhysicsFrames) -> None:
        """The head camera's view now, grey as the detector reads it (a third of bgr8's bytes
        over DDS for each 1280x960 frame), stamped when it was taken."""
        assert self.images is not None
        stamp = self.node.get_clock().now().to_msg()
        image = frames.grab().image
        grey = image.mean(axis=2).astype(np.uint8) if image.ndim == 3 else image
        msg: Any = image_msg(grey, "mono8")
        msg.header.stamp, msg.header.frame_id = stamp, HEAD_FRAME
        self.images.publish(msg)
        self.published["images"] += 1


def head_homography(scenario: Scenario) -> Homography:
    """The head camera's table-to-image homography, from the cell rebuilt from the scenario (the
    perception node in a process of its own, as a calibrated fixed camera's would be known);
    the scenario must already be placed in the cell (``placed_in_cell``)."""
    from planhrc.model.pose import ObjectPose
    from planhrc.sim.physics.camera import marker_homography
    from planhrc.sim.physics.cellbuild import make_engine

    pose = ObjectPose.of(scenario.task.initial, scenario.start_base)
    engine = make_engine(pose, scenario.physics, scenario.task.geometry)
    return marker_homography(engine, engine.cell.head)
