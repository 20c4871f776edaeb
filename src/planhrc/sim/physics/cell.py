"""The physics cell's layout: table, Baxter's stand, the cameras, and what the arms can reach.

Plain numbers, no engine: a scenario is checked against the cell (the object on the table and
within an arm's reach) when it loads, before MuJoCo is imported. Frames: the table frame of
perception (metres, x to the robot's right, y away from it, the table's centre at the origin) is
MuJoCo's world x, y; z is up, the floor at 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planhrc.errors import InvalidValueError
from planhrc.execution.robot import Arm
from planhrc.model.material import ObjectPhysics
from planhrc.model.pose import ObjectPose
from planhrc.perception.convention import DEFAULT_CONVENTION, Table

#: Where an arm's shoulder (its s0 axis) stands relative to the torso, in the robot's frame
#: turned to face +y: robosuite's Baxter MJCF, arm mounts at ±0.2196 m turned by 45°.
SHOULDER = (0.259, 0.064)


@dataclass(frozen=True)
class CameraMount:
    """A camera: where it is and looks (world metres), vertical field of view, image size."""

    name: str
    position: tuple[float, float, float]
    target: tuple[float, float, float]
    fovy_deg: float
    size: tuple[int, int]

    def __post_init__(self) -> None:
        if not 5.0 <= self.fovy_deg <= 120.0:
            raise InvalidValueError(f"camera {self.name}: fovy {self.fovy_deg} outside 5..120 deg")
        if min(self.size) < 8 or max(self.size) > 4096:
            raise InvalidValueError(f"camera {self.name}: size {self.size} outside 8..4096 px")

    @property
    def focal_px(self) -> float:
        """Focal length in pixels (square pixels)."""
        return self.size[1] / 2 / math.tan(math.radians(self.fovy_deg) / 2)


def _head_camera(robot: tuple[float, float], mount: float, table: float) -> CameraMount:
    """A Kinect-like camera on top of Baxter's head, over its screen, looking down at the table
    (Section 5.3): 1280x960, 45° vertical field of view, about 1.1 m from the table's middle."""
    x, y = robot
    return CameraMount("head", (x, y + 0.21, mount + 0.80), (x, y + 0.64, table), 45.0, (1280, 960))


def _overhead_camera(table: float) -> CameraMount:
    """For people (video, storyboard): high over the table's far side, looking down at it and
    at Baxter across it (straight down, the arms would hide the links)."""
    return CameraMount("overhead", (0.0, 0.95, table + 1.25), (0.0, -0.12, table), 50.0, (800, 600))


