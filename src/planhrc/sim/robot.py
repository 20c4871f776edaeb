"""A simulated dual-arm robot: arm choice, behaviour durations, seeded faults (Section 5.3)."""

from __future__ import annotations

import dataclasses
import math
import random
from dataclasses import dataclass, field
from enum import StrEnum

from planhrc.errors import InvalidValueError
from planhrc.execution.robot import (
    Arm,
    Behaviour,
    BehaviourRecord,
    MotionCommand,
    MotionOutcome,
    MotionStatus,
)
from planhrc.model.geometry import Contact
from planhrc.model.orientations import wrap180
from planhrc.sim.world import World

#: Statuses after which some of the rotation may have been carried out.
_SOME_DONE = (MotionStatus.PARTIAL, MotionStatus.OBSTRUCTED, MotionStatus.DISTURBED)
#: How far short of a contact the servo stops (degrees): the contact is felt, not pushed into.
_SHORT_DEG = 0.05


@dataclass(frozen=True)
class Durations:
    """Seconds per behaviour; a rotation takes ``rotate_per_90_s`` for every 90 degrees."""

    grasp_hold_s: float = 2.0
    grasp_move_s: float = 2.0
    rotate_per_90_s: float = 2.0
    release_s: float = 0.5

    def __post_init__(self) -> None:
        for name in ("grasp_hold_s", "grasp_move_s", "rotate_per_90_s", "release_s"):
            if getattr(self, name) < 0:
                raise InvalidValueError(f"robot duration {name} must be >= 0")

    def rotation(self, degrees: float) -> float:
        """How long turning by an angle takes."""
        return max(0.2, self.rotate_per_90_s * abs(degrees) / 90.0)


class FaultKind(StrEnum):
    """What can go wrong with a motion."""

    GRASP_FAILS = "grasp_fails"
    STOPS_PARTWAY = "stops_partway"
    OBSTRUCTED = "obstructed"


@dataclass(frozen=True)
class Fault:
    """A fault on the robot's ``motion``-th motion (1-based); ``fraction`` says where it strikes."""

    kind: FaultKind
    motion: int
    fraction: float = 0.5

    def __post_init__(self) -> None:
        if self.motion < 1:
            raise InvalidValueError(f"fault motion must be >= 1, got {self.motion}")
        if not 0.0 < self.fraction < 1.0:
            raise InvalidValueError(f"fault fraction must be in (0, 1), got {self.fraction}")


@dataclass(frozen=True)
class FaultRates:
    """Per-motion probabilities of each fault, drawn from the robot's seeded RNG."""

    grasp_fails: float = 0.0
    stops_partway: float = 0.0
    obstructed: float = 0.0


@dataclass(frozen=True)
class ArmLayout:
    """Where the arms' shoulders are: the robot's side of the table (y < 0), left at x < 0."""

    left: tuple[float, float] = (-0.3, -0.45)
    right: tuple[float, float] = (0.3, -0.45)

    def base(self, arm: Arm) -> tuple[float, float]:
        """The shoulder of an arm."""
        return self.left if arm is Arm.LEFT else self.right


