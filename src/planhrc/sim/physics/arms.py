"""Baxter's two arms: paths of the grip site planned through IK before a motion starts, then
played on the servos at the control rate; one code path for both arms.

A path is a list of joint-angle targets, one per control period: Cartesian segments (the
gripper pointing down, its yaw interpolated) or an arc about a joint, each waypoint solved by
the arm's IK warm-started from the one before. A waypoint the IK cannot reach makes the whole
path unreachable, before anything moves.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from planhrc.execution.robot import Arm
from planhrc.model.pose import ObjectPose
from planhrc.sim.physics.cell import Cell
from planhrc.sim.physics.engine import Engine, Part
from planhrc.sim.physics.ik import ArmIK, down
from planhrc.sim.physics.scene import ARM_KP, ARM_KV

Vector = npt.NDArray[np.float64]

#: The control period (s): the arms' targets change at 50 Hz.
CONTROL_DT = 0.02
#: Speeds of the gripper in free space (m/s) and of its yaw (rad/s).
SPEED, YAW_SPEED = 0.35, 1.5
#: How far the gripper may turn from its set rotation at a free-space waypoint (radians).
FREE_ANGLE = math.radians(5.0)
#: A posture per arm that the IK's posture task pulls towards (elbow up, wrist down), radians.
POSTURE = {
    Arm.RIGHT: np.array([0.35, -0.75, 0.0, 1.65, 0.0, 0.65, 0.0]),
    Arm.LEFT: np.array([-0.35, -0.75, 0.0, 1.65, 0.0, 0.65, 0.0]),
}
#: The parts of the robot per arm (the torso belongs to neither).
_ROBOT_PARTS = {
    int(Part.LEFT_ARM): Arm.LEFT,
    int(Part.LEFT_FINGERS): Arm.LEFT,
    int(Part.RIGHT_ARM): Arm.RIGHT,
    int(Part.RIGHT_FINGERS): Arm.RIGHT,
}
#: The arms' own geoms (not the fingers, which reach down to the table to grasp).
_ARM_BODY = (int(Part.LEFT_ARM), int(Part.RIGHT_ARM))
#: How far (seconds) a position servo trails a moving target: its damping over its stiffness.
SERVO_LAG = ARM_KV / ARM_KP
#: Where each gripper waits between motions (table frame, metres above the table top).
HOME = {Arm.RIGHT: (0.52, -0.12, 0.30), Arm.LEFT: (-0.52, -0.12, 0.30)}


@dataclass(frozen=True)
class Path:
    """Joint targets for one arm, one per control period, and where the grip site ends."""

    arm: Arm
    targets: tuple[Vector, ...]
    end: Vector
    rotation: Vector  # of the grip site at the end (3x3)

    @property
    def seconds(self) -> float:
        """How long playing the path takes."""
        return len(self.targets) * CONTROL_DT

    @property
    def start_of_next(self) -> tuple[Vector, Vector, Vector]:
        """(joint angles, position, rotation) where a path after this one starts."""
        return self.targets[-1], self.end, self.rotation

    def commands(self) -> Iterator[Vector]:
        """The servo setpoints that make the arm follow the targets: each target led by the
        servos' damping lag (kv/kp times the path's joint velocity). A position servo with
        damping trails a moving target by that much; translation and the wrist's turn would
        trail by different amounts, and a gripper carrying a link about its joint would fight
        the joint (a wrist that leads the grasp point twists the link against the hinge)."""
        t = self.targets
        n = len(t)
        for i in range(n):
            before, after = t[max(0, i - 1)], t[min(n - 1, i + 1)]
            span = (min(n - 1, i + 1) - max(0, i - 1)) * CONTROL_DT
            yield t[i] + SERVO_LAG * (after - before) / span if span > 0 else t[i]


class Unreachable(Exception):
    """A waypoint of a path the arm's IK cannot reach (the message says where, how far short)."""


def smooth(s: float) -> float:
    """A smoothstep: zero speed at both ends."""
    return s * s * (3.0 - 2.0 * s)


def wrap(a: float) -> float:
    """An angle (radians) into (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def yaw_of(rotation: Vector) -> float:
    """The heading of a grip site's closing axis (its x axis) on the table (radians)."""
    return math.atan2(float(rotation[1, 0]), float(rotation[0, 0]))


