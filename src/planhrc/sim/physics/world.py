"""The physics world: the kinematic world's contract (clock, ground truth, the human's acts) over
a MuJoCo cell. Time passes by stepping the physics; the true pose is read from MuJoCo's bodies,
off-grid errors kept; the human acts through the hands; contacts, lifts and an unsound
simulation are what the engine reports."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import mujoco

from planhrc.errors import InvalidValueError
from planhrc.model.configuration import Goal
from planhrc.model.geometry import Feasibility
from planhrc.model.orientations import wrap180
from planhrc.model.pose import ObjectPose
from planhrc.perception.audit import PerceptionAudit
from planhrc.sim.physics.arms import CONTROL_DT, Arms
from planhrc.sim.physics.engine import Engine
from planhrc.sim.physics.hand import (
    HandAction,
    Hands,
    PathFn,
    Take,
    hold_path,
    slide_path,
    turn_path,
    turn_seconds,
)
from planhrc.sim.world import EventKind, World, WorldEvent, partial_rest

#: How far a link may be from a value of O for the truth to count it there (degrees): the
#: physics never lands exactly on the grid, the summary keeps each joint's error.
TRUTH_TOLERANCE = 5.0

Observer = Callable[["PhysicsWorld"], None]
"""Called after every control period (a video recorder, a ROS publisher)."""


class PhysicsWorld(World):
    """A cell in MuJoCo behind the kinematic world's interface."""

    truth_tolerance = TRUTH_TOLERANCE

    def __init__(
        self,
        engine: Engine,
        arms: Arms,
        goal: Goal,
        tick_s: float = 0.1,
        start: float = 0.0,
        feasibility: Feasibility | None = None,
    ) -> None:
        if tick_s < CONTROL_DT:
            raise InvalidValueError(
                f"the physics world ticks no faster than its control period ({CONTROL_DT} s), "
                f"got tick_s {tick_s}"
            )
        self.engine = engine
        self._t0 = start - engine.time
        self._cached: tuple[float, ObjectPose] | None = None
        self.arms = arms
        self.hands = Hands.of(engine)
        self.hands.robot_moves = self._robot_moves
        self.observers: list[Observer] = []
        self.renderer: Any = None  # the cameras' renderer, once a camera is made (closed last)
        #: the head camera's frames held against MuJoCo's truth, when perception reads them
        self.camera_audit: PerceptionAudit | None = None
        super().__init__(engine.object_pose(), goal, tick_s, start, feasibility)
        self._next_tick = start + tick_s

    @property
    def pose(self) -> ObjectPose:
        """The true pose now, from MuJoCo's bodies."""
        t = self.engine.time
        if self._cached is None or self._cached[0] != t:
            self._cached = (t, self.engine.object_pose())
        return self._cached[1]

    def now(self) -> float:
        """Simulated seconds since the episode began."""
        return self._t0 + self.engine.time

    def wait(self, seconds: float) -> None:
        """Step the physics for ``seconds``, control period by control period: the hands move,
        the humans act at every tick, observers see every period. Time stands still once the
        simulation is unsound (``failure`` says why)."""
        end = self.now() + max(0.0, seconds)
        step = self.engine.model.opt.timestep
        while self.failure is None and self.now() < end - 1e-9:
            dt = min(CONTROL_DT, end - self.now())
            self.hands.control(dt)
            self.engine.step(max(1, round(dt / step)))
            self.engine.note_lift()
            self.failure = self.engine.unsound()
            for observe in self.observers:
                observe(self)
            if self.now() >= self._next_tick - 1e-9:
                self._next_tick += self.tick_s
                for h in self.humans:
                    h.act(self)
                self._note_goal()
                self._note_contact("physics")

    def close(self) -> None:
        """Free the cameras' GL context, if a camera was made (a soak's episodes one after
        another in one process: each frees its own, in its own context)."""
        if self.renderer is not None:
            self.renderer.close()

    def quiet(self) -> bool:
        """True when no human has anything to come and the hands are idle."""
        return super().quiet() and not self.hands.busy

    def report(self) -> dict[str, Any]:
        """What the physics measured: contacts by kind (each counted when it starts), the
        highest any link rose above the table, and each joint's distance from the grid of O
        now (degrees, from MuJoCo's bodies)."""
        errors = joint_errors(self.pose)
        return {
            "engine": f"MuJoCo {mujoco.__version__}",
            "contacts": self.engine.census.as_dict(),
            "joint_error_deg": [round(e, 3) for e in errors],
            "max_joint_error_deg": round(max(errors), 3),
            "failure": self.failure,
            **({"camera": self.camera_audit.as_dict()} if self.camera_audit else {}),
        }

    def set_pose(self, pose: ObjectPose, actor: str, what: str) -> None:
        """The human lifts the object and sets it down at a pose."""
        self.engine.set_object_pose(pose)
        self._cached = None
        self.events.append(WorldEvent(self.now(), actor, what, self.pose))
        self._note_goal()
        self._note_contact(actor)

    def move_robot_link(self, pose: ObjectPose, degrees: float = 0.0) -> None:
        """Not in physics: the robot's grippers move the links."""
        raise NotImplementedError("in the physics world the robot moves links with its grippers")

    # what a human can do: the hands do it, physics decides the outcome
    def rotate_joint(
        self, joint: int, degrees: float, actor: str = "human", upstream: bool = False
    ) -> None:
        """Turn the links after jk (before it, upstream) by hand, holding the other side."""
        obj = self.pose.object
        obj.check_joint(joint)
        if joint == 1 and not obj.anchored:
            self.turn_object(degrees, actor)
            return
        side = " upstream" if upstream else ""
        self._turn(actor, f"rotate j{joint}{side} by {degrees:+.1f} deg", joint, degrees, upstream)

    def _turn(self, actor: str, what: str, joint: int, degrees: float, upstream: bool) -> None:
        """One hand turns the link beyond jk (before it, upstream) about jk, the other holds the
        link across the joint unless the robot is moving that one."""
        turner = joint - 1 if upstream else joint
        holder = joint if upstream else joint - 1
        takes = [Take(turner, lambda p: turn_path(p, turner, joint, degrees), joint)]
        if holder >= 1 and not self._robot_moves(holder):
            takes.append(Take(holder, lambda p: hold_path(p, holder)))
        n = self.pose.object.n
        moved = set(range(1, joint)) if upstream else set(range(joint, n + 1))
        self._act(actor, what, tuple(takes), turn_seconds(degrees), moved)

    def turn_object(self, degrees: float, actor: str = "human") -> None:
        """Turn the whole object about j1, holding its two end links."""
        n = self.pose.object.n
        what = f"turn the object by {degrees:+.1f} deg"
        ends = sorted({1, n})
        takes = tuple(Take(k, _turning(k, 1, degrees), 1) for k in ends)
        self._act(actor, what, takes, turn_seconds(degrees), set(range(1, n + 1)))

    def move_object(self, dx: float, dy: float, actor: str = "human") -> None:
        """Slide the object on the table by its two end links."""
        n = self.pose.object.n
        what = f"move the object by ({dx:+.3f}, {dy:+.3f}) m"
        ends = sorted({1, n})
        takes = tuple(Take(k, _sliding(k, dx, dy)) for k in ends)
        secs = max(0.6, math.hypot(dx, dy) / 0.1)
        self._act(actor, what, takes, secs, set(range(1, n + 1)))

    def complete_partial(self, actor: str = "human") -> bool:
        """Finish the robot's last short rotation by hand (Figure 17); False if there is none."""
        cmd = self.partial
        if cmd is None:
            return False
        k, turn = partial_rest(self)
        upstream = cmd.moving_link < cmd.held_link
        self.partial = None
        rest = -turn if upstream else turn
        self._turn(
            actor, f"complete the robot's rotation of j{k} ({rest:+.1f} deg)", k, turn, upstream
        )
        return True

    def _robot_moves(self, link: int) -> bool:
        """True when the robot's motion in progress turns ``link``."""
        a = self.activity
        if a is None:
            return False
        c = a.command
        k = c.rotation.joint
        return link >= k if c.moving_link >= k else link < k

    def _act(
        self, actor: str, what: str, takes: tuple[Take, ...], seconds: float, moved: set[int]
    ) -> None:
        """Queue a hand action; a link a gripper holds among those it moves is a conflict the
        world notes (physics, not the world, decides who wins)."""
        held = sorted(set(self.held) & moved)
        if held:
            who = ", ".join(f"l{k} is held by the {self.held[k]} gripper" for k in held)
            self.events.append(
                WorldEvent(
                    self.now(),
                    actor,
                    f"{actor} starts to {what}, but {who}",
                    self.pose,
                    EventKind.CONFLICT,
                )
            )
        start = self.pose

        def done(text: str) -> None:
            self._cached = None
            got = _moved_by(start, self.pose)
            self.events.append(WorldEvent(self.now(), actor, f"{text} ({got})", self.pose))
            self._note_goal()
            self._note_contact(actor)

        self.hands.start(HandAction(actor, what, takes, seconds, done))


def _turning(k: int, joint: int, degrees: float) -> Callable[[ObjectPose], PathFn]:
    return lambda p: turn_path(p, k, joint, degrees)


def _sliding(k: int, dx: float, dy: float) -> Callable[[ObjectPose], PathFn]:
    return lambda p: slide_path(p, k, dx, dy)


def joint_errors(pose: ObjectPose) -> list[float]:
    """Each relative angle's distance from the nearest value of O (degrees)."""
    grid = [float(o) for o in pose.object.orientations.angles]
    return [min(abs(wrap180(a - o)) for o in grid) for a in pose.relative_angles()]


def _moved_by(before: ObjectPose, after: ObjectPose) -> str:
    """What a hand action did, in joint angles: ``j3 -44.2 deg``."""
    rb, ra = before.relative_angles(), after.relative_angles()
    changes = [
        f"j{k} {wrap180(a - b):+.1f} deg"
        for k, (b, a) in enumerate(zip(rb, ra, strict=True), start=1)
        if abs(wrap180(a - b)) >= 0.5
    ]
    return ", ".join(changes) if changes else "nothing moved"
