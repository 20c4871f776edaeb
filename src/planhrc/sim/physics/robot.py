"""Baxter carrying out one motion in physics: the paper's three behaviours (Section 5.3) as arm
paths, finger closures and a turn about the joint, then releasing and going home.

The nearer arm that can reach holds the link before the joint (the one after it, upstream), the
other grasps the link to move and carries it along the arc about the joint. Everything is
planned from the perceived pose before the motion starts: grasp points whose fingers meet no
other link, and every arm path through IK; an unreachable grasp is reported before anything
moves. A grasp holds by the fingers' squeeze and friction: when both pads touch the link a weld
keeps it in the fingers, until the pull exceeds what the pads' friction can hold (the grasp
slips). The turn is closed on the arm's own joint angles: the gripper keeps turning until its yaw
relative to the holding gripper has changed by the planned angle. What goes wrong is what the
physics says: a grasp that closes on nothing (the link is not where it was perceived), a gripper
that lands on a link, a slip, a pull on a held link (the human), the simulation failing.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planhrc.execution.robot import (
    Arm,
    Behaviour,
    BehaviourRecord,
    MotionCommand,
    MotionOutcome,
    MotionStatus,
)
from planhrc.model.material import ObjectPhysics
from planhrc.model.orientations import wrap180
from planhrc.model.pose import ObjectPose
from planhrc.sim.physics.arms import (
    CONTROL_DT,
    POSTURE,
    SERVO_LAG,
    Clearance,
    Path,
    Unreachable,
    smooth,
    turn_z,
    wrap,
    yaw_of,
)
from planhrc.sim.physics.grasp import GraspChoice, GraspSite, grasp_choices, site_on, to_try
from planhrc.sim.physics.ik import Solution, down
from planhrc.sim.physics.scene import PAD_FRICTION
from planhrc.sim.physics.world import PhysicsWorld
from planhrc.sim.robot import Durations, Fault, FaultKind

Vector = npt.NDArray[np.float64]

#: The grip site's height above the table when the fingers close (the fingertips clear it by
#: 3 mm), above the link top before descending, and on the way between grasps (m).
GRIP_HEIGHT, APPROACH, TRAVEL = 0.021, 0.08, 0.17
#: How near (m) a gripper in free space must pass its waypoints (``Arms.line``).
FREE = 0.02

#: How fast a joint-space crossing turns its fastest joint (rad/s; Baxter's are rated 1.5-4).
JOINT_SPEED = 1.0
#: A pull on a grasped link beyond these is not the motion's own load: someone else (N, N·m);
#: the twist allowed grows by OWN_LOAD times the torque the motion itself needs (``own_torque``).
PULL, TWIST, OWN_LOAD = 16.0, 0.6, 2.0
#: A pull beyond those limits is someone else's once it has lasted this long (s): a person's
#: push lasts, a leg's own start does not (measured on Figure 16: a regrasped leg's first
#: 0.2 s twisted the grasp by 1.35 N·m, above its 1.21 N·m limit, with no hand on the object).
DISTURB_S = 0.1
#: The radius of a finger pad's contact patch (m): each pad also resists a twist over its patch,
#: 2/3 of μ F r for a uniformly pressed disc, besides the pads' forces a width apart.
PAD_RADIUS = 0.01
#: A gripper stopped this far above where it descends to has landed on something (m); more
#: than EASE above it, it presses on the table or the link and rises by as much first.
LANDED, EASE = 0.006, 0.0015
#: The turn is good when the grippers' relative yaw is within this of the plan (degrees).
TURN_TOL = 0.25


@dataclass(frozen=True)
class Lean:
    """How a gripper comes down on a link: its wrist leant by ``angle`` (radians, a pitch
    about the fingers' closing axis) out to the arm's own side, or, with ``reach``, towards the
    arm's shoulder (the fingertips then reach about 8 cm farther: measured 0.78 m from the
    shoulder upright, 0.86 m leant by 0.5); with ``flip`` the fingers close the other way
    round than the one that leaves the wrist's last joint the more room (``_approach``)."""

    angle: float = 0.0
    reach: bool = False
    flip: bool = False


#: The leans a plan tries, in this order.
LEANS = (
    Lean(),
    Lean(0.3),
    Lean(0.5),
    Lean(flip=True),
    Lean(0.3, reach=True),
    Lean(0.5, reach=True),
    Lean(0.5, reach=True, flip=True),
)
#: The most one leg of a turn carries the link (degrees): a longer turn lets go and takes the
#: link again. Two servo-held grippers and the joint between them make a closed chain; what
#: the arms' tracking errors make it fight grows with the leg (measured: 45 deg legs hold).
MAX_LEG = 45.0
#: Planning tries this many grasp choices per assignment of the arms, the best first.
MAX_PLANS = 8
#: Every how many waypoints a planned path is checked for clearance.
CHECK_EVERY = 5
#: Statuses after which some of the rotation may have been carried out.
_SOME_DONE = (MotionStatus.PARTIAL, MotionStatus.OBSTRUCTED, MotionStatus.DISTURBED)


