"""The human's two hands in the physics world: each a body whose servos are force-limited, which
welds itself to the link it takes and carries it along a path (a turn about a joint, a slide).

One hand turns the link beyond the joint while the other holds the link before it still (unless
the robot is moving that one); turning or sliding the whole object takes its two end links. The
hands push with at most ``scene.HAND_FORCE`` and ``scene.HAND_TORQUE``: a link a gripper holds
does not follow them, and the gripper feels the pull (the robot reports the disturbance).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from planhrc.model.orientations import wrap180
from planhrc.model.pose import ObjectPose
from planhrc.sim.physics.engine import Engine
from planhrc.sim.physics.scene import HAND_LAG, hand_park

Vector = npt.NDArray[np.float64]

#: How fast the hands move (m/s) and turn a link (degrees per second).
REACH_SPEED, TURN_SPEED = 0.5, 30.0
#: After a turn the hands hold on for at least, and at most, these times (s), adding this share
#: of what their links lack per control period until within the tolerance (degrees): with
#: friction in the joints the servos alone stopped 3-5 deg short.
SETTLE_S, SETTLE_GAIN, SETTLE_TOL, SETTLE_MAX = (0.3, 1.5), 0.2, 0.3, 15.0
#: Height of a hand's grip above the top of the link it takes (m), and of its travel.
GRIP_HEIGHT, TRAVEL_HEIGHT = 0.004, 0.12


PathFn = Callable[[float], tuple[float, float, float]]
"""Where a link's frame goes as an action progresses (s in [0, 1]): table x, y, heading (deg)."""


@dataclass(frozen=True)
class Take:
    """One hand's part in an action: the link it takes, and its path made from the object's
    pose when the hands have taken hold (the robot may have moved it while they reached)."""

    link: int
    path: Callable[[ObjectPose], PathFn]
    pivot: int | None = None  # the joint the link turns about (None: it is held or slid)


@dataclass
class HandAction:
    """A human action carried out by the hands, phase by phase."""

    actor: str
    what: str
    takes: tuple[Take, ...]
    seconds: float  # of the action itself, between taking and letting go
    on_done: Callable[[str], None]
    phase: str = "reach"
    t: float = 0.0
    starts: list[Vector] = field(default_factory=list)
    paths: list[PathFn] = field(default_factory=list)
    extra: list[float] = field(default_factory=list)  # settling: the turn added (degrees)
    rel0: list[float] = field(default_factory=list)  # each link's angle to the one across its
    # joint when taken (degrees)
    last: list[Vector | None] = field(default_factory=list)  # each hand's target a period ago
    anchors: list[tuple[float, float, float]] = field(default_factory=list)  # that link's
    # heading and the joint's x, y, where last followed