def turn_z(rotation: Vector, angle: float) -> Vector:
    """A rotation turned about the world's vertical by ``angle`` (radians)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ rotation


def _quat(rotation: Vector) -> Vector:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rotation).ravel())
    return q


def slerp(a: Vector, b: Vector, s: float) -> Vector:
    """The rotation a fraction ``s`` of the way from ``a`` to ``b`` (3x3 matrices)."""
    qa, qb = _quat(a), _quat(b)
    if float(qa @ qb) < 0:
        qb = -qb
    dot = min(1.0, float(qa @ qb))
    theta = math.acos(dot)
    if theta < 1e-9:
        q = qa
    else:
        q = (math.sin((1 - s) * theta) * qa + math.sin(s * theta) * qb) / math.sin(theta)
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, q / np.linalg.norm(q))
    return out.reshape(3, 3)


def _angle(a: Vector, b: Vector) -> float:
    """The angle between two rotations (radians)."""
    c = (float(np.trace(a.T @ b)) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


class Arms:
    """The IK of each arm and the poses their servos hold; paths are planned from those poses."""

    def __init__(self, engine: Engine, cell: Cell) -> None:
        self.engine = engine
        self.cell = cell
        self.ik = {arm: ArmIK(arm, cell, POSTURE[arm]) for arm in Arm}
        self.home = {arm: self._home(arm) for arm in Arm}

    def _home(self, arm: Arm) -> Vector:
        x, y, h = HOME[arm]
        target = np.array([x, y, self.cell.table_height + h])
        sol = self.ik[arm].solve(POSTURE[arm], target, down(math.pi / 2), 400)
        if sol.position_error > 0.01:
            raise RuntimeError(f"the {arm.value} arm's home pose is out of reach ({sol})")
        return sol.q

    def commanded(self, arm: Arm) -> tuple[Vector, Vector, Vector]:
        """(joint targets, grip site position, rotation) the arm's servos hold now."""
        q = self.engine.arm_target(arm)
        p, r = self.ik[arm].site(q)
        return q, p, r

    def measured_yaw(self, arm: Arm) -> float:
        """The gripper's yaw from the arm's joint angles as they are (proprioception)."""
        _, r = self.ik[arm].site(self.engine.arm_q(arm))
        return yaw_of(r)

    def line(
        self,
        arm: Arm,
        start: tuple[Vector, Vector, Vector],
        points: list[Vector],
        rotation: Vector,
        speed: float = SPEED,
        free: float = 0.0,
    ) -> Path:
        """Straight segments through ``points`` from ``start`` (q, position, rotation), the
        gripper turning to ``rotation`` on the way; Unreachable when a waypoint is out of reach.
        ``free`` (metres): in free space the gripper need only pass near its waypoints, all but
        the last one within this; the last, where the next path starts, within the IK's own
        tolerance. (Stretched to the far edge of its reach, Baxter's gripper pointing down
        reaches a few mm less high over the table than at it: measured 0.74 m from the shoulder,
        3-7 mm short at travel height, not at the grasp.)"""
        q, p, r0 = start
        targets: list[Vector] = []
        total = sum(
            float(np.linalg.norm(b - a)) for a, b in zip([p, *points[:-1]], points, strict=True)
        )
        turn = _angle(r0, rotation)
        done = 0.0
        for j, (a, b) in enumerate(zip([p, *points[:-1]], points, strict=True)):
            length = float(np.linalg.norm(b - a))
            share = length / total if total > 1e-9 else 1.0
            secs = max(length / speed, turn * share / YAW_SPEED, 0.2)
            n = max(1, math.ceil(secs / CONTROL_DT))
            for i in range(1, n + 1):
                s = smooth(i / n)
                frac = (done + length * s) / total if total > 1e-9 else s
                last = j == len(points) - 1 and i == n
                q = self._solve(
                    arm, q, a + (b - a) * s, slerp(r0, rotation, frac), 0.0 if last else free
                )
                targets.append(q)
            done += length
        return Path(arm, tuple(targets), points[-1].copy(), rotation)

    def arc(
        self,
        arm: Arm,
        start: tuple[Vector, Vector, Vector],
        pivot: Vector,
        degrees: float,
        seconds: float,
    ) -> Path:
        """The grip site carried about a vertical axis through ``pivot`` by ``degrees``, the
        gripper turning with it."""
        q, p, r0 = start
        n = max(1, math.ceil(seconds / CONTROL_DT))
        targets = []
        rel = p[:2] - pivot[:2]
        end, rot = p, r0
        for i in range(1, n + 1):
            a = math.radians(degrees) * smooth(i / n)
            c, s = math.cos(a), math.sin(a)
            end = np.array(
                [pivot[0] + rel[0] * c - rel[1] * s, pivot[1] + rel[0] * s + rel[1] * c, p[2]]
            )
            rot = turn_z(r0, a)
            q = self._solve(arm, q, end, rot)
            targets.append(q)
        return Path(arm, tuple(targets), end, rot)

    def joints(self, arm: Arm, start: Vector, goal: Vector, seconds: float) -> Path:
        """A joint-space path (no IK): for going home, where the gripper's way is free."""
        n = max(1, math.ceil(seconds / CONTROL_DT))
        targets = tuple(start + (goal - start) * smooth(i / n) for i in range(1, n + 1))
        p, r = self.ik[arm].site(goal)
        return Path(arm, targets, p, r)

    def solve(self, arm: Arm, q: Vector, point: Vector, rotation: Vector) -> Vector:
        """Joint angles that put the grip site at ``point`` turned to ``rotation``, starting
        from ``q``; Unreachable when the IK cannot get there."""
        return self._solve(arm, q, point, rotation)

    def _solve(
        self, arm: Arm, q: Vector, point: Vector, rotation: Vector, free: float = 0.0
    ) -> Vector:
        sol = self.ik[arm].solve(q, point, rotation)
        if free > 0.0 and sol.position_error <= free and sol.angle_error <= FREE_ANGLE:
            return sol.q
        if not sol.reached:
            raise Unreachable(
                f"the {arm.value} arm cannot reach ({point[0]:.3f}, {point[1]:.3f}) m: "
                f"{sol.position_error * 1000:.0f} mm, {math.degrees(sol.angle_error):.1f} deg short"
            )
        return sol.q


