"""Plans found without search: plans as long as the lower bound (the collision-ignoring optimum's
steps, or each joint's way along its fold-cut line, in a few orders), and the natural detour
through the straight chain (straighten, turn, fold into the goal)."""

from __future__ import annotations

from collections.abc import Iterator

from planhrc.model.configuration import Frame
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.task import PlanningTask
from planhrc.planning.feasible.bound import Bound
from planhrc.planning.feasible.space import Space, check_plan, check_plan_from


def shortest_candidates(
    task: PlanningTask, space: Space, bound: Bound, relaxed: tuple[Rotation, ...], lower: int
) -> Iterator[tuple[Rotation, ...]]:
    """Plans of exactly ``lower`` steps (so optimal when feasible), the DP's own plan excluded:
    its steps in other orders, and the joints' ways along their lines in several orders."""
    rel0 = task.initial_relative.indices
    seen = {relaxed}
    bases = [relaxed] if len(relaxed) == lower else []
    line = line_plan(task, bound)
    if line is not None and len(line) == lower:
        bases.append(line)
    for base in bases:
        for order in (base, *reorderings(space, rel0, base)):
            if order not in seen:
                seen.add(order)
                yield order


def line_plan(task: PlanningTask, bound: Bound) -> tuple[Rotation, ...] | None:
    """Each targeted joint along its fold-cut line to its target (downstream, j1 first), when
    the goal is relative and every joint that must turn may turn downstream; else None."""
    if bound.lines is None:
        return None
    rel = task.initial_relative.indices
    steps: list[Rotation] = []
    for joints, _target, group, table in bound.units:
        if group or table is None:
            return None
        k = joints[0]
        x = rel[k]
        if table[x] > 0 and k + 1 not in task.moves.downstream:
            return None
        rng = task.object.ranges[k]
        while table[x] > 0:
            for sign in (1, -1):
                y = rng.step(x, sign)
                if y is not None and y in bound.lines[k][x] and table[y] == table[x] - 1:
                    steps.append(Rotation(k + 1, Direction.of_sign(sign)))
                    x = y
                    break
            else:
                return None
    return tuple(steps)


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
                if check_plan_from(feas, space, rel, angles, base, plan):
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


def unfolds(space: Space, rel: tuple[int, ...], rot: Rotation, nxt: tuple[int, ...]) -> bool:
    """True when the step brings its joint closer to straight (|θr_k| shrinks)."""
    k = rot.joint - 1
    return _fold(space.deg[nxt[k]]) < _fold(space.deg[rel[k]])


def _fold(deg: float) -> float:
    return abs((deg + 180.0) % 360.0 - 180.0)


def reorderings(
    space: Space, rel0: tuple[int, ...], plan: tuple[Rotation, ...]
) -> list[tuple[Rotation, ...]]:
    """The collision-ignoring optimum's steps in other orders (each as short, so optimal if
    feasible): every joint first unfolds towards straight, then folds to its goal, joints taken
    tip first or base first in each phase, and the whole joint blocks tip first."""
    unfold: dict[int, list[Rotation]] = {}
    fold: dict[int, list[Rotation]] = {}
    rel = rel0
    for rot in plan:
        nxt = space.apply(rel, rot)
        if nxt is None:
            return []
        (unfold if unfolds(space, rel, rot, nxt) else fold).setdefault(rot.joint, []).append(rot)
        rel = nxt
    joints = sorted(set(unfold) | set(fold))
    blocks: dict[int, list[Rotation]] = {}
    for rot in plan:
        blocks.setdefault(rot.joint, []).append(rot)
    orders = []
    backwards = joints[::-1]  # a list: a reversed() iterator would be empty when reused
    for first in (backwards, joints):
        for second in (joints, backwards):
            a = [r for k in first for r in unfold.get(k, [])]
            b = [r for k in second for r in fold.get(k, [])]
            orders.append(tuple(a + b))
    orders.append(tuple(r for k in reversed(joints) for r in blocks[k]))
    out: list[tuple[Rotation, ...]] = []
    for o in orders:
        if o != plan and o not in out and _within_ranges(space, rel0, o):
            out.append(o)
    return out


def _within_ranges(space: Space, rel: tuple[int, ...], plan: tuple[Rotation, ...]) -> bool:
    for rot in plan:
        nxt = space.apply(rel, rot)
        if nxt is None:
            return False
        rel = nxt
    return True
