"""Inverse kinematics of one arm (mink, on the arm's own kinematic copy): where the gripper must
be, pointing down at the table, to the seven joint angles that put it there."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
import numpy.typing as npt

from planhrc.execution.robot import Arm
from planhrc.sim.physics.cell import Cell
from planhrc.sim.physics.scene import ARM_JOINTS, attach_robot, robot_spec

Vector = npt.NDArray[np.float64]

#: How close a solution must come (metres, radians) to count as reaching the pose.
POSITION_TOL = 0.003
ANGLE_TOL = math.radians(1.5)


def grip_site(arm: Arm) -> str:
    """The name of the point between an arm's finger pads."""
    return f"baxter/{arm.value}_gripper/grip_site"


def down(yaw: float) -> Vector:
    """The rotation (3x3) of a grip site pointing straight down whose fingers close along the
    horizontal direction ``yaw`` (radians): the site's z axis is -z and its x axis the fingers'
    closing axis (the Rethink gripper's fingers slide along its base's y, the site's -x)."""
    c, s = math.cos(yaw), math.sin(yaw)
    closing = np.array([c, s, 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack([closing, np.cross(z, closing), z])


@dataclass(frozen=True)
class Solution:
    """An IK answer: joint angles, how far the gripper stays from the target, and the cost."""

    q: Vector
    position_error: float
    angle_error: float
    iterations: int
    seconds: float

    @property
    def reached(self) -> bool:
        """True when the pose is reached within the tolerances."""
        return self.position_error <= POSITION_TOL and self.angle_error <= ANGLE_TOL


class ArmIK:
    """One arm's IK: a grip-site frame task and a posture task, joint limits, the daqp solver."""

    def __init__(self, arm: Arm, cell: Cell, posture: Vector) -> None:
        spec = mujoco.MjSpec()
        attach_robot(spec, cell, robot_spec((arm,)))
        self.arm = arm
        self.model = spec.compile()
        self.adr = np.array(
            [self.model.joint(f"baxter/{arm.value}_{j}").qposadr[0] for j in ARM_JOINTS]
        )
        q0 = self.model.qpos0.copy()
        q0[self.adr] = posture
        self.configuration = mink.Configuration(self.model, q0)
        self.task = mink.FrameTask(
            grip_site(arm), "site", position_cost=1.0, orientation_cost=0.5, lm_damping=1e-3
        )
        self.posture = mink.PostureTask(self.model, cost=5e-3)
        self.posture.set_target(q0)
        # near the body the posture's pull leaves the grip a few mm short: a second try whose
        # posture only regularises
        self.loose = mink.PostureTask(self.model, cost=1e-5)
        self.loose.set_target(q0)
        self.limits = [mink.ConfigurationLimit(self.model)]
        self._q = q0
        self.calls = 0
        self.seconds: list[float] = []

    def solve(
        self, start: Vector, position: Vector, rotation: Vector, max_iterations: int = 40
    ) -> Solution:
        """Joint angles (7) that put the grip site at ``position`` with ``rotation``, from ``start``."""
        t0 = time.perf_counter()
        q = self._q.copy()
        q[self.adr] = start
        cfg = self.configuration
        cfg.update(q)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation).ravel())
        self.task.set_target(
            mink.SE3.from_rotation_and_translation(mink.SO3(quat), np.asarray(position))
        )
        dt = 0.05
        pos_err = ang_err = math.inf
        iterations = 0
        for posture, budget in ((self.posture, max_iterations), (self.loose, 4 * max_iterations)):
            for _ in range(budget):
                err = self.task.compute_error(cfg)
                pos_err, ang_err = float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))
                if pos_err <= POSITION_TOL * 0.3 and ang_err <= ANGLE_TOL * 0.3:
                    break
                tasks = [self.task, posture]
                v = mink.solve_ik(cfg, tasks, dt, "daqp", 1e-3, limits=self.limits)
                cfg.integrate_inplace(v, dt)
                iterations += 1
            err = self.task.compute_error(cfg)
            pos_err, ang_err = float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))
            if pos_err <= POSITION_TOL and ang_err <= ANGLE_TOL:
                break
        seconds = time.perf_counter() - t0
        self.calls += 1
        self.seconds.append(seconds)
        return Solution(cfg.q[self.adr].copy(), pos_err, ang_err, iterations, seconds)

    def site(self, q: Vector) -> tuple[Vector, Vector]:
        """The grip site's position and rotation (3x3) at joint angles ``q`` (forward kinematics)."""
        full = self._q.copy()
        full[self.adr] = q
        self.configuration.update(full)
        t = self.configuration.get_transform_frame_to_world(grip_site(self.arm), "site")
        return np.asarray(t.translation()), np.asarray(t.rotation().as_matrix())
