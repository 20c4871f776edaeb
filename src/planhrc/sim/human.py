"""The human operator: scripted interventions and a seeded random operator who also helps."""

from __future__ import annotations

import random
from dataclasses import dataclass
from enum import StrEnum

from planhrc.errors import InvalidValueError
from planhrc.model.geometry import ContactKind
from planhrc.model.orientations import wrap180
from planhrc.model.pose import ObjectPose
from planhrc.sim.world import World, heading_fix, partial_rest

#: Step (metres) at which a slide is checked against obstacles and the table's edge: below the
#: contact tolerance, so a slide cannot pass through a contact between two checks.
_SLIDE_STEP = 0.0005


class Trigger(StrEnum):
    """When an intervention happens."""

    AT = "at"
    DURING_STEP = "during_step"
    AFTER_GOAL = "after_goal"
    ON_REQUEST = "on_request"


class Act(StrEnum):
    """What the human does to the object."""

    ROTATE = "rotate"
    COMPLETE_PARTIAL = "complete_partial"
    TURN = "turn"
    MOVE = "move"


@dataclass(frozen=True)
class Intervention:
    """One scripted human action and its trigger (``value``: time, motion ordinal or delay)."""

    # ``value`` is a time for ``at``, the robot motion's ordinal (1-based) for ``during_step``
    # (``fraction`` says how far into that motion), a delay in seconds for ``after_goal`` and
    # ``on_request``.

    trigger: Trigger
    value: float
    act: Act
    fraction: float = 0.5
    joint: int = 0
    degrees: float = 0.0
    upstream: bool = False
    dx: float = 0.0
    dy: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.fraction <= 1.0:
            raise InvalidValueError(f"fraction must be in [0, 1], got {self.fraction}")
        if self.value < 0:
            raise InvalidValueError(f"{self.trigger.value} must be >= 0, got {self.value}")

    def due(self, world: World) -> bool:
        """True when the trigger holds now."""
        now = world.now()
        if self.trigger is Trigger.AT:
            return now >= self.value - 1e-9
        if self.trigger is Trigger.DURING_STEP:
            a = world.activity
            return (
                a is not None
                and a.ordinal == int(self.value)
                and now >= a.start + self.fraction * a.duration - 1e-9
            )
        if self.trigger is Trigger.AFTER_GOAL:
            return world.goal_since is not None and now >= world.goal_since + self.value - 1e-9
        return world.help_since is not None and now >= world.help_since + self.value - 1e-9

    def apply(self, world: World) -> None:
        """Change the object."""
        if self.act is Act.ROTATE:
            world.rotate_joint(self.joint, self.degrees, upstream=self.upstream)
        elif self.act is Act.TURN:
            world.turn_object(self.degrees)
        elif self.act is Act.MOVE:
            world.move_object(self.dx, self.dy)
        else:
            world.complete_partial()

    def describe(self) -> str:
        """``during_step 2 (50%): rotate j3 by 90``."""
        when = {
            Trigger.AT: f"at t={self.value:g}s",
            Trigger.DURING_STEP: f"during robot step {int(self.value)} ({self.fraction:.0%})",
            Trigger.AFTER_GOAL: f"{self.value:g}s after the goal is reached",
            Trigger.ON_REQUEST: f"{self.value:g}s after the robot asks",
        }[self.trigger]
        what = {
            Act.ROTATE: f"rotate j{self.joint} by {self.degrees:+g} deg",
            Act.TURN: f"turn the object by {self.degrees:+g} deg",
            Act.MOVE: f"move the object by ({self.dx:+g}, {self.dy:+g}) m",
            Act.COMPLETE_PARTIAL: "complete the robot's partial rotation",
        }[self.act]
        return f"{when}: {what}"


