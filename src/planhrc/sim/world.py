"""The simulated table: the object's true continuous pose, the clock, the human, ground truth."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, Protocol

from planhrc.errors import InvalidValueError
from planhrc.execution.robot import MotionCommand
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.geometry import Contact, Feasibility
from planhrc.model.orientations import wrap180
from planhrc.model.perception import quantize
from planhrc.model.pose import ObjectPose


class EventKind(StrEnum):
    """A change of the object, a refused human action, a contact (docs/spec.md §8.7)."""

    CHANGE = "change"
    CONFLICT = "conflict"
    CONTACT = "contact"


@dataclass(frozen=True)
class WorldEvent:
    """Ground truth the monitor never sees: who changed the object, how, and when."""

    time: float
    actor: str
    what: str
    pose: ObjectPose
    kind: EventKind = EventKind.CHANGE
    contact: Contact | None = None


def world_json(e: WorldEvent) -> dict[str, Any]:
    """A ground-truth world event (not seen by the monitor) as a JSON object."""
    return {
        "event": "world",
        "t": round(e.time, 6),
        "actor": e.actor,
        "kind": e.kind.value,
        "what": e.what,
        "angles": [round(a, 3) for a in e.pose.angles],
        "base": [round(v, 4) for v in e.pose.base],
        **({"contact": e.contact.as_dict()} if e.contact is not None else {}),
    }


@dataclass(frozen=True)
class Activity:
    """The robot motion in progress: its ordinal in the episode, command, start and duration."""

    ordinal: int
    command: MotionCommand
    start: float
    duration: float


class Human(Protocol):
    """A simulated operator: looks at the world at each tick and may change the object."""

    def act(self, world: World) -> None:
        """Do whatever is due at ``world.now()``."""
        ...

    def pending(self, world: World) -> bool:
        """True while something is still to come that should keep the episode open."""
        ...


class World:
    """The simulation's single mutable thing; its clock is the monitor's injected clock."""

    def __init__(
        self,
        pose: ObjectPose,
        goal: Goal,
        tick_s: float = 0.1,
        start: float = 0.0,
        feasibility: Feasibility | None = None,
    ):
        if not tick_s > 0:
            raise InvalidValueError(f"tick must be positive, got {tick_s}")
        self.tick_s = tick_s
        self.goal = goal
        self.feasibility = feasibility
        self.held: dict[int, str] = {}  # link -> the gripper holding it, during a robot motion
        self.disturbed: str | None = None  # a refused human action on a held link
        self.turn_left: float | None = None  # degrees the robot's rotation still has to go
        self._in_contact = False
        self.humans: list[Human] = []
        self.events: list[WorldEvent] = []
        self.activity: Activity | None = None
        self.partial: MotionCommand | None = None
        self.motions = 0
        self.help_reason: str | None = None
        self.failure: str | None = None  # why the simulation cannot go on (physics: unsound)
        self.help_since: float | None = None
        self.goal_since: float | None = None
        self._pose = pose
        self._now = start
        self._note_goal()
        self._note_contact("initial")

    @property
    def pose(self) -> ObjectPose:
        """The true pose now."""
        return self._pose

    def now(self) -> float:
        """Simulated seconds since the episode began."""
        return self._now

    def wait(self, seconds: float) -> None:
        """Let simulated time pass in ticks; the humans act at every tick."""
        end = self._now + max(0.0, seconds)
        while self._now < end - 1e-9:
            self._now = min(end, self._now + self.tick_s)
            for h in self.humans:
                h.act(self)

    #: How far from a value of O a link may lie and still be on it, in ground truth (degrees).
    truth_tolerance = 0.5

    def true_configuration(self) -> Configuration | None:
        """The configuration the pose is at, or None when some link is off the grid of O."""
        pose = self.pose
        p = quantize(pose.object, self.now(), pose.angles, tolerance_deg=self.truth_tolerance)
        return p.configuration

    def set_pose(self, pose: ObjectPose, actor: str, what: str) -> None:
        """Change the object (robot or human), keeping ground truth."""
        self._pose = pose
        self.events.append(WorldEvent(self._now, actor, what, pose))
        self._note_goal()
        self._note_contact(actor)

    def set_goal(self, goal: Goal) -> None:
        """The goal changed (the operator's): ground truth follows it."""
        self.goal = goal
        self._note_goal()

    def move_robot_link(self, pose: ObjectPose, degrees: float = 0.0) -> None:
        """A robot increment of ``degrees`` (not logged as an event; the motion outcome is)."""
        self._pose = pose
        if self.turn_left is not None:
            self.turn_left -= degrees
        self._note_goal()
        self._note_contact("robot")

    @property
    def contacts(self) -> list[WorldEvent]:
        """Every contact so far: states entering contact and robot motions stopped by one."""
        return [e for e in self.events if e.kind is EventKind.CONTACT]

    def record_contact(self, actor: str, contact: Contact) -> None:
        """A contact the world saw (a robot motion stopped at it, or a state in contact)."""
        what = f"contact: {contact.describe()}"
        self.events.append(
            WorldEvent(self.now(), actor, what, self.pose, EventKind.CONTACT, contact)
        )

    def _note_contact(self, actor: str) -> None:
        """Record the true pose entering contact (once per contact, until it is free again)."""
        if self.feasibility is None:
            return
        c = self.feasibility.pose_contact(self.pose)
        if c is not None and not self._in_contact:
            self.record_contact(actor, c)
        self._in_contact = c is not None

    def _conflict(self, actor: str, what: str, links: set[int]) -> bool:
        """Refuse a human change that would move a held link (docs/spec.md §8.7); True if so."""
        held = sorted(set(self.held) & links)
        if not held:
            return False
        who = ", ".join(f"l{k} is held by the {self.held[k]} gripper" for k in held)
        reason = f"{actor} tried to {what}, but {who}: refused"
        self.events.append(WorldEvent(self.now(), actor, reason, self.pose, EventKind.CONFLICT))
        self.disturbed = reason
        return True

    def _note_goal(self) -> None:
        c = self.true_configuration()
        holds = c is not None and self.goal.satisfied_by(c)
        if holds and self.goal_since is None:
            self.goal_since = self.now()
        elif not holds:
            self.goal_since = None

    # The robot's side of the world.
    def begin_motion(self, command: MotionCommand, duration: float) -> int:
        """The robot starts a motion; returns its ordinal (1-based)."""
        self.motions += 1
        self.partial = None
        self.disturbed = None
        self.turn_left = command.relative_delta
        self.activity = Activity(self.motions, command, self.now(), duration)
        return self.motions

    def grip(self, link: int, gripper: str) -> None:
        """A gripper has closed on a link (l0, the fixture, is not gripped)."""
        if link >= 1:
            self.held[link] = gripper

    def release(self) -> None:
        """The grippers open."""
        self.held = {}

    def end_motion(self, completed: bool, resumable: bool = True) -> None:
        """The robot's motion is over and the grippers open; a short one that can still be
        finished is remembered for the human to complete."""
        if self.activity is not None and not completed and resumable:
            self.partial = self.activity.command
        self.activity = None
        self.held = {}
        self.turn_left = None

    # The monitor's channel to the human (Section 4.2: ask for help).
    def request(self, reason: str, time: float) -> None:
        """The monitor asks the human to intervene."""
        if self.help_reason is None:
            self.help_since = time
        self.help_reason = reason

    def withdraw(self, time: float) -> None:
        """The monitor no longer needs help."""
        self.help_reason = None
        self.help_since = None

    # What a human can do.
    def rotate_joint(
        self, joint: int, degrees: float, actor: str = "human", upstream: bool = False
    ) -> None:
        """Turn the links after jk (or before it, upstream) by an angle."""
        side = " upstream" if upstream else ""
        what = f"rotate j{joint}{side} by {degrees:+.1f} deg"
        n = self._pose.object.n
        moved = set(range(1, joint)) if upstream else set(range(joint, n + 1))
        if self._conflict(actor, what, moved):
            return
        self.set_pose(self._pose.rotated(joint, degrees, upstream=upstream), actor, what)

    def turn_object(self, degrees: float, actor: str = "human") -> None:
        """Turn the whole object about j1."""
        what = f"turn the object by {degrees:+.1f} deg"
        if self._conflict(actor, what, set(range(1, self._pose.object.n + 1))):
            return
        self.set_pose(self._pose.rotated(1, degrees), actor, what)

    def move_object(self, dx: float, dy: float, actor: str = "human") -> None:
        """Slide the object on the table."""
        what = f"move the object by ({dx:+.3f}, {dy:+.3f}) m"
        if self._conflict(actor, what, set(range(1, self._pose.object.n + 1))):
            return
        b = self._pose.base
        pose = ObjectPose(self._pose.object, (b[0] + dx, b[1] + dy), self._pose.angles)
        self.set_pose(pose, actor, what)

    def complete_partial(self, actor: str = "human") -> bool:
        """Finish the robot's last short rotation (Figure 17); False if there is none."""
        cmd = self.partial
        if cmd is None:
            return False
        k, turn = partial_rest(self)
        upstream = cmd.moving_link < cmd.held_link
        pose = self._pose.rotated(k, turn, upstream=upstream)
        self.partial = None
        rest = -turn if upstream else turn
        self.set_pose(pose, actor, f"complete the robot's rotation of j{k} ({rest:+.1f} deg)")
        return True

    def quiet(self) -> bool:
        """True when no human has anything still to come."""
        return not any(h.pending(self) for h in self.humans)

    def close(self) -> None:
        """Free what the world holds outside Python (nothing, here; a physics world's cameras)."""

    def report(self) -> dict[str, Any] | None:
        """What a physics world measured (contacts, lifts, joint errors); None here."""
        return None


def partial_rest(world: World) -> tuple[int, float]:
    """The joint of the robot's short rotation and how far its moving side has still to turn."""
    cmd = world.partial
    assert cmd is not None
    k = cmd.rotation.joint
    rest = wrap180(cmd.target_relative - world.pose.relative_angles()[k - 1])
    return k, (-rest if cmd.moving_link < cmd.held_link else rest)


def heading_fix(world: World) -> float | None:
    """The turn giving l1 the goal's heading when the goal fixes j1 (θr_1 = θa_1) and l1 is off it."""
    t = world.goal.targets[0]
    if t is None:
        return None
    d = wrap180(float(world.goal.object.orientations.angle(t)) - world.pose.angles[0])
    return None if math.isclose(d, 0.0, abs_tol=1e-6) else d