@dataclass(frozen=True)
class Cell:
    """The table (perception's, with its corner markers), Baxter's stand and the cameras."""

    table: Table = DEFAULT_CONVENTION.table
    table_height: float = 0.75
    robot: tuple[float, float] = (0.0, -0.55)
    mount_height: float = 0.95
    reach: float = 0.76  # the farthest a grasp can be from a shoulder, horizontally (measured)
    near: float = 0.38  # the nearest (an arm cannot fold its gripper onto its own shoulder)
    #: The nearest table y the head camera sees past Baxter's own torso (measured at home: the
    #: torso fills its image below row 820, the table's y = -0.22 there; 2 cm spare), for |x|
    #: up to ``view_half_width`` (rays cast from the camera: at x = ±0.6 m the image's sides
    #: cut the near table off; ``tests/test_physics_world.py`` casts them again).
    view_near: float = -0.20
    view_half_width: float = 0.5
    head_mount: CameraMount | None = None  # None: the Kinect-like one on Baxter's head
    overhead_mount: CameraMount | None = None  # None: straight down over the table

    @property
    def head(self) -> CameraMount:
        """The camera perception reads: on Baxter's head, looking down at the table."""
        return self.head_mount or _head_camera(self.robot, self.mount_height, self.table_height)

    @property
    def overhead(self) -> CameraMount:
        """The camera for people: straight down over the table."""
        return self.overhead_mount or _overhead_camera(self.table_height)

    def shoulder(self, arm: Arm) -> tuple[float, float]:
        """Where an arm's shoulder stands on the table plane."""
        sx, sy = SHOULDER
        x = self.robot[0] + (sx if arm is Arm.RIGHT else -sx)
        return (x, self.robot[1] + sy)

    def reaches(self, arm: Arm, point: tuple[float, float]) -> bool:
        """True when a grasp at ``point`` is within the arm's reach."""
        d = math.dist(self.shoulder(arm), point)
        return self.near <= d <= self.reach

    def margin(self, pose: ObjectPose) -> float:
        """How far inside the reach band the worst link middle lies (metres; negative: out)."""
        worst = math.inf
        for centre in pose.link_centres():
            best = max(
                min(self.reach - d, d - self.near)
                for d in (math.dist(self.shoulder(arm), centre) for arm in Arm)
            )
            worst = min(worst, best)
        return worst

    def placement(self, pose: ObjectPose, also: tuple[ObjectPose, ...] = ()) -> tuple[float, float]:
        """Where to put j1 so that the pose (and ``also``: the goal's, with j1 where the pose
        has it) lies on the table in the arms' best reach: shifted on a 1 cm grid, the largest
        reach margin of the worst link of any of them."""
        xs = [p[0] for p in pose.joints()]
        ys = [p[1] for p in pose.joints()]
        cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
        best: tuple[tuple[bool, bool, int, float], tuple[float, float]] | None = None
        for i in range(-20, 21):
            for j in range(-30, 21):
                tx, ty = i * 0.01, self.table.centre[1] + j * 0.01
                base = (pose.base[0] + tx - cx, pose.base[1] + ty - cy)
                moved = [ObjectPose(p.object, base, p.angles) for p in (pose, *also)]
                if not all(self._on_table(p) for p in moved):
                    continue
                # the start and the last pose in the head camera's clear view (else perception
                # waits: the torso hides the links nearest the robot) and in the arms' reach,
                # as many of the others in view as can be, then the best reach margin of the
                # start and the last (weighing the others' too moved Figure 17's object where
                # the band's margin was larger but the IK 5 mm short)
                seen = [self._in_view(p) for p in moved]
                margin = min(self.margin(p) for p in (moved[0], moved[-1]))
                key = (seen[0] and seen[-1], margin >= 0, sum(seen), margin)
                if (
                    best is None
                    or key[:3] > best[0][:3]
                    or (key[:3] == best[0][:3] and key[3] > best[0][3] + 1e-9)
                ):
                    best = (key, base)
        return best[1] if best is not None else pose.base

    def _in_view(self, pose: ObjectPose) -> bool:
        """True when every joint lies beyond the nearest table line the head camera sees, and
        within the width it sees there."""
        pad = max(link.width for link in pose.object.links)
        return all(
            y >= self.view_near + pad and abs(x - self.robot[0]) <= self.view_half_width - pad
            for x, y in pose.joints()
        )

    def _on_table(self, pose: ObjectPose) -> bool:
        t = self.table
        x0, x1 = t.centre[0] - t.width / 2, t.centre[0] + t.width / 2
        y0, y1 = t.centre[1] - t.depth / 2, t.centre[1] + t.depth / 2
        pad = max(link.width for link in pose.object.links)
        return all(
            x0 + pad <= x <= x1 - pad and y0 + pad <= y <= y1 - pad for x, y in pose.joints()
        )

    def check_pose(self, pose: ObjectPose, physics: ObjectPhysics, what: str) -> None:
        """Raise one line when a link lies off the table or out of both arms' reach."""
        t = self.table
        x0, x1 = t.centre[0] - t.width / 2, t.centre[0] + t.width / 2
        y0, y1 = t.centre[1] - t.depth / 2, t.centre[1] + t.depth / 2
        joints = pose.joints()
        for k, (link, centre) in enumerate(
            zip(pose.object.links, pose.link_centres(), strict=True), start=1
        ):
            for px, py in (joints[k - 1], joints[k]):
                out = max(x0 - px, px - x1, y0 - py, py - y1)
                if out > -link.width / 2:
                    raise InvalidValueError(
                        f"{what}: l{k} lies {max(out, 0.0) * 100 + link.width * 50:.1f} cm "
                        f"beyond the edge of the physics cell's {t.width:g} x {t.depth:g} m table"
                    )
            if not any(self.reaches(arm, centre) for arm in Arm):
                d = min(math.dist(self.shoulder(arm), centre) for arm in Arm)
                raise InvalidValueError(
                    f"{what}: l{k} lies out of both arms' reach: its middle is {d:.2f} m from "
                    f"the nearer shoulder (a grasp needs {self.near:.2f}-{self.reach:.2f} m)"
                )
        if physics.thickness > 0.05:
            raise InvalidValueError(
                f"{what}: physics.thickness {physics.thickness} m is more than the 5 cm the "
                "Rethink gripper's fingers can close on from above"
            )


#: The cell of the paper's set-up (Section 5.3).
CELL = Cell()