class Hands:
    """Drives the two hand bodies through queued actions; ``control`` runs every period."""

    def __init__(self, engine: Engine, park: list[tuple[float, float, float]]) -> None:
        self.engine = engine
        self.park = [np.array(p, dtype=np.float64) for p in park]
        self.queue: list[HandAction] = []
        self.active: HandAction | None = None
        self._rel: list[Vector] = [np.zeros(3), np.zeros(3)]  # link frame -> hand (x, y, yaw)
        #: Whether the robot's motion in progress turns a link (the world tells)
        self.robot_moves: Callable[[int], bool] = lambda link: False

    @classmethod
    def of(cls, engine: Engine) -> Hands:
        """The hands of an engine's cell, waiting at their parking places."""
        return cls(engine, [hand_park(engine.cell, i) for i in range(2)])

    @property
    def busy(self) -> bool:
        """True while an action is under way or waiting."""
        return self.active is not None or bool(self.queue)

    def taken(self) -> set[int]:
        """The links the hands hold now."""
        a = self.active
        return (
            {t.link for t in a.takes} if a is not None and a.phase in ("act", "settle") else set()
        )

    def start(self, action: HandAction) -> None:
        """Queue an action (the hands do one at a time)."""
        self.queue.append(action)

    def control(self, dt: float) -> None:
        """Advance the active action by one control period."""
        if self.active is None:
            if not self.queue:
                return
            self.active = self.queue.pop(0)
            self.active.starts = [self._pose(i) for i in range(len(self.active.takes))]
        a = self.active
        a.t += dt
        if a.phase == "reach":
            self._reach(a)
        elif a.phase == "act":
            s = min(1.0, a.t / max(a.seconds, dt))
            for i, take in enumerate(a.takes):
                yaw = float(self._pose(i)[3])
                want = self._grip_pose(take.link, self._target(a, i, s), yaw)
                # a position servo's damping pulls against any motion: a target the robot
                # carries is led by its speed times the servo's lag (its damping over its
                # stiffness); without this the hand following j3 as Baxter carried it dragged
                # on l2 with kv v (5.6 N at 0.14 m/s), and the gripper felt someone else's pull
                other = self._other(take)
                prev = a.last[i]
                lead = want
                if prev is not None and other != 0 and self.robot_moves(other):
                    lead = want + (want - prev) / dt * HAND_LAG
                a.last[i] = want
                self._command(i, lead)
            if s >= 1.0:
                a.phase, a.t = "settle", 0.0
        elif a.phase == "settle":
            worst = self._settle(a)
            if (a.t >= SETTLE_S[0] and worst <= SETTLE_TOL) or a.t >= SETTLE_S[1]:
                for i, take in enumerate(a.takes):
                    self.engine.weld_off(self.engine.welds[i][take.link - 1])
                a.phase, a.t = "leave", 0.0
                a.starts = [self._pose(i) for i in range(len(a.takes))]
        elif a.phase == "leave":
            done = self._leave(a)
            if done:
                self.active = None
                a.on_done(a.what)

    # the phases
    def _settle(self, a: HandAction) -> float:
        """A person looks and corrects: a turned link is turned on about its joint (where the
        joint is now) by what it still lacks, plus what has been added so far (integral action:
        the servos stop short by the joints' friction over their stiffness, 3-5 deg). The
        largest lack (degrees)."""
        joints = self.engine.object_pose().joints()
        worst = 0.0
        for i, take in enumerate(a.takes):
            want = self._target(a, i, 1.0)
            yaw = float(self._pose(i)[3])
            if take.pivot is None:
                self._command(i, self._grip_pose(take.link, want, yaw))
                continue
            x, y, heading = self._link_frame(take.link)
            lack = wrap180(want[2] - heading)
            worst = max(worst, abs(lack))
            # bounded (anti-windup): while the link across the joint still moves, the lack is
            # partly the reference running ahead; the reaction turns a free chain as a whole
            # (measured: 5-7 deg when the robot let go of it mid-settle)
            a.extra[i] = max(-SETTLE_MAX, min(SETTLE_MAX, a.extra[i] + lack * SETTLE_GAIN))
            t = math.radians(lack + a.extra[i])
            px, py = joints[take.pivot - 1]
            dx, dy = x - px, y - py
            c, sn = math.cos(t), math.sin(t)
            frame = (px + dx * c - dy * sn, py + dx * sn + dy * c, heading + math.degrees(t))
            self._command(i, self._grip_pose(take.link, frame, yaw))
        return worst

    def _other(self, take: Take) -> int:
        """The link across the turned link's joint (0: none, a turn of the whole object). Link k
        touches only joints k and k + 1: in a turn of the whole object about j1 the last link
        is carried about a joint it does not touch, and has no link across it to follow (that
        one once sent l_n's hand to where l1 lies, and the two hands threw the object)."""
        if take.pivot is None or take.link not in (take.pivot, take.pivot - 1):
            return 0
        other = take.pivot - 1 if take.link == take.pivot else take.pivot
        return other if 1 <= other <= self.engine.object.n and other != take.link else 0

    def _target(self, a: HandAction, i: int, s: float) -> tuple[float, float, float]:
        """Where take i's link should be at progress s: its angle to the link across its joint
        goes from what it was when taken by the path's own turn, about the joint. While the
        robot turns that link (Figure 16: the human turns l3 while Baxter turns l2) the hand
        follows it and its joint as they are now; otherwise it keeps them where they were last
        followed (at first, where they were when taken: the path in the table frame)."""
        take = a.takes[i]
        other = self._other(take)
        path = a.paths[i]
        if other == 0 or take.pivot is None:
            return path(s)
        k, j = take.link, take.pivot
        if self.robot_moves(other):
            pose = self.engine.object_pose()
            jx, jy = pose.joints()[j - 1]
            a.anchors[i] = (pose.angles[other - 1], jx, jy)
        across, jx, jy = a.anchors[i]
        heading = across + a.rel0[i] + (path(s)[2] - path(0.0)[2])
        if k == j:  # downstream: lk starts at the joint
            return (jx, jy, heading)
        length = self.engine.object.links[k - 1].length  # upstream: lk ends at the joint
        t = math.radians(heading)
        return (jx - length * math.cos(t), jy - length * math.sin(t), heading)

    def _grip_pose(self, k: int, frame: tuple[float, float, float], ref: float) -> Vector:
        """Where a hand holds lk when lk's frame is at ``frame``: over its middle, its yaw the
        one nearest ``ref`` (radians, the hand's yaw now): headings come in [0, 360) from the
        pose and in (-180, 180] from MuJoCo, and the yaw servo would otherwise be sent a whole
        turn away (it then wrenched the links with all its torque)."""
        x, y, heading = frame
        length = self.engine.object.links[k - 1].length
        t = ref + math.radians(wrap180(heading - math.degrees(ref)))
        z = self.engine.rest_z + self.engine.physics.thickness / 2 + GRIP_HEIGHT
        return np.array([x + math.cos(t) * length / 2, y + math.sin(t) * length / 2, z, t])

    def _link_frame(self, k: int) -> tuple[float, float, float]:
        p, r = self.engine.link_frame(k)
        return float(p[0]), float(p[1]), math.degrees(math.atan2(float(r[1, 0]), float(r[0, 0])))

    def _reach(self, a: HandAction) -> None:
        travel = self.engine.rest_z + TRAVEL_HEIGHT
        arrived = True
        for i, take in enumerate(a.takes):
            start = a.starts[i]
            goal = self._grip_pose(take.link, self._link_frame(take.link), float(start[3]))
            dist = float(np.linalg.norm(goal[:2] - start[:2]))
            above = max(0.3, dist / REACH_SPEED)
            if a.t < above:
                s = _smooth(a.t / above)
                p = start + (goal - start) * s
                p[3] = start[3] + (goal[3] - start[3]) * s  # goal's yaw is the nearest already
                p[2] = max(travel, start[2]) if s < 1 else travel
                self._command(i, p)
                arrived = False
            elif a.t < above + 0.3:
                p = goal.copy()
                p[2] = travel + (goal[2] - travel) * _smooth((a.t - above) / 0.3)
                self._command(i, p)
                arrived = False
            else:
                self._command(i, goal)
        if arrived:
            e = self.engine
            pose = e.object_pose()
            a.paths = [take.path(pose) for take in a.takes]
            a.rel0, a.anchors, a.extra = [], [], [0.0] * len(a.takes)
            a.last = [None] * len(a.takes)
            for t in a.takes:
                o = self._other(t)
                a.rel0.append(pose.angles[t.link - 1] - pose.angles[o - 1] if o else 0.0)
                jx, jy = pose.joints()[t.pivot - 1] if t.pivot is not None else (0.0, 0.0)
                a.anchors.append((pose.angles[o - 1] if o else 0.0, jx, jy))
            for i, take in enumerate(a.takes):
                e.weld_on(e.welds[i][take.link - 1], e.hand_body[i], take.link)
            a.phase, a.t = "act", 0.0

    def _leave(self, a: HandAction) -> bool:
        done = True
        for i in range(len(a.takes)):
            start = a.starts[i]
            up = start.copy()
            up[2] = self.engine.rest_z + TRAVEL_HEIGHT
            park = np.array([*self.park[i], 0.0])
            if a.t < 0.3:
                self._command(i, start + (up - start) * _smooth(a.t / 0.3))
                done = False
            elif a.t < 1.1:
                self._command(i, up + (park - up) * _smooth((a.t - 0.3) / 0.8))
                done = False
            else:
                self._command(i, park)
        return done

    def _pose(self, i: int) -> Vector:
        """Where hand i is commanded to be now (x, y, z, yaw)."""
        e = self.engine
        pose: Vector = e.data.ctrl[e.hand_act[i]] + np.array([*self.park[i], 0.0])
        return pose

    def _command(self, i: int, p: Vector) -> None:
        e = self.engine
        e.data.ctrl[e.hand_act[i]] = p - np.array([*self.park[i], 0.0])