@dataclass(frozen=True)
class _Plan:
    """A motion worked out before it starts: the arms, the grasps, and every path; the turn in
    one leg or more (the moving gripper lets go and takes the link again between legs)."""

    hold_arm: Arm | None
    move_arm: Arm
    choice: GraspChoice
    hold: tuple[Path, Path] | None
    sites: tuple[GraspSite, ...]
    moves: tuple[tuple[Path, Path], ...]
    arcs: tuple[Path, ...]
    pivot: Vector
    leg_deg: float  # each leg's turn of the moving gripper, in the table frame
    leg_s: float  # and how long it takes

    @property
    def seconds(self) -> float:
        """How long the planned paths take."""
        paths = [*(self.hold or ())] + [p for m in self.moves for p in m] + list(self.arcs)
        return float(sum(p.seconds for p in paths))


@dataclass
class _Hold:
    """A grasp in place: which arm, which link, its weld, the pads' friction limits, and the
    load it carried once the fingers had settled (the grasps' own preload)."""

    arm: Arm
    link: int
    weld: int
    force_limit: float
    torque_limit: float
    twist: float
    offset: float  # the gripper's yaw less the link's (degrees: ±90, the pads square it up)
    base: tuple[float, float, float] = (0.0, 0.0, 0.0)
    over_since: float | None = None  # since when the pull has been beyond the limits


class _Stop(Exception):
    """A behaviour ends early: the status, why, and θr_k's change done by then."""

    def __init__(self, status: MotionStatus, reason: str, done: float = 0.0) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason
        self.done = done