class ScriptedHuman:
    """Carries out a script; each intervention happens once, on-request ones once per request."""

    def __init__(self, script: tuple[Intervention, ...]):
        self.script = script
        self._done: set[int] = set()
        self._answered: float | None = None

    def act(self, world: World) -> None:
        """Apply every intervention whose trigger holds."""
        due = [
            i
            for i, iv in enumerate(self.script)
            if i not in self._done
            and iv.due(world)
            and not (iv.trigger is Trigger.ON_REQUEST and world.help_since == self._answered)
        ]
        for i in due:
            self.script[i].apply(world)
            self._done.add(i)
            if self.script[i].trigger is Trigger.ON_REQUEST:
                self._answered = world.help_since

    def pending(self, world: World) -> bool:
        """True while a timed or after-goal intervention is still to come, or one that answers
        the robot's open request for help."""
        asked = world.help_since is not None
        return any(
            i not in self._done
            and (
                iv.trigger in (Trigger.AT, Trigger.AFTER_GOAL)
                or (asked and iv.trigger is Trigger.ON_REQUEST)
            )
            for i, iv in enumerate(self.script)
        )


@dataclass(frozen=True)
class OperatorSettings:
    """How a random operator behaves: how often and for how long they meddle, and help."""

    rate_per_s: float = 0.02
    budget: int = 3
    active_s: float = 120.0
    helps: bool = True
    help_delay_s: float = 2.0


class RandomOperator:
    """A seeded random operator: grid rotations, turns and slides; helps when asked."""

    def __init__(self, settings: OperatorSettings, rng: random.Random):
        self.settings = settings
        self.rng = rng
        self.left = settings.budget
        self._answered: float | None = None

    def act(self, world: World) -> None:
        """Help if asked and due; otherwise maybe meddle."""
        s = self.settings
        now = world.now()
        since = world.help_since
        if (
            s.helps
            and since is not None
            and since != self._answered
            and now >= since + s.help_delay_s
        ):
            self._answered = since
            self.help(world)
            return
        if self.left > 0 and now < s.active_s and self.rng.random() < s.rate_per_s * world.tick_s:
            self.left -= int(self.meddle(world))

    def help(self, world: World) -> None:
        """Untangle an object in contact; finish a partial rotation, square the links up, give l1
        the goal's heading — each only when it is free of contact (docs/spec.md §8)."""
        helper = "human (helping)"
        if untangle(world, helper):
            return
        if world.partial is not None:
            k, turn = partial_rest(world)
            upstream = world.partial.moving_link < world.partial.held_link
            if rotation_free(world, k, turn, upstream):
                world.complete_partial(helper)
            else:
                world.partial = None
        if world.partial is None:
            snap_free(world, helper)
        heading = heading_fix(world)
        if heading is not None and rotation_free(world, 1, heading):
            world.turn_object(heading, helper)

    def meddle(self, world: World) -> bool:
        """One random change that keeps every joint on the grid of O and is free of contact,
        also for the robot's motion in progress; False if the drawn one is not."""
        # While the robot works about jk it holds l(k−1) and lk: the human then turns only
        # joints beyond jk, and neither turns nor slides the object.
        obj = world.pose.object
        o = obj.orientations
        busy = world.activity.command.rotation.joint if world.activity is not None else None
        roll = self.rng.random()
        if busy is None and roll < 0.15:
            dx, dy = self.rng.uniform(-0.05, 0.05), self.rng.uniform(-0.05, 0.05)
            if not slide_free(world, dx, dy):
                return False
            world.move_object(dx, dy)
            return True
        first = 1 if (roll < 0.3 or obj.n == 1) else 2
        if busy is not None:
            first = busy + 1
        if first > obj.n:
            return False
        k = self.rng.randint(first, obj.n)
        current = world.pose.relative_angles()[k - 1]
        here, _ = o.nearest(current)
        choices = [p for p in obj.range(k).positions if p != here]
        target = float(o.angle(self.rng.choice(choices)))
        turn = wrap180(target - current)
        if not rotation_free(world, k, turn):
            return False
        world.rotate_joint(k, turn)
        return True

    def pending(self, world: World) -> bool:
        """True while the operator may still meddle."""
        return self.left > 0 and world.now() < self.settings.active_s


