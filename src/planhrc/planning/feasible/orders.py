"""A plan found without search when the search's budget runs out: the natural detour through the
straight chain (straighten, turn, fold into the goal)."""

from __future__ import annotations

from planhrc.model.configuration import Frame
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.task import PlanningTask
from planhrc.planning.feasible.space import Space, check_plan, check_plan_from


def via_straight(task: PlanningTask, space: Space) -> tuple[Rotation, ...] | None:
    """A natural feasible plan when one is quickly found: straighten the chain (every joint to 0,
    base side first or tip first), turn j1 if needed, then fold it into the goal (the reverse of
    straightening the goal). None when the goal is partial or no such plan is free of contacts."""
    if not task.goal.is_full:
        return None
    start = task.initial_relative.indices
    goal = task.goal.to(Frame.RELATIVE).full_indices()
    zero = space.obj.orientations.index(0) if 0 in space.obj.orientations.angles else None
    if zero is None:
        return None
    for order in (range(2, space.obj.n + 1), range(space.obj.n, 1, -1)):
        out = _straighten(task, space, start, list(order), zero)
        back = _straighten(task, space, goal, list(order), zero)
        if out is None or back is None:
            continue
        turn: list[Rotation] = []
        if start[0] != goal[0]:
            turn = _turn_heading(task, space, start[0], goal[0])
            if not turn:
                return None
        undo = [Rotation(r.joint, _flip(r.direction), r.moving) for r in reversed(back)]
        plan = tuple(out + turn + undo)
        if check_plan(space.feasibility, task.initial, plan) is None:
            return plan
    return None


def _turn_heading(task: PlanningTask, space: Space, frm: int, to: int) -> list[Rotation]:
    """Steps turning the straight chain's heading θr_1: about j1 when it is a joint (anchored), else
    by pairs about j2 — l1 upstream, then l2..ln downstream — which keep the chain straight."""
    if 1 in task.moves.downstream:
        return _joint_steps(space, 1, frm, to)
    if 2 not in task.moves.upstream or 2 not in task.moves.downstream:
        return []
    base_steps = _joint_steps(space, 1, frm, to) if space.obj.ranges[0].circular else []
    out: list[Rotation] = []
    for step in base_steps:
        out += [Rotation(2, step.direction, MovingSide.UPSTREAM), Rotation(2, step.direction)]
    return out


def _straighten(
    task: PlanningTask, space: Space, rel: tuple[int, ...], order: list[int], zero: int
) -> list[Rotation] | None:
    """Steps taking joints j2..jn to 0: repeatedly the first joint (in ``order``) whose whole turn
    to 0 — the shorter way, else the longer — is free of contacts; else one step that unfolds
    some joint. None when stuck."""
    feas = space.feasibility
    angles, base = space.pose(rel, space.base0)
    steps: list[Rotation] = []
    for _ in range(4 * space.obj.n * space.m):
        todo = [k for k in order if rel[k - 1] != zero]
        if not todo:
            return steps
        if any(k not in task.moves.downstream for k in todo):
            return None
        moved = False
        for k in todo:
            for way in _ways(space, k, rel[k - 1], zero):
                plan = tuple(way)
                if check_plan_from(space, rel, angles, base, plan):
                    for rot in plan:
                        deg = space.degrees(rel, rot)
                        angles, b = feas.rotated(angles, base, rot.joint, deg, False)
                        base = (float(b[0]), float(b[1]))
                        nxt = space.apply(rel, rot)
                        assert nxt is not None
                        rel = nxt
                    steps += plan
                    moved = True
                    break
            if moved:
                break
        if not moved:
            return None
    return None


def _ways(space: Space, k: int, frm: int, to: int) -> list[list[Rotation]]:
    """The shorter and the longer way for joint jk from ``frm`` to ``to`` (one for bounded)."""
    short = _joint_steps(space, k, frm, to)
    rng = space.obj.ranges[k - 1]
    if not short or not rng.circular:
        return [short] if short else []
    rot = short[0]
    longer = [Rotation(k, _flip(rot.direction), MovingSide.DOWNSTREAM)] * (rng.size - len(short))
    return [short, longer]


def _joint_steps(space: Space, k: int, frm: int, to: int) -> list[Rotation]:
    """The fewest downstream steps taking joint jk from index ``frm`` to ``to`` within its range."""
    rng = space.obj.ranges[k - 1]
    if not rng.contains(to):
        return []
    if rng.circular:
        m = rng.size
        d = (rng.position(to) - rng.position(frm)) % m
        count, sign = (d, 1) if d <= m - d else (m - d, -1)
    else:
        diff = rng.position(to) - rng.position(frm)
        count, sign = abs(diff), (1 if diff > 0 else -1)
    return [Rotation(k, Direction.of_sign(sign), MovingSide.DOWNSTREAM)] * count


def _flip(d: Direction) -> Direction:
    return Direction.ANTICLOCKWISE if d is Direction.CLOCKWISE else Direction.CLOCKWISE