class PhysicsRobot:
    """Implements the ``Robot`` contract on the physics world's Baxter."""

    def __init__(
        self,
        world: PhysicsWorld,
        durations: Durations | None = None,
        faults: tuple[Fault, ...] = (),
    ) -> None:
        self.world = world
        self.engine = world.engine
        self.arms = world.arms
        self.durations = durations if durations is not None else Durations()
        self.faults = faults
        self._cancel: str | None = None
        self._holds: list[_Hold] = []
        self._records: list[BehaviourRecord] = []
        self.clearance = Clearance(world.engine)
        #: The arms each motion's plan chose, by the motion's ordinal: (holding arm or None,
        #: moving arm), for viewers (the dashboard draws them)
        self.arms_in_use: dict[int, tuple[str | None, str]] = {}
        #: The approach paths worked out within the plan under way (``_approach``)
        self._approaches: dict[
            tuple[Arm, GraspSite, Lean, bool], tuple[Path, Path] | Unreachable
        ] = {}

    def cancel(self, reason: str) -> None:
        """Stop at the next control period."""
        self._cancel = reason

    # planning
    def _assignments(
        self, held: int, moving: int, seen: ObjectPose
    ) -> list[tuple[Arm | None, Arm]]:
        """(holding arm, moving arm) pairs, nearest first: each grasp to the arm closer to it."""
        cell = self.engine.cell
        centres = seen.link_centres()

        def dist(arm: Arm, link: int) -> float:
            return math.dist(cell.shoulder(arm), centres[link - 1])

        if held == 0:
            return [(None, a) for a in sorted(Arm, key=lambda a: dist(a, moving))]
        pairs = sorted(Arm, key=lambda a: dist(a, held) + dist(a.other, moving))
        return [(a, a.other) for a in pairs]

    def _approach(
        self,
        arm: Arm,
        site: GraspSite,
        lean: Lean,
        start: tuple[Vector, Vector, Vector] | None = None,
        arc: tuple[Vector, float, float] | None = None,
    ) -> tuple[Path, Path]:
        """From ``start`` (where the servos hold the arm now) above the grasp at travel height,
        then down onto it (two paths); the gripper leans as ``lean`` says. The fingers are
        symmetric: they close the nearer way round to the gripper's yaw now, or with
        ``lean.flip`` the other (the right arm's last wrist joint is 58 deg from its limit at
        home, and some arcs run into it one way round and not the other).

        Before the paths are planned (most of a plan's IK), the grasp itself is solved and, for
        the moving arm, the ``arc`` (pivot, degrees, seconds) tried from it: a grasp or a turn
        out of reach is Unreachable at once. Paths from where the arm is now are reused within
        one plan (``_plan`` clears them)."""
        key = (arm, site, lean, arc is None)
        if start is None and key in self._approaches:
            known = self._approaches[key]
            if isinstance(known, Unreachable):
                raise known
            return known
        try:
            out = self._approach_paths(arm, site, lean, start, arc)
        except Unreachable as exc:
            if start is None:
                self._approaches[key] = exc
            raise
        if start is None:
            self._approaches[key] = out
        return out

    def _approach_paths(
        self,
        arm: Arm,
        site: GraspSite,
        lean: Lean,
        start: tuple[Vector, Vector, Vector] | None,
        arc: tuple[Vector, float, float] | None,
    ) -> tuple[Path, Path]:
        q, p, r = start or self.arms.commanded(arm)
        yaw = yaw_of(r)
        top = self.engine.cell.table_height
        x, y = site.point
        nearer = yaw + wrap(math.radians(site.closing) - yaw)
        if abs(nearer - yaw) > math.pi / 2:
            nearer -= math.copysign(math.pi, nearer - yaw)
        towards = self.engine.cell.shoulder(arm) if lean.reach else None
        closing = nearer
        if lean.flip:
            closing = nearer - math.copysign(math.pi, nearer - yaw or 1.0)
        rotation, lift_by = leaning(arm, closing, lean.angle, site.point, towards)
        grasp = np.array([x, y, top + GRIP_HEIGHT + lift_by])
        ik = self.arms.ik[arm]
        warm = ik.solve(q, grasp, rotation)
        sol: Solution | None = None
        failed: Unreachable | None = None
        if warm.reached:
            try:
                self._turn_from(arm, warm, grasp, rotation, arc)
                sol = warm
            except Unreachable as exc:
                failed = exc
        if sol is None:
            # from the posture: from far away the warm solution's budget may run out, and it can
            # sit in the other wrist family, (w0, w1, w2) against (w0 + pi, -w1, w2 + pi),
            # whose w2 has no room for the turn where the posture's has (soak episode 4's arcs,
            # 3-7 mm short at w2's limit)
            fresh = ik.solve(POSTURE[arm], grasp, rotation, 100)
            if not fresh.reached:
                raise failed or Unreachable(
                    f"the {arm.value} arm cannot reach ({x:.3f}, {y:.3f}) m: "
                    f"{fresh.position_error * 1000:.0f} mm, "
                    f"{math.degrees(fresh.angle_error):.1f} deg short"
                )
            if failed is not None and np.allclose(fresh.q, warm.q, atol=0.1):
                raise failed  # the same solution: its turn fails the same way
            self._turn_from(arm, fresh, grasp, rotation, arc)
            sol = fresh
        lift = [np.array([p[0], p[1], top + TRAVEL])] if p[2] < top + TRAVEL - 0.01 else []
        over = np.array([x, y, top + TRAVEL])
        pre = np.array([x, y, top + self.engine.physics.thickness + APPROACH + lift_by])
        if sol is warm:
            try:
                travel = self.arms.line(arm, (q, p, r), [*lift, over, pre], rotation, free=FREE)
                down = self.arms.line(arm, travel.start_of_next, [grasp], rotation, 0.12)
                return travel, down
            except Unreachable:
                pass
        # the IK warm-started waypoint after waypoint winds the wrist (w2, w0) the way the
        # gripper turns and can meet its limit where the grasp itself, solved afresh, is well
        # within reach (soak episode 4: 20-27 mm short at w2's limit, 0.1-0.8 mm from the
        # posture), and a line cannot change wrist family: rise, cross in joint space to above
        # the grasp, solved back from the grasp's own solution, and go down from there
        # (clearance is checked on it as on any path)
        travel, down = self._approach_from_grasp(
            arm, (q, p, r), lift, (over, pre, grasp), sol.q, rotation
        )
        return travel, down

    def _turn_from(
        self,
        arm: Arm,
        sol: Solution,
        grasp: Vector,
        rotation: Vector,
        arc: tuple[Vector, float, float] | None,
    ) -> None:
        """Unreachable unless the turn ``arc`` (pivot, degrees, seconds; None: no turn) can be
        made from the grasp solution ``sol``."""
        if arc is not None:
            pivot, degrees, seconds = arc
            self.arms.arc(arm, (sol.q, grasp, rotation), pivot, degrees, seconds)

    def _approach_from_grasp(
        self,
        arm: Arm,
        start: tuple[Vector, Vector, Vector],
        lift: list[Vector],
        points: tuple[Vector, Vector, Vector],
        grasp_q: Vector,
        rotation: Vector,
    ) -> tuple[Path, Path]:
        """The approach as a rise, a joint-space crossing to ``over`` and a line down to ``pre``,
        the postures above the grasp solved upwards from the grasp's (the wrist wound as there)."""
        q, p, r = start
        over, pre, grasp = points
        q_pre = self.arms.solve(arm, grasp_q, pre, rotation)
        q_over = self.arms.solve(arm, q_pre, over, rotation)
        rise = self.arms.line(arm, (q, p, r), lift, r, free=FREE) if lift else None
        q_up = rise.start_of_next[0] if rise is not None else q
        swing = float(np.max(np.abs(q_over - q_up)))
        cross = self.arms.joints(arm, q_up, q_over, max(0.6, swing / JOINT_SPEED))
        lower = self.arms.line(arm, (q_over, over, rotation), [pre], rotation)
        targets = (rise.targets if rise is not None else ()) + cross.targets + lower.targets
        travel = Path(arm, targets, lower.end, rotation)
        down = self.arms.line(arm, travel.start_of_next, [grasp], rotation, 0.12)
        return travel, down

    def _plan(self, command: MotionCommand, seen: ObjectPose, total: float) -> _Plan | str:
        """The first assignment of arms, grasp points and leans whose every path is reachable
        and keeps the arms clear of each other and of the other links, the turn done in one go
        or, regrasping the moving link, in two or three legs; else why there is none."""
        turn = _moving(command, total)
        why: list[str] = []
        self._approaches.clear()
        first = max(1, math.ceil(abs(turn) / MAX_LEG - 1e-9))
        for legs in range(first, first + 2):
            for hold_arm, move_arm in self._assignments(
                command.held_link, command.moving_link, seen
            ):
                plan = self._plan_legs(command, seen, turn, legs, hold_arm, move_arm, why)
                if plan is not None:
                    return plan
        return "; ".join(dict.fromkeys(why)) or "no grasp"

    def _plan_legs(
        self,
        command: MotionCommand,
        seen: ObjectPose,
        turn: float,
        legs: int,
        hold_arm: Arm | None,
        move_arm: Arm,
        why: list[str],
    ) -> _Plan | None:
        """A plan for one assignment of the arms, the turn in ``legs`` equal legs."""
        k = command.rotation.joint
        upstream = command.moving_link < command.held_link
        part = turn / legs
        secs = self.durations.rotation(part)
        pivot = np.array([*seen.joints()[k - 1], 0.0])
        for lean in LEANS:
            choices = grasp_choices(seen, command.held_link, command.moving_link, k, part)
            for choice in to_try(choices, MAX_PLANS):
                try:
                    hold: tuple[Path, Path] | None = None
                    held = {move_arm: command.moving_link}
                    still: dict[Arm, Vector] = {}
                    if hold_arm is not None and choice.hold is not None:
                        hold = self._approach(hold_arm, choice.hold, lean)
                        held[hold_arm] = command.held_link
                        still[hold_arm] = hold[1].targets[-1]
                        problem = self.clearance.check(still, seen, held)
                        if problem is not None:
                            why.append(problem)
                            continue
                    sites, moves, arcs = self._legs(
                        command, seen, part, legs, move_arm, choice, lean
                    )
                except Unreachable as exc:
                    why.append(f"unreachable: {exc}")
                    continue
                problem = None
                for i, (move, arc) in enumerate(zip(moves, arcs, strict=True)):
                    pose = seen.rotated(k, part * i, upstream=upstream)
                    path = move[0].targets + move[1].targets
                    problem = self._clear_along(
                        path, move_arm, still, pose, held
                    ) or self._clear_arc(arc, move_arm, still, pose, held, k, part, upstream)
                    if problem is not None:
                        break
                if problem is not None:
                    why.append(problem)
                    continue
                return _Plan(
                    hold_arm,
                    move_arm,
                    choice,
                    hold,
                    tuple(sites),
                    tuple(moves),
                    tuple(arcs),
                    pivot,
                    part,
                    secs,
                )
        return None

    def _legs(
        self,
        command: MotionCommand,
        seen: ObjectPose,
        part: float,
        legs: int,
        arm: Arm,
        choice: GraspChoice,
        lean: Lean,
    ) -> tuple[list[GraspSite], list[tuple[Path, Path]], list[Path]]:
        """The moving arm's grasp, approach and arc for each leg (Unreachable when one is not);
        after the first leg the approach starts by rising from where the last one let go."""
        k = command.rotation.joint
        upstream = command.moving_link < command.held_link
        pivot = np.array([*seen.joints()[k - 1], 0.0])
        secs = self.durations.rotation(part)
        sites: list[GraspSite] = []
        moves: list[tuple[Path, Path]] = []
        arcs: list[Path] = []
        site = choice.move
        for i in range(legs):
            up: tuple[Vector, ...] = ()
            start: tuple[Vector, Vector, Vector] | None = None
            if i > 0:  # let go, rise, and take the link again where the last leg left it
                q, p, r = arcs[-1].start_of_next
                top = self.engine.cell.table_height + self.engine.physics.thickness + APPROACH
                rise = self.arms.line(
                    arm, (q, p, r), [np.array([p[0], p[1], top])], r, 0.2, free=FREE
                )
                up, start = rise.targets, rise.start_of_next
                pose = seen.rotated(k, part * i, upstream=upstream)
                site = site_on(pose, command.moving_link, k, choice.move.fraction)
            travel, down = self._approach(arm, site, lean, start, (pivot, part, secs))
            travel = Path(arm, up + travel.targets, travel.end, travel.rotation)
            sites.append(site)
            moves.append((travel, down))
            arcs.append(self.arms.arc(arm, down.start_of_next, pivot, part, secs))
        return sites, moves, arcs

    def _clear_along(
        self,
        targets: tuple[Vector, ...],
        arm: Arm,
        still: dict[Arm, Vector],
        pose: ObjectPose,
        held: dict[Arm, int],
    ) -> str | None:
        for q in targets[::CHECK_EVERY] + targets[-1:]:
            problem = self.clearance.check({**still, arm: q}, pose, held)
            if problem is not None:
                return problem
        return None

    def _clear_arc(
        self,
        arc: Path,
        arm: Arm,
        still: dict[Arm, Vector],
        seen: ObjectPose,
        held: dict[Arm, int],
        joint: int,
        turn: float,
        upstream: bool,
    ) -> str | None:
        n = len(arc.targets)
        for i in [*range(0, n, CHECK_EVERY), n - 1]:
            s = smooth((i + 1) / n)
            pose = seen.rotated(joint, turn * s, upstream=upstream)
            problem = self.clearance.check({**still, arm: arc.targets[i]}, pose, held)
            if problem is not None:
                return f"during the turn {problem}"
        return None

    # the motion
    def execute(self, command: MotionCommand) -> MotionOutcome:
        """Grasp and hold, grasp and move, rotate, release, go home; never raises on a failure."""
        w = self.world
        self._cancel = None
        self._records = []
        start = w.now()
        seen = command.seen
        if seen is None:
            return self._refused(command, start, "no perceived pose to grasp from")
        total = self._total(command, seen)
        plan = self._plan(command, seen, total)
        if isinstance(plan, str):
            return self._refused(command, start, f"no safe way to do it: {plan}")
        seconds = plan.seconds + 2.0 + 3.0
        ordinal = w.begin_motion(command, seconds)
        hold_name = None if plan.hold_arm is None else plan.hold_arm.value
        self.arms_in_use = {ordinal: (hold_name, plan.move_arm.value)}
        fault = next((f for f in self.faults if f.motion == ordinal), None)
        status, done, reason = MotionStatus.SUCCEEDED, 0.0, ""
        try:
            if plan.hold is not None and plan.hold_arm is not None and plan.choice.hold is not None:
                load = own_torque(command, seen, self.engine.physics)
                self._grasp(
                    Behaviour.GRASP_HOLD,
                    plan.hold_arm,
                    plan.choice.hold,
                    *plan.hold,
                    fault,
                    0,
                    load,
                )
            done = self._rotate(command, plan, total, fault)
        except _Stop as stop:
            status, reason, done = stop.status, stop.reason, stop.done
        self._release_and_go_home(seen)
        w.end_motion(
            status is MotionStatus.SUCCEEDED, resumable=status is not MotionStatus.OBSTRUCTED
        )
        steps = command.steps if status is MotionStatus.SUCCEEDED else 0
        if status in _SOME_DONE and command.relative_delta:
            steps = int(abs(done / command.relative_delta) * command.steps + 1e-6)
        if status is MotionStatus.SUCCEEDED and plan.choice.problems:
            reason = "; ".join(dict.fromkeys(plan.choice.problems))
        return MotionOutcome(
            command, status, steps, done, tuple(self._records), start, w.now(), reason
        )

    def _refused(self, command: MotionCommand, start: float, reason: str) -> MotionOutcome:
        w = self.world
        w.begin_motion(command, 0.0)
        w.end_motion(False, resumable=False)
        return MotionOutcome(command, MotionStatus.FAILED, 0, 0.0, (), start, w.now(), reason)

    @staticmethod
    def _total(command: MotionCommand, seen: ObjectPose) -> float:
        """θr_k's change to reach the target from the perceived angle (off-grid error included)."""
        current = seen.relative_angles()[command.rotation.joint - 1]
        return command.relative_delta + wrap180(
            command.target_relative - (current + command.relative_delta)
        )

    def _watch(self, own_load: bool = False) -> None:
        """Raise _Stop when the motion must end now: asked to, the physics failed, a grasp is
        pulled by someone else, or a grasp slipped. ``own_load``: the robot itself is pushing
        the links now (fingers closing), so a pull is not someone else's."""
        w = self.world
        if w.failure is not None:
            raise _Stop(MotionStatus.FAILED, f"the simulation stopped: {w.failure}")
        if self._cancel is not None:
            raise _Stop(MotionStatus.CANCELLED, self._cancel)
        for h in list(self._holds):
            fx, fy, tz = self.engine.weld_wrench(h.weld)
            force, torque = math.hypot(fx, fy), abs(tz)
            if force > h.force_limit or torque > h.torque_limit:
                self.engine.weld_off(h.weld)
                self._holds.remove(h)
                raise _Stop(
                    MotionStatus.FAILED,
                    f"the grasp on l{h.link} slipped in the {h.arm.value} gripper (a pull of "
                    f"{force:.0f} N, {torque:.2f} N·m: more than the pads' friction holds)",
                )
            pull = math.hypot(fx - h.base[0], fy - h.base[1])
            twist = abs(tz - h.base[2])
            if own_load or (pull <= PULL and twist <= h.twist):
                h.over_since = None
                continue
            if h.over_since is None:
                h.over_since = w.now()
            if w.now() - h.over_since >= DISTURB_S - 1e-9:
                raise _Stop(
                    MotionStatus.DISTURBED,
                    f"the {h.arm.value} gripper holding l{h.link} felt a pull of {pull:.1f} N, "
                    f"{twist:.2f} N·m: someone else is moving the object",
                )

    def _settle_loads(self) -> None:
        """The grasps' loads now are their own (fingers settled): what a pull is measured from."""
        for h in self._holds:
            h.base = self.engine.weld_wrench(h.weld)

    def _play(self, path: Path, watch: bool = True) -> None:
        for q in path.commands():
            self.engine.set_arm_target(path.arm, q)
            self.world.wait(CONTROL_DT)
            if watch:
                self._watch()

    def _grasp(
        self,
        behaviour: Behaviour,
        arm: Arm,
        site: GraspSite,
        travel: Path,
        down: Path,
        fault: Fault | None,
        n: int,
        load: float,
    ) -> None:
        """Go over the grasp, down onto it, close; a weld holds the link once both pads touch.
        ``load``: the torque about the vertical the grasp is expected to carry (N·m)."""
        w, e = self.world, self.engine
        t0 = w.now()
        link = site.link

        def fail(status: MotionStatus, note: str) -> _Stop:
            self._records.append(BehaviourRecord(behaviour, arm, link, t0, w.now(), False, note))
            return _Stop(status, note)

        try:
            e.set_gripper(arm, False)
            self._play(travel)
            e.grasp_target[arm] = link
            self._play(down)
            w.wait(0.25)  # the servos catch up with the descent
            self._watch()
            z_cmd = self.arms.ik[arm].site(down.targets[-1])[0][2]
            z_now = self.arms.ik[arm].site(e.arm_q(arm))[0][2]
            if z_now - z_cmd > LANDED:
                raise _Stop(
                    MotionStatus.FAILED,
                    f"the {arm.value} gripper landed on something over l{link} "
                    f"{(z_now - z_cmd) * 1000:.0f} mm above the grasp: the link is not "
                    "where it was perceived",
                )
            if z_now - z_cmd > EASE:  # the fingertips rest on something: ease off the press
                q, p, r = self.arms.commanded(arm)
                up = np.array([p[0], p[1], p[2] + (z_now - z_cmd) + 0.001])
                self._play(self.arms.line(arm, (q, p, r), [up], r, 0.05))
                w.wait(0.1)
                self._watch()
            injected = fault is not None and fault.kind is FaultKind.GRASP_FAILS
            if injected and fault is not None and (fault.fraction < 0.5) == (n == 0):
                raise _Stop(
                    MotionStatus.FAILED,
                    f"grasp of l{link} by the {arm.value} arm failed (injected fault)",
                )
            e.set_gripper(arm, True)
            for _ in range(round(0.5 / CONTROL_DT)):
                w.wait(CONTROL_DT)
                self._watch(own_load=True)
            touch = e.pads_touch(arm, link)
            if not all(touch):
                x, y = site.point
                raise _Stop(
                    MotionStatus.FAILED,
                    f"the {arm.value} gripper closed on nothing at ({x:.3f}, {y:.3f}) m: l{link} "
                    "is not where it was perceived",
                )
            squeeze = e.squeeze(arm)
            width = e.object.links[link - 1].width
            weld = e.grasp_welds[arm][link - 1]
            e.weld_on(weld, e.eef[arm], link)
            # the weld is the fingers' friction from now on: squeezing on as well would make
            # two constraints fight (the pads' soft contacts against the weld); they stay
            # closed on the link, lightly
            e.relax_fingers(arm)
            # the fingers closing can push the gripper a few mm off its target (a pad on the
            # link's edge): the servo would press the link into the table with the difference
            # from now on; it holds where the arm is instead
            e.set_arm_target(arm, e.arm_q(arm).copy())
            # the pads square the link up between them: its yaw is the fingers' closing yaw less
            # 90 degrees, or plus 90 (the one nearer where the link was expected)
            grip = math.degrees(self.arms.measured_yaw(arm))
            expected = site.closing - 90.0
            offset = min((90.0, -90.0), key=lambda o: abs(wrap180(grip - o - expected)))
            self._holds.append(
                _Hold(
                    arm,
                    link,
                    weld,
                    2 * PAD_FRICTION * squeeze,
                    PAD_FRICTION * squeeze * (width + 4 / 3 * PAD_RADIUS),
                    TWIST + OWN_LOAD * load,
                    offset,
                )
            )
            w.grip(link, arm.value)
            w.wait(0.1)
            self._settle_loads()
            if fault is not None and fault.kind is FaultKind.OBSTRUCTED and n == 1:
                self.cancel(
                    f"the {arm.value} arm is obstructed by the human near l{link} (injected fault)"
                )
            self._watch()
        except _Stop as stop:
            raise fail(stop.status, stop.reason) from None
        self._records.append(BehaviourRecord(behaviour, arm, link, t0, w.now(), True))

    def _relative_yaw(self, move: Arm, hold: Arm | None) -> float:
        """The moving gripper's yaw relative to the holding one's (the fixture's: 0), degrees."""
        y = self.arms.measured_yaw(move)
        if hold is not None:
            y -= self.arms.measured_yaw(hold)
        return math.degrees(y)

    def _rotate(
        self, command: MotionCommand, plan: _Plan, total: float, fault: Fault | None
    ) -> float:
        """Grasp the moving link and carry it about the joint, leg by leg (letting go and taking
        it again between legs), until the grippers' relative yaw has turned by the planned angle
        (the arm's own joint angles tell it); returns θr_k's change done."""
        w = self.world
        move = plan.move_arm
        turned = 0.0  # θr_k's change of the legs done
        stop_at = (
            fault.fraction if fault is not None and fault.kind is FaultKind.STOPS_PARTWAY else 1.0
        )
        w.turn_left = total
        for i, (site, (travel, descent), arc) in enumerate(
            zip(plan.sites, plan.moves, plan.arcs, strict=True)
        ):
            if i > 0:
                self._let_go(move, command.moving_link)
            try:
                assert command.seen is not None  # execute refuses a motion without one
                load = own_torque(command, command.seen, self.engine.physics)
                self._grasp(Behaviour.GRASP_MOVE, move, site, travel, descent, fault, 1, load)
            except _Stop as stop:
                raise _Stop(stop.status, stop.reason, turned) from None
            last = i == len(plan.arcs) - 1
            cut = (stop_at * len(plan.arcs) - i) if stop_at < 1.0 else 1.0
            try:
                turned += self._turn(command, plan, arc, min(1.0, cut), last, total - turned)
            except Unreachable as exc:
                raise _Stop(MotionStatus.FAILED, f"unreachable: {exc}", turned) from None
            except _Stop as stop:  # the legs before this one count too
                raise _Stop(stop.status, stop.reason, turned + stop.done) from None
            w.turn_left = total - turned
            if cut < 1.0:
                raise _Stop(
                    MotionStatus.PARTIAL,
                    f"the rotation stopped after {turned:+.1f} of {total:+.1f} deg (injected fault)",
                    turned,
                )
        if abs(total - turned) > 1.0:
            raise _Stop(
                MotionStatus.PARTIAL,
                f"the rotation stopped after {turned:+.1f} of {total:+.1f} deg",
                turned,
            )
        return turned

    def _turn(
        self,
        command: MotionCommand,
        plan: _Plan,
        arc: Path,
        fraction: float,
        close: bool,
        left: float,
    ) -> float:
        """One leg: play (a fraction of) its arc; on the last leg, keep turning until the
        relative yaw has turned by ``left``. Returns this leg's θr_k change."""
        w = self.world
        t0 = w.now()
        move, hold = plan.move_arm, plan.hold_arm
        upstream = command.moving_link < command.held_link
        y0 = self._relative_yaw(move, hold)

        def done_now() -> float:
            d = wrap180(self._relative_yaw(move, hold) - y0)
            return -d if upstream else d

        def record(ok: bool, note: str) -> None:
            self._records.append(
                BehaviourRecord(Behaviour.ROTATE, move, command.moving_link, t0, w.now(), ok, note)
            )

        try:
            self._carry(move, plan.pivot, plan.leg_deg, plan.leg_s, fraction)
            w.wait(0.2)
            self._watch()
            for _ in range(3 if close and fraction >= 1.0 else 0):  # close on the joint angles
                missing = wrap180(command.target_relative - self._felt_angle(command))
                if abs(missing) <= TURN_TOL:
                    break
                extra = -missing if upstream else missing
                try:
                    self._carry(move, plan.pivot, extra, max(0.8, abs(extra) / 8), 1.0)
                except Unreachable:
                    break
                w.wait(0.15)
                self._watch()
        except _Stop as stop:
            record(False, stop.reason)
            raise _Stop(stop.status, stop.reason, done_now()) from None
        done = done_now()
        record(True, "")
        return done

    def _link_yaw(self, link: int) -> float:
        """A grasped link's yaw (degrees) from its gripper's joint angles (proprioception)."""
        h = next(h for h in self._holds if h.link == link)
        return math.degrees(self.arms.measured_yaw(h.arm)) - h.offset

    def _felt_angle(self, command: MotionCommand) -> float:
        """θr_k as the grippers feel it now: the yaw of the link after jk less the one before
        (l0, the fixture, at 0 degrees)."""
        k = command.rotation.joint
        before = self._link_yaw(k - 1) if k > 1 else 0.0
        return self._link_yaw(k) - before

    def _carry(
        self, arm: Arm, pivot: Vector, degrees: float, seconds: float, fraction: float
    ) -> None:
        """Carry the grasped link about the joint at ``pivot`` by ``degrees`` (of it, the first
        ``fraction``: an arm that halts part-way), solving the IK at every control period from
        where the grasp left the arm, each setpoint led by the servos' lag. Raises Unreachable."""
        q, p, r0 = self.arms.commanded(arm)
        n = max(1, math.ceil(seconds / CONTROL_DT))
        stop = max(1, int(n * fraction)) if fraction < 1.0 else n
        rel = p[:2] - pivot[:2]
        last = q
        for i in range(1, stop + 1):
            a = math.radians(degrees) * smooth(i / n)
            c, s_ = math.cos(a), math.sin(a)
            point = np.array(
                [pivot[0] + rel[0] * c - rel[1] * s_, pivot[1] + rel[0] * s_ + rel[1] * c, p[2]]
            )
            q = self.arms.solve(arm, q, point, turn_z(r0, a))
            self.engine.set_arm_target(arm, q + SERVO_LAG * (q - last) / CONTROL_DT)
            last = q
            self.world.wait(CONTROL_DT)
            self._watch()
        self.engine.set_arm_target(arm, q)

    def _let_go(self, arm: Arm, link: int) -> None:
        """Open one gripper between legs (the other keeps holding)."""
        e = self.engine
        for h in [h for h in self._holds if h.arm is arm]:
            e.weld_off(h.weld)
            self._holds.remove(h)
        e.set_gripper(arm, False)
        self.world.held.pop(link, None)
        for _ in range(round(0.4 / CONTROL_DT)):
            self.world.wait(CONTROL_DT)
            self._watch(own_load=True)
        self._settle_loads()

    def _release_and_go_home(self, seen: ObjectPose) -> None:
        """Open the fingers, lift both grippers clear, and go home side by side."""
        w, e = self.world, self.engine
        for h in self._holds:
            e.weld_off(h.weld)
        self._holds = []
        for arm in Arm:
            e.set_gripper(arm, False)
        w.wait(0.4)
        w.release()
        lifts = []
        # up to travel height before the joint-space way home: from approach height that way
        # swept a gripper through the links (soak episode 28: l1 thrown 15 cm up after a
        # motion that had succeeded)
        top = e.cell.table_height + TRAVEL
        for arm in Arm:
            q, p, r = self.arms.commanded(arm)
            if p[2] < top - 0.01:
                with contextlib.suppress(Unreachable):  # an arm that cannot rise goes home
                    lifts.append(
                        self.arms.line(
                            arm, (q, p, r), [np.array([p[0], p[1], top])], r, 0.2, free=FREE
                        )
                    )
        self._together(lifts)
        self._reach_targets(0.01, 1.0)  # the servos trail a rising arm by 5 cm (measured)
        e.grasp_target.clear()
        homes = {
            arm: self.arms.joints(arm, e.arm_target(arm), self.arms.home[arm], 1.2) for arm in Arm
        }
        for group in self._homeward(homes, seen):
            self._together([homes[arm] for arm in group])

    def _homeward(self, homes: dict[Arm, Path], seen: ObjectPose) -> list[tuple[Arm, ...]]:
        """Both arms home together, unless their ways would bring them within the clearance
        of each other (Figure 17: the arms touched going home from a grasp that closed on
        nothing): then one after the other, in the first order that keeps them clear."""
        e = self.engine
        start = {arm: e.arm_target(arm) for arm in Arm}

        def clear(moving: tuple[Arm, ...], still: dict[Arm, Vector]) -> bool:
            n = max(len(homes[a].targets) for a in moving)
            for i in [*range(0, n, CHECK_EVERY), n - 1]:
                postures = {
                    **still,
                    **{a: homes[a].targets[min(i, len(homes[a].targets) - 1)] for a in moving},
                }
                if self.clearance.check(postures, seen, {}, arms_only=True) is not None:
                    return False
            return True

        if clear(tuple(Arm), {}):
            return [tuple(Arm)]
        for first in Arm:
            second = first.other
            if clear((first,), {second: start[second]}) and clear(
                (second,), {first: self.arms.home[first]}
            ):
                return [(first,), (second,)]
        return [tuple(Arm)]

    def _reach_targets(self, tolerance: float, limit: float) -> None:
        """Wait, ``limit`` simulated seconds at most, until both grippers are within
        ``tolerance`` (m) of where their servos are sent."""
        e, w = self.engine, self.world
        end = w.now() + limit
        while w.now() < end and w.failure is None:
            far = max(
                float(
                    np.linalg.norm(
                        self.arms.ik[a].site(e.arm_q(a))[0]
                        - self.arms.ik[a].site(e.arm_target(a))[0]
                    )
                )
                for a in Arm
            )
            if far <= tolerance:
                return
            w.wait(CONTROL_DT)

    def _together(self, paths: list[Path]) -> None:
        """Play paths of different arms side by side (never stopped: the arms go to safety)."""
        n = max((len(p.targets) for p in paths), default=0)
        commands = [list(p.commands()) for p in paths]
        for i in range(n):
            for p, c in zip(paths, commands, strict=True):
                self.engine.set_arm_target(p.arm, c[min(i, len(c) - 1)])
            self.world.wait(CONTROL_DT)