def _smooth(s: float) -> float:
    s = min(1.0, max(0.0, s))
    return s * s * (3.0 - 2.0 * s)


def turn_path(pose: ObjectPose, k: int, joint: int, degrees: float) -> PathFn:
    """lk's frame carried about jk's position (as it is now) by ``degrees`` times s."""
    pivot = pose.joints()[joint - 1]
    start = pose.joints()[k - 1]
    heading = pose.angles[k - 1]

    def path(s: float) -> tuple[float, float, float]:
        t = math.radians(degrees * s)
        dx, dy = start[0] - pivot[0], start[1] - pivot[1]
        c, sn = math.cos(t), math.sin(t)
        return (pivot[0] + dx * c - dy * sn, pivot[1] + dx * sn + dy * c, heading + degrees * s)

    return path


def slide_path(pose: ObjectPose, k: int, dx: float, dy: float) -> PathFn:
    """lk's frame slid by (dx, dy) times s."""
    x, y = pose.joints()[k - 1]
    heading = pose.angles[k - 1]
    return lambda s: (x + dx * s, y + dy * s, heading)


def hold_path(pose: ObjectPose, k: int) -> PathFn:
    """lk kept where it is."""
    x, y = pose.joints()[k - 1]
    heading = pose.angles[k - 1]
    return lambda s: (x, y, heading)


def turn_seconds(degrees: float) -> float:
    """How long a human takes to turn a link by an angle."""
    return max(0.6, abs(degrees) / TURN_SPEED)