def rotation_free(world: World, joint: int, degrees: float, upstream: bool = False) -> bool:
    """True when turning one side of ``joint`` by ``degrees`` now touches nothing, and leaves the
    robot's rotation in progress free of contact too."""
    feas = world.feasibility
    if feas is None:
        return True
    pose = world.pose
    if feas.motion_contact(pose.angles, pose.base, joint, degrees, upstream) is not None:
        return False
    return robot_clear(world, pose.rotated(joint, degrees, upstream=upstream))


def slide_free(world: World, dx: float, dy: float) -> bool:
    """True when sliding the object by (dx, dy) meets no obstacle nor the table's edge."""
    feas = world.feasibility
    if feas is None or not feas.geometry.has_workspace:
        return True
    pose = world.pose
    steps = max(1, int(max(abs(dx), abs(dy)) / _SLIDE_STEP) + 1)
    for i in range(1, steps + 1):
        b = (pose.base[0] + dx * i / steps, pose.base[1] + dy * i / steps)
        if feas.state_contact(pose.angles, b) is not None:
            return False
    return True


def robot_clear(world: World, pose: ObjectPose) -> bool:
    """True when the robot's rotation in progress (if any) would stay free of contact from a pose."""
    feas, a = world.feasibility, world.activity
    if feas is None or a is None or world.turn_left is None or abs(world.turn_left) < 1e-9:
        return True
    cmd = a.command
    upstream = cmd.moving_link < cmd.held_link
    left = -world.turn_left if upstream else world.turn_left
    contact = feas.motion_contact(pose.angles, pose.base, cmd.rotation.joint, left, upstream)
    return contact is None


def snap_free(world: World, actor: str) -> None:
    """Put every joint off the grid of O on the nearest value that can be reached without contact."""
    obj = world.pose.object
    o = obj.orientations
    for k in range(1, obj.n + 1):
        r = world.pose.relative_angles()[k - 1]
        near = sorted(obj.range(k).positions, key=lambda i: abs(wrap180(float(o.angle(i)) - r)))[:2]
        for i in near:
            d = wrap180(float(o.angle(i)) - r)
            if abs(d) <= 1e-6:
                break
            if rotation_free(world, k, d):
                world.rotate_joint(k, d, actor)
                break


def untangle(world: World, actor: str) -> bool:
    """A human asked for help with an object in contact lifts links free, as hands can: the
    nearest configuration on the grid of O that changes one joint, else two, of those between
    the links in contact (the fold's joint, or l1..lk for an obstacle or the table's edge), and
    is free of contact. Lifting is not a planar motion, so only the result is checked. False
    when the object is not in contact, a gripper holds it, or no such configuration exists."""
    feas = world.feasibility
    if feas is None or world.activity is not None or world.held:
        return False
    pose = world.pose
    contact = feas.pose_contact(pose)
    if contact is None:
        return False
    obj = pose.object
    o = obj.orientations
    links = contact.links
    if contact.kind in (ContactKind.OBSTACLE, ContactKind.TABLE):
        joints = list(range(1, max(links) + 1))
    else:
        joints = list(range(min(links) + 1, max(links) + 1)) or [min(links)]
    rel = pose.relative_angles()

    def turns(k: int) -> list[float]:
        return sorted(
            (wrap180(float(o.angle(i)) - rel[k - 1]) for i in obj.range(k).positions),
            key=abs,
        )

    singles = [((k, d),) for k in joints for d in turns(k) if abs(d) > 1e-6]
    pairs = [
        ((a, da), (b, db))
        for ai, a in enumerate(joints)
        for b in joints[ai + 1 :]
        for da in turns(a)
        for db in turns(b)
        if abs(da) > 1e-6 and abs(db) > 1e-6
    ]
    for changes in sorted(singles, key=_effort) + sorted(pairs, key=_effort):
        lifted = pose
        for k, d in changes:
            lifted = lifted.rotated(k, d)
        if feas.pose_contact(lifted) is None:
            what = "lift the links free: " + ", ".join(f"j{k} by {d:+.1f} deg" for k, d in changes)
            world.set_pose(lifted, actor, what)
            return True
    return False


def _effort(changes: tuple[tuple[int, float], ...]) -> float:
    return sum(abs(d) for _, d in changes)