def leaning(
    arm: Arm,
    closing: float,
    lean: float,
    point: tuple[float, float] = (0.0, 0.0),
    towards: tuple[float, float] | None = None,
) -> tuple[Vector, float]:
    """The grip site's rotation for fingers closing along ``closing`` (radians) whose gripper
    leans by ``lean`` so that its wrist moves out to the arm's own side, or (``towards`` a
    point: the shoulder) from the grasp at ``point`` towards that point: a pitch about the
    closing axis, which keeps both fingertips at the same height. (A roll about the link's axis
    would lower one fingertip and raise the other over the link's top: the raised finger then
    closes onto the link from above.) Returns the rotation and how much higher the grip site
    goes (0: the fingertips stay level)."""
    base = down(closing)
    if lean == 0.0:
        return base, 0.0
    if towards is None:
        want = np.array([-1.0 if arm is Arm.LEFT else 1.0, 0.0])
    else:
        want = np.array([towards[0] - point[0], towards[1] - point[1]])
    best: tuple[float, Vector] | None = None
    for angle in (lean, -lean):
        c, s = math.cos(angle), math.sin(angle)
        r = base @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        wrist = -r[:2, 2]  # the wrist lies up the gripper, along -z of the site
        score = float(wrist @ want)
        if best is None or score > best[0] + 1e-9:
            best = (score, r)
    assert best is not None
    return best[1], 0.0


def own_torque(command: MotionCommand, pose: ObjectPose, physics: ObjectPhysics) -> float:
    """The torque about the turned joint the motion itself needs (N·m): the joint's own friction
    and the table's friction on every link of the moving side, at its distance from the joint."""
    k = command.rotation.joint
    pivot = pose.joints()[k - 1]
    upstream = command.moving_link < command.held_link
    moving = range(1, k) if upstream else range(k, pose.object.n + 1)
    drag = 0.0
    for i in moving:
        link = pose.object.links[i - 1]
        mass = physics.link_mass(link.length, link.width)
        drag += physics.table_friction * mass * 9.81 * math.dist(pose.link_centres()[i - 1], pivot)
    return physics.joint_friction + drag


def _moving(command: MotionCommand, total: float) -> float:
    """How far the moving side turns in the table frame for θr_k's change ``total``."""
    return -total if command.moving_link < command.held_link else total