class Clearance:
    """Checks planned arm postures in a kinematic copy of the whole cell whose robot geoms are
    inflated by ``margin``: what would touch (the two arms, an arm and a link it does not grasp,
    an arm and the table), before anything moves."""

    def __init__(self, engine: Engine, margin: float = 0.015) -> None:
        import copy

        self.engine = engine
        self.model = copy.copy(engine.model)
        robot = np.isin(engine.part, list(_ROBOT_PARTS))
        self.model.geom_margin[robot] += margin
        self.data = mujoco.MjData(self.model)
        self.margin = margin

    def check(
        self,
        postures: dict[Arm, Vector],
        pose: ObjectPose,
        grasped: dict[Arm, int],
        arms_only: bool = False,
    ) -> str | None:
        """Why the arms at ``postures`` (the others where they are) with the object at ``pose``
        are not clear, or None; with ``arms_only``, only whether they keep clear of each other."""
        e, d, m = self.engine, self.data, self.model
        d.qpos[:] = e.data.qpos
        e.write_pose(d.qpos, pose)
        for arm, posture in postures.items():
            d.qpos[e.arm_qpos[arm]] = posture
        mujoco.mj_fwdPosition(m, d)
        for i in range(d.ncon):
            g1, g2 = (int(g) for g in d.contact.geom[i])
            p1, p2 = int(e.part[g1]), int(e.part[g2])
            a1, a2 = _ROBOT_PARTS.get(p1), _ROBOT_PARTS.get(p2)
            if a1 is not None and a2 is not None and a1 is not a2:
                return f"the arms would come within {self.margin * 100:.1f} cm of each other"
            if arms_only:
                continue
            for side, p, other in ((a1, p1, p2), (a2, p2, p1)):
                if side is not None and p in _ARM_BODY and other == int(Part.TABLE):
                    return (
                        f"the {side.value} arm would come within {self.margin * 100:.1f} cm "
                        "of the table"
                    )
            for side, g in ((a1, g2), (a2, g1)):
                k = int(e.link_of[g])
                if side is not None and k and grasped.get(side) != k:
                    return (
                        f"the {side.value} arm would come within {self.margin * 100:.1f} cm of l{k}"
                    )
        return None


def play(
    engine: Engine,
    paths: list[Path],
    wait: Callable[[float], None],
    stop: Callable[[], str | None],
) -> Iterator[int]:
    """Play paths side by side (one target per arm per period); yields each period's index and
    stops early when ``stop()`` gives a reason."""
    longest = max(len(p.targets) for p in paths)
    for i in range(longest):
        for p in paths:
            if i < len(p.targets):
                engine.set_arm_target(p.arm, p.targets[i])
        wait(CONTROL_DT)
        yield i
        if stop() is not None:
            return
