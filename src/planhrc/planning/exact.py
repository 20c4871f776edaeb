"""The built-in exact planner: minimum rotation steps by dynamic programming over the joints.

A plan is described by net step counts: d_k downstream steps about jk and u_k upstream steps
(signed: clockwise positive). A downstream step moves θr_k; an upstream step about jk moves θr_1
by its sign and θr_k by the opposite (docs/spec.md §2.1), so the final relative angles are

    r_k' = r_k + d_k − u_k   (k ≥ 2),        r_1' = r_1 + d_1 + Σ u_k,

and the cost is Σ |d_k| + Σ |u_k|. Only the sum of the u_k couples the joints, so a dynamic
programme over the joints (jn down to j2) whose state is that sum — and, for goals in the absolute
frame, the running sum of final relative angles inside the current group of joints between two
specified links (θa_m is the prefix sum of θr) — finds the optimum exactly. A group's joints fold
into one kernel over its upstream count (:mod:`planhrc.planning.units`, |O|² per group); the
joint-by-joint table (:mod:`planhrc.planning.coupled`) serves the motion models that fold does not
cover. Steps are then ordered joint by joint (the paper's H4), each joint's steps kept within its
limits.
"""

from __future__ import annotations

from dataclasses import dataclass

from planhrc.model.chain import ChainState
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.task import PlanningTask
from planhrc.planning.targets import Deadline, Targets, own_steps, signed_min


@dataclass(frozen=True)
class ExactOutcome:
    """The optimum (plan and length) or the reason none exists."""

    plan: tuple[Rotation, ...] | None
    reason: str = ""
    timed_out: bool = False

    @property
    def solved(self) -> bool:
        """True when a plan exists."""
        return self.plan is not None


def plan_exact(task: PlanningTask, deadline: float | None = None) -> ExactOutcome:
    """The minimum-length plan for the task, or why none exists; ``deadline`` (a
    ``time.perf_counter()`` value) bounds the coupled programme, checked once per joint."""
    targets = Targets.of(task)
    counts: dict[int, tuple[int, int]] | None
    if task.moves.upstream or targets.absolute:
        from planhrc.planning.units import applies, solve_units

        try:
            if applies(task, targets):
                counts = solve_units(task, targets, deadline)
            else:
                from planhrc.planning.coupled import solve_coupled  # numpy

                counts = solve_coupled(task, targets, deadline)
        except Deadline:
            return ExactOutcome(None, "the time limit ran out in the dynamic programme", True)
    else:
        counts = _uncoupled(task, targets)
    if counts is None:
        return ExactOutcome(None, _diagnose(task))
    _normalize(counts, task)
    return ExactOutcome(_schedule(task, counts))


def _uncoupled(task: PlanningTask, targets: Targets) -> dict[int, tuple[int, int]] | None:
    """Downstream steps only and relative targets: every joint on its own, in O(n)."""
    obj, m = task.object, task.object.orientations.size
    rel = task.initial_relative.indices
    counts: dict[int, tuple[int, int]] = {}
    for k in range(1, obj.n + 1):
        d = own_steps(
            obj.ranges[k - 1], rel[k - 1], targets.relative[k - 1], k in task.moves.downstream, m
        )
        if d is None:
            return None
        counts[k] = (d, 0)
    return counts


def _normalize(counts: dict[int, tuple[int, int]], task: PlanningTask) -> None:
    """Make all upstream counts share one sign (cost never grows), so the base moves monotonically."""
    obj, m = task.object, task.object.orientations.size
    down = task.moves.downstream
    while True:
        pos = [k for k, (d, u) in counts.items() if u > 0 and k in down]
        neg = [k for k, (d, u) in counts.items() if u < 0 and k in down]
        if not pos or not neg:
            return
        i, j = pos[0], neg[0]
        t = min(counts[i][1], -counts[j][1])
        for k, sign in ((i, -1), (j, 1)):
            d, u = counts[k]
            d, u = d + sign * t, u + sign * t
            if obj.ranges[k - 1].circular:
                d = signed_min(d, m)
            counts[k] = (d, u)


def _schedule(task: PlanningTask, counts: dict[int, tuple[int, int]]) -> tuple[Rotation, ...]:
    """Steps joint by joint from the base outward, ordered within a joint to respect its limits.

    The state is followed one joint at a time (:class:`ChainState`): linear in the plan's length.
    """
    plan: list[Rotation] = []
    if not task.object.bounded:  # no limits to respect: each joint's runs in turn
        for k in sorted(counts):
            d, u = counts[k]
            if d:
                plan += [Rotation(k, Direction.of_sign(d), MovingSide.DOWNSTREAM)] * abs(d)
            if u:
                plan += [Rotation(k, Direction.of_sign(u), MovingSide.UPSTREAM)] * abs(u)
        return tuple(plan)
    state = ChainState(task.initial_relative)
    pending: dict[int, list[list[Rotation | int]]] = {}
    for k in sorted(counts):
        d, u = counts[k]
        kinds: list[list[Rotation | int]] = []
        if d:
            kinds.append([Rotation(k, Direction.of_sign(d), MovingSide.DOWNSTREAM), abs(d)])
        if u:
            kinds.append([Rotation(k, Direction.of_sign(u), MovingSide.UPSTREAM), abs(u)])
        if kinds:
            pending[k] = kinds
    while pending:
        progressed = False
        for k in sorted(pending):
            kinds = pending[k]
            moved = True
            while moved:
                moved = False
                for entry in kinds:
                    rot, left = entry
                    assert isinstance(rot, Rotation) and isinstance(left, int)
                    room = state.room(rot)
                    run = left if room is None else min(left, room)
                    if run:
                        state.apply_many(rot, run)
                        plan.extend([rot] * run)
                        left -= run
                        moved = progressed = True
                    entry[1] = left
            if not any(entry[1] for entry in kinds):
                del pending[k]
        if not progressed:
            raise AssertionError(f"cannot order the remaining steps {pending} within joint limits")
    return tuple(plan)


def _diagnose(task: PlanningTask) -> str:
    """A sentence saying why no plan exists."""
    obj, moves = task.object, task.moves
    goal = task.goal
    o = obj.orientations
    c1 = task.initial_relative.indices[0]
    t1 = goal.targets[0]
    base_fixed = 1 not in moves.downstream and not moves.upstream
    if base_fixed and t1 is not None and t1 != c1:
        return (
            f"the goal needs the base link l1 to turn (θ1 from {o.angle(c1)} to {o.angle(t1)} deg) "
            "but the object is free and only downstream rotations are allowed: allow upstream "
            "rotations (--upstream) or anchor the object (--anchored)"
        )
    return "no sequence of rotations within the joint limits reaches the goal"