@dataclass
class SimulatedRobot:
    """Carries out motions on the world's pose, taking simulated time so the human can interleave."""

    world: World
    durations: Durations = field(default_factory=Durations)
    faults: tuple[Fault, ...] = ()
    rates: FaultRates = field(default_factory=FaultRates)
    rng: random.Random = field(default_factory=lambda: random.Random(0))
    arms: ArmLayout = field(default_factory=ArmLayout)
    _cancel: str | None = field(default=None, init=False)
    #: The arms the motion in progress took, by its ordinal: (holding arm or None, moving arm),
    #: for viewers (the dashboard draws them); the physics robot keeps the same
    arms_in_use: dict[int, tuple[str | None, str]] = field(default_factory=dict, init=False)

    def cancel(self, reason: str) -> None:
        """Stop at the next tick."""
        self._cancel = reason

    def assign_arms(self, held: int, moving: int) -> tuple[Arm | None, Arm]:
        """Each grasp to the arm closer to its link; both closer to one arm: least total reach."""
        centres = self.world.pose.link_centres()

        def dist(arm: Arm, link: int) -> float:
            return math.dist(self.arms.base(arm), centres[link - 1])

        if held == 0:
            return None, min(Arm, key=lambda a: dist(a, moving))
        hold = min(Arm, key=lambda a: dist(a, held) + dist(a.other, moving))
        return hold, hold.other

    def _fault(self, ordinal: int) -> Fault | None:
        for f in self.faults:
            if f.motion == ordinal:
                return f
        r = self.rates
        for kind, p in (
            (FaultKind.GRASP_FAILS, r.grasp_fails),
            (FaultKind.STOPS_PARTWAY, r.stops_partway),
            (FaultKind.OBSTRUCTED, r.obstructed),
        ):
            if p > 0 and self.rng.random() < p:
                return Fault(kind, ordinal, self.rng.uniform(0.1, 0.9))
        return None

    def execute(self, command: MotionCommand) -> MotionOutcome:
        """Grasp and hold, grasp and move, rotate, release; never raises on a failed motion."""
        w, d = self.world, self.durations
        self._cancel = None
        start = w.now()
        hold_arm, move_arm = self.assign_arms(command.held_link, command.moving_link)
        estimate = d.grasp_hold_s + d.grasp_move_s + d.rotation(command.relative_delta)
        ordinal = w.begin_motion(command, estimate + d.release_s)
        self.arms_in_use = {ordinal: (None if hold_arm is None else hold_arm.value, move_arm.value)}
        fault = self._fault(ordinal)
        records: list[BehaviourRecord] = []

        def finish(status: MotionStatus, done: float, reason: str) -> MotionOutcome:
            w.release()  # the grippers open: from now on the human may turn any link
            w.wait(d.release_s)
            w.end_motion(
                status is MotionStatus.SUCCEEDED, resumable=status is not MotionStatus.OBSTRUCTED
            )
            steps = command.steps if status is MotionStatus.SUCCEEDED else 0
            if status in _SOME_DONE and command.relative_delta:
                steps = int(abs(done / command.relative_delta) * command.steps + 1e-6)
            return MotionOutcome(
                command, status, steps, done, tuple(records), start, w.now(), reason
            )

        grasps = [(Behaviour.GRASP_HOLD, hold_arm, command.held_link, d.grasp_hold_s)]
        grasps.append((Behaviour.GRASP_MOVE, move_arm, command.moving_link, d.grasp_move_s))
        for n, (behaviour, arm, link, secs) in enumerate(grasps):
            if arm is None:
                continue  # l0 is the fixture: it is always held
            t0 = w.now()
            w.wait(secs)
            note = ""
            fails = fault is not None and fault.kind is FaultKind.GRASP_FAILS
            if fails and fault is not None and (fault.fraction < 0.5) == (n == 0):
                note = f"grasp of l{link} by the {arm.value} arm failed"
            if fault is not None and fault.kind is FaultKind.OBSTRUCTED and n == 1:
                self.cancel(f"the {arm.value} arm is obstructed by the human near l{link}")
            if self._cancel is not None:
                records.append(
                    BehaviourRecord(behaviour, arm, link, t0, w.now(), False, self._cancel)
                )
                return finish(MotionStatus.CANCELLED, 0.0, self._cancel)
            if w.disturbed is not None:
                records.append(
                    BehaviourRecord(behaviour, arm, link, t0, w.now(), False, w.disturbed)
                )
                return finish(MotionStatus.DISTURBED, 0.0, w.disturbed)
            records.append(BehaviourRecord(behaviour, arm, link, t0, w.now(), not note, note))
            if note:
                return finish(MotionStatus.FAILED, 0.0, note)
            w.grip(link, arm.value)
        status, done, reason = self._rotate(command, fault, move_arm, records)
        return finish(status, done, reason)

    def _rotate(
        self,
        command: MotionCommand,
        fault: Fault | None,
        arm: Arm,
        records: list[BehaviourRecord],
    ) -> tuple[MotionStatus, float, str]:
        """The rotate behaviour: servo the joint to its target angle, in ticks of the clock."""
        w = self.world
        k = command.rotation.joint
        upstream = command.moving_link < command.held_link
        current = w.pose.relative_angles()[k - 1]
        total = command.relative_delta + wrap180(
            command.target_relative - (current + command.relative_delta)
        )
        stop = 1.0
        if fault is not None and fault.kind is FaultKind.STOPS_PARTWAY:
            stop = fault.fraction
        secs = self.durations.rotation(total)
        ticks = max(1, math.ceil(secs / w.tick_s - 1e-9))
        t0, done = w.now(), 0.0
        w.turn_left = total
        contact: Contact | None = None
        for i in range(1, ticks + 1):
            w.wait(secs / ticks)
            if self._cancel is not None or w.disturbed is not None:
                break
            inc = total * min(i / ticks, stop) - done
            inc, contact = self._clear_part(k, inc, upstream)
            w.move_robot_link(w.pose.rotated(k, -inc if upstream else inc, upstream=upstream), inc)
            done += inc
            if contact is not None:
                contact = dataclasses.replace(contact, at_deg=abs(done))
                w.record_contact("robot", contact)
                break
            if i / ticks >= stop:
                break
        full = math.isclose(done, total, abs_tol=1e-6)
        stopped = w.disturbed or self._cancel
        if contact is not None:
            stopped = f"stopped at first contact after {done:+.1f} of {total:+.1f} deg: " + (
                contact.describe()
            )
        reason = stopped or (
            "" if full else f"the rotation stopped after {done:+.1f} of {total:+.1f} deg"
        )
        ok = full and stopped is None
        records.append(
            BehaviourRecord(Behaviour.ROTATE, arm, command.moving_link, t0, w.now(), ok, reason)
        )
        if contact is not None:
            return MotionStatus.OBSTRUCTED, done, reason
        if w.disturbed is not None:
            return MotionStatus.DISTURBED, done, w.disturbed
        if self._cancel is not None:
            return MotionStatus.CANCELLED, done, self._cancel
        if full:
            return MotionStatus.SUCCEEDED, done, ""
        return (MotionStatus.PARTIAL if done else MotionStatus.FAILED), done, reason

    def _clear_part(self, joint: int, inc: float, upstream: bool) -> tuple[float, Contact | None]:
        """How much of a tick's increment is free of contact, and the contact that stops it."""
        feas = self.world.feasibility
        if feas is None or inc == 0:
            return inc, None
        pose = self.world.pose
        turn = -inc if upstream else inc
        c = feas.motion_contact(pose.angles, pose.base, joint, turn, upstream)
        if c is None:
            return inc, None
        # stop just short of the contact: touching within the tolerance is not contact
        free = max(0.0, (c.at_deg or 0.0) - _SHORT_DEG)
        return math.copysign(min(free, abs(inc)), inc), c
