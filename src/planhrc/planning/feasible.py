"""The shortest physically feasible plan (SPEC §8): A* over configurations, exact lower bounds.

Search (docs/feasibility.md): the collision-ignoring optimum of :mod:`planhrc.planning.exact` is a
lower bound on every feasible plan, so when its own plan is feasible it is returned at once, proven
optimal. Otherwise A* searches the configurations with unit step costs and a consistent heuristic
(``_Bound``: the per-joint — or, for absolute goals, per-group — step distances, which is the
collision-ignoring optimum itself for downstream-only rotations), with depth-first tie-breaking and
lazy edge evaluation: a motion is checked for contact only when its end is taken off the open list,
which keeps A*'s optimality (the search is A* on the graph of feasible motions, whose infeasible
edges are discovered before they are used). A plan is proven optimal when A* pops it; when the
budget runs out, a greedy search supplies the best feasible plan it finds, marked not proven.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from planhrc.model.configuration import Configuration, Frame
from planhrc.model.geometry import Contact, Feasibility
from planhrc.model.rotation import Direction, MovingSide, Rotation, replay
from planhrc.model.sweep import Array
from planhrc.planning.exact import plan_exact
from planhrc.planning.task import PlanningTask

#: Default cap on configurations A* takes off its open list (memory guard).
NODE_LIMIT = 400_000


class SearchStatus(StrEnum):
    """How a feasibility search ended."""

    OPTIMAL = "optimal"
    FOUND = "found"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class FeasibleOutcome:
    """The result of a feasible search, with what it learnt about the collision-ignoring optimum."""

    status: SearchStatus
    plan: tuple[Rotation, ...] | None
    reason: str = ""
    relaxed_length: int | None = None
    relaxed_feasible: bool | None = None
    contact: Contact | None = None
    expanded: int = 0

    @property
    def optimal(self) -> bool:
        """True when the plan is proven shortest among feasible plans."""
        return self.status is SearchStatus.OPTIMAL


@dataclass(frozen=True)
class StepCheck:
    """The first infeasible step of a plan (index into the plan; -1 = the initial state)."""

    index: int
    contact: Contact


def check_plan(
    feasibility: Feasibility, initial: Configuration, plan: tuple[Rotation, ...]
) -> StepCheck | None:
    """The first state or motion along the plan that is infeasible, or None when all are."""
    space = _Space(feasibility, initial)
    angles, base = space.pose(initial.to(Frame.RELATIVE).indices, space.base0)
    contact = feasibility.state_contact(angles, base)
    if contact is not None:
        return StepCheck(-1, contact)
    rel = initial.to(Frame.RELATIVE).indices
    for i, rot in enumerate(plan):
        nxt = space.apply(rel, rot)
        if nxt is None:
            raise ValueError(f"step {i + 1} ({rot.describe()}) leaves a joint's range")
        degrees = space.degrees(rel, rot)
        contact = feasibility.motion_contact(
            angles, base, rot.joint, degrees, rot.moving is MovingSide.UPSTREAM, check_start=False
        )
        if contact is not None:
            return StepCheck(i, contact)
        angles, b = feasibility.rotated(
            angles, base, rot.joint, degrees, rot.moving is MovingSide.UPSTREAM
        )
        base = (float(b[0]), float(b[1]))
        rel = nxt
    return None


class _Space:
    """Index arithmetic of the task's configurations and the motions between them."""

    def __init__(self, feasibility: Feasibility, initial: Configuration):
        obj = feasibility.object
        self.obj = obj
        self.feasibility = feasibility
        self.base0 = feasibility.geometry.base
        o = obj.orientations
        self.deg = np.array([float(a) for a in o.angles])
        self.m = o.size
        self.initial = initial
        self.base_matters = False  # True when upstream turns move j1 within a workspace

    def pose(
        self, rel: tuple[int, ...], base: tuple[float, float]
    ) -> tuple[Array, tuple[float, float]]:
        """Absolute angles (degrees) of a relative configuration; the base as given."""
        return np.mod(np.cumsum(self.deg[list(rel)]), 360.0), base

    def apply(self, rel: tuple[int, ...], rot: Rotation) -> tuple[int, ...] | None:
        """The relative indices after one step, or None when it leaves a range."""
        out = list(rel)
        for k, d in rot.relative_delta().items():
            nxt = self.obj.ranges[k - 1].step(rel[k - 1], d)
            if nxt is None:
                return None
            out[k - 1] = nxt
        return tuple(out)

    def degrees(self, rel: tuple[int, ...], rot: Rotation) -> float:
        """The signed angle the moving side turns by in this step."""
        k = 1 if rot.moving is MovingSide.UPSTREAM else rot.joint
        cur = rel[k - 1]
        nxt = self.obj.ranges[k - 1].step(cur, rot.direction.sign)
        assert nxt is not None
        span = (self.deg[nxt] - self.deg[cur]) % 360.0
        return float(span if rot.direction is Direction.CLOCKWISE else span - 360.0)


class _Bound:
    """A consistent lower bound on the steps still needed (one unit per target or goal group)."""

    def __init__(self, task: PlanningTask):
        obj = task.object
        self.obj = obj
        self.m = obj.orientations.size
        goal = task.goal.to(Frame.RELATIVE) if task.goal.is_full else task.goal
        self.units: list[tuple[tuple[int, ...], int, bool]] = []  # (joints 0-based, target, group)
        if goal.frame is Frame.RELATIVE:
            for k, t in enumerate(goal.targets):
                if t is not None:
                    self.units.append(((k,), t, False))
        else:
            prev_link, prev_val = 0, 0
            for link, t in enumerate(goal.targets, start=1):
                if t is None:
                    continue
                joints = tuple(range(prev_link, link))
                self.units.append((joints, (t - prev_val) % self.m, True))
                prev_link, prev_val = link, t
        self.first_unit = next((i for i, u in enumerate(self.units) if 0 in u[0]), None)
        self.upstream = task.moves.has_upstream
        self.unit_of = [-1] * obj.n
        for i, (joints, _, _) in enumerate(self.units):
            for j in joints:
                self.unit_of[j] = i

    def _term(self, rel: tuple[int, ...], unit: tuple[tuple[int, ...], int, bool]) -> int:
        joints, target, group = unit
        m = self.m
        if group:
            r = (sum(rel[j] for j in joints) - target) % m
            return min(r, m - r)
        k = joints[0]
        rng = self.obj.ranges[k]
        if rng.circular:
            r = (rel[k] - target) % m
            return min(r, m - r)
        return abs(rng.position(rel[k]) - rng.position(target))

    def state(self, rel: tuple[int, ...]) -> tuple[int, int]:
        """(sum of the terms of the units without j1, the term of j1's unit)."""
        terms = [self._term(rel, u) for u in self.units]
        first = terms[self.first_unit] if self.first_unit is not None else 0
        return sum(terms) - first, first

    def value(self, state: tuple[int, int]) -> int:
        """The bound of a state (0 exactly when the goal holds)."""
        rest, first = state
        return max(rest, first) if self.upstream else rest + first

    def update(
        self, rel: tuple[int, ...], nxt: tuple[int, ...], rot: Rotation, state: tuple[int, int]
    ) -> tuple[int, int]:
        """The state after one step that changed only the joints the rotation touches."""
        rest, first = state
        seen = set()
        for k in rot.relative_delta():
            u = self.unit_of[k - 1]
            if u < 0 or u in seen:
                continue
            seen.add(u)
            diff = self._term(nxt, self.units[u]) - self._term(rel, self.units[u])
            if u == self.first_unit:
                first += diff
            else:
                rest += diff
        return rest, first

    def __call__(self, rel: tuple[int, ...]) -> int:
        """The bound at a configuration (0 exactly when the goal holds)."""
        return self.value(self.state(rel))


def _rotations(task: PlanningTask) -> list[Rotation]:
    """Every rotation the task's motion model admits."""
    out = []
    for k in sorted(task.moves.downstream):
        for d in Direction:
            out.append(Rotation(k, d, MovingSide.DOWNSTREAM))
    for k in sorted(task.moves.upstream):
        for d in Direction:
            out.append(Rotation(k, d, MovingSide.UPSTREAM))
    return out


@dataclass
class _Node:
    rel: tuple[int, ...]
    angles: Array
    base: tuple[float, float]
    g: int
    parent: int
    step: Rotation | None
    hstate: tuple[int, int] = (0, 0)
    checked: bool = True  # False: the motion into this node is still to be tested


def plan_feasible(
    task: PlanningTask,
    feasibility: Feasibility,
    timeout_s: float = 10.0,
    node_limit: int = NODE_LIMIT,
) -> FeasibleOutcome:
    """The shortest plan whose every state and motion is feasible, or why there is none."""
    out = _plan_feasible(task, feasibility, timeout_s, node_limit)
    if out.plan is not None:
        # Every answer is re-checked from scratch: it reaches the goal, and is free of contacts.
        final = replay(task.initial, out.plan)[-1]
        if not task.goal.satisfied_by(final):
            raise AssertionError(f"feasible search returned a plan ending at {final.describe()}")
        if out.status is SearchStatus.OPTIMAL and out.relaxed_length is not None:
            assert len(out.plan) >= out.relaxed_length
    return out


def _plan_feasible(
    task: PlanningTask, feasibility: Feasibility, timeout_s: float, node_limit: int
) -> FeasibleOutcome:
    deadline = time.perf_counter() + max(0.0, timeout_s)
    relaxed = plan_exact(task)
    if relaxed.plan is None:
        return FeasibleOutcome(SearchStatus.UNSOLVABLE, None, relaxed.reason)
    space = _Space(feasibility, task.initial)
    space.base_matters = task.moves.has_upstream and feasibility.geometry.has_workspace
    rel0 = task.initial_relative.indices
    angles0, base0 = space.pose(rel0, space.base0)
    contact = feasibility.state_contact(angles0, base0)
    if contact is not None:
        return FeasibleOutcome(
            SearchStatus.UNSOLVABLE,
            None,
            f"the initial configuration is infeasible: {contact.describe()}",
            len(relaxed.plan),
            None,
            contact,
        )
    if task.goal.is_full and not space.base_matters:
        goal_rel = task.goal.to(Frame.RELATIVE).full_indices()
        ga, gb = space.pose(goal_rel, space.base0)
        contact = feasibility.state_contact(ga, gb)
        if contact is not None:
            return FeasibleOutcome(
                SearchStatus.UNSOLVABLE,
                None,
                f"the goal configuration is infeasible: {contact.describe()}",
                len(relaxed.plan),
                None,
                contact,
            )
    lower = len(relaxed.plan)
    if check_plan(feasibility, task.initial, relaxed.plan) is None:
        return FeasibleOutcome(SearchStatus.OPTIMAL, relaxed.plan, "", lower, True)
    for order in _reorderings(space, rel0, relaxed.plan):
        if time.perf_counter() > deadline:
            break
        if check_plan(feasibility, task.initial, order) is None:
            return FeasibleOutcome(SearchStatus.OPTIMAL, order, "", lower, False)
    # Anytime: a greedy plan first (an upper bound), then A* to prove it or find a shorter one.
    bound, rotations = _Bound(task), _rotations(task)
    now = time.perf_counter()
    slice_s = 0.2 * max(0.0, deadline - now)
    first = _greedy(task, space, bound, rotations, lower, 0, now + slice_s)
    via = _via_straight(task, space)
    if via is not None and (first.plan is None or len(via) < len(first.plan)):
        first = dataclasses.replace(first, plan=via)
    if first.plan is not None and len(first.plan) == lower:
        return FeasibleOutcome(
            SearchStatus.OPTIMAL, first.plan, "", lower, False, expanded=first.expanded
        )
    out = _astar(task, space, deadline - slice_s, node_limit, lower, first.plan)
    if out.status is not SearchStatus.TIMEOUT or out.plan is not None:
        return out
    late = _greedy(task, space, bound, rotations, lower, out.expanded, deadline)
    return late if late.plan is not None else out


def _via_straight(task: PlanningTask, space: _Space) -> tuple[Rotation, ...] | None:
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


def _turn_heading(task: PlanningTask, space: _Space, frm: int, to: int) -> list[Rotation]:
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
    task: PlanningTask, space: _Space, rel: tuple[int, ...], order: list[int], zero: int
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


def check_plan_from(
    feas: Feasibility,
    space: _Space,
    rel: tuple[int, ...],
    angles: Array,
    base: tuple[float, float],
    plan: tuple[Rotation, ...],
) -> bool:
    """True when every motion of the plan from a feasible state is free of contacts."""
    for rot in plan:
        nxt = space.apply(rel, rot)
        if nxt is None:
            return False
        deg = space.degrees(rel, rot)
        up = rot.moving is MovingSide.UPSTREAM
        if feas.motion_contact(angles, base, rot.joint, deg, up, check_start=False) is not None:
            return False
        angles, b = feas.rotated(angles, base, rot.joint, deg, up)
        base = (float(b[0]), float(b[1]))
        rel = nxt
    return True


def _ways(space: _Space, k: int, frm: int, to: int) -> list[list[Rotation]]:
    """The shorter and the longer way for joint jk from ``frm`` to ``to`` (one for bounded)."""
    short = _joint_steps(space, k, frm, to)
    rng = space.obj.ranges[k - 1]
    if not short or not rng.circular:
        return [short] if short else []
    rot = short[0]
    longer = [Rotation(k, _flip(rot.direction), MovingSide.DOWNSTREAM)] * (rng.size - len(short))
    return [short, longer]


def _joint_steps(space: _Space, k: int, frm: int, to: int) -> list[Rotation]:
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


def _unfolds(space: _Space, rel: tuple[int, ...], rot: Rotation, nxt: tuple[int, ...]) -> bool:
    """True when the step brings its joint closer to straight (|θr_k| shrinks)."""
    k = rot.joint - 1
    return _fold(space.deg[nxt[k]]) < _fold(space.deg[rel[k]])


def _fold(deg: float) -> float:
    return abs((deg + 180.0) % 360.0 - 180.0)


def _reorderings(
    space: _Space, rel0: tuple[int, ...], plan: tuple[Rotation, ...]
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
        (unfold if _unfolds(space, rel, rot, nxt) else fold).setdefault(rot.joint, []).append(rot)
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


def _within_ranges(space: _Space, rel: tuple[int, ...], plan: tuple[Rotation, ...]) -> bool:
    for rot in plan:
        nxt = space.apply(rel, rot)
        if nxt is None:
            return False
        rel = nxt
    return True


def _key(space: _Space, rel: tuple[int, ...], base: tuple[float, float]) -> object:
    """A state's identity: the configuration, and where j1 is when a workspace makes that matter."""
    if space.base_matters:
        return (rel, round(base[0], 7), round(base[1], 7))
    return rel


def _expand(
    space: _Space, rotations: list[Rotation], node: _Node, skip: Callable[[tuple[int, ...]], bool]
) -> list[tuple[Rotation, tuple[int, ...], float]]:
    """The feasible motions out of a (feasible) node: one batch of contact tests for all."""
    cands: list[tuple[Rotation, tuple[int, ...], float]] = []
    for rot in rotations:
        nxt = space.apply(node.rel, rot)
        if nxt is None or skip(nxt):
            continue
        cands.append((rot, nxt, space.degrees(node.rel, rot)))
    if not cands:
        return []
    clear = space.feasibility.motions_clear(
        node.angles,
        node.base,
        [r.joint for r, _, _ in cands],
        [d for _, _, d in cands],
        [r.moving is MovingSide.UPSTREAM for r, _, _ in cands],
    )
    return [c for c, ok in zip(cands, clear, strict=True) if ok]


def _materialise(space: _Space, nodes: list[_Node], node: _Node) -> None:
    """Fill in a node's pose from its parent's (poses are computed only for nodes taken)."""
    if node.parent < 0 or node.step is None:
        return
    p = nodes[node.parent]
    up = node.step.moving is MovingSide.UPSTREAM
    angles, b = space.feasibility.rotated(
        p.angles, p.base, node.step.joint, space.degrees(p.rel, node.step), up
    )
    node.angles, node.base = angles, (float(b[0]), float(b[1]))


def _astar(
    task: PlanningTask,
    space: _Space,
    deadline: float,
    node_limit: int,
    lower: int,
    incumbent: tuple[Rotation, ...] | None,
) -> FeasibleOutcome:
    """A* over feasible motions, looking only for plans shorter than the incumbent (if any):
    when none exists the incumbent is proven optimal."""
    upper = len(incumbent) if incumbent is not None else None
    bound = _Bound(task)
    rotations = _rotations(task)
    rel0 = task.initial_relative.indices
    angles0, base0 = space.pose(rel0, space.base0)
    nodes = [_Node(rel0, angles0, base0, 0, -1, None, bound.state(rel0))]
    counter = itertools.count()
    open_list: list[tuple[int, int, int, int, int, int]] = [(bound(rel0), 0, 0, 0, 0, 0)]
    closed: set[object] = set()
    pops = 0

    def skip(nxt: tuple[int, ...]) -> bool:
        return not space.base_matters and nxt in closed

    while open_list:
        f, neg_g, _, _, _, idx = heapq.heappop(open_list)
        pops += 1
        if (pops % 32 == 0 and time.perf_counter() > deadline) or pops > node_limit:
            reason = (
                f"search budget exceeded before optimality was proven (≥ {lower} steps; "
                f"{pops} configurations searched)"
            )
            if incumbent is not None:
                return FeasibleOutcome(
                    SearchStatus.FOUND, incumbent, reason, lower, False, expanded=pops
                )
            return FeasibleOutcome(
                SearchStatus.TIMEOUT,
                None,
                f"search budget exceeded: no feasible plan found yet (≥ {lower} steps needed)",
                lower,
                False,
                expanded=pops,
            )
        node = nodes[idx]
        if not space.base_matters and node.rel in closed:
            continue
        if not node.checked:
            p, step = nodes[node.parent], node.step
            assert step is not None
            up = step.moving is MovingSide.UPSTREAM
            deg = space.degrees(p.rel, step)
            if space.feasibility.motion_contact(
                p.angles, p.base, step.joint, deg, up, check_start=False
            ):
                continue
        _materialise(space, nodes, node)
        key = _key(space, node.rel, node.base)
        if key in closed:
            continue
        closed.add(key)
        if f + neg_g == 0:  # h == 0: the goal holds
            return FeasibleOutcome(
                SearchStatus.OPTIMAL, _unwind(nodes, idx), "", lower, False, expanded=pops
            )
        g = node.g + 1
        h_here = f + neg_g
        progress: list[tuple[Rotation, tuple[int, ...], tuple[int, int]]] = []
        detours: list[tuple[Rotation, tuple[int, ...], tuple[int, int]]] = []
        for rot in rotations:
            nxt = space.apply(node.rel, rot)
            if nxt is None or skip(nxt):
                continue
            hs = bound.update(node.rel, nxt, rot, node.hstate)
            (progress if bound.value(hs) < h_here else detours).append((rot, nxt, hs))
        # Steps towards the goal are tested at once (A* takes most of them); detours lazily.
        clear = space.feasibility.motions_clear(
            node.angles,
            node.base,
            [r.joint for r, _, _ in progress],
            [space.degrees(node.rel, r) for r, _, _ in progress],
            [r.moving is MovingSide.UPSTREAM for r, _, _ in progress],
        )
        children = [(c, True) for c, ok in zip(progress, clear, strict=True) if ok]
        children += [(c, False) for c in detours]
        for (rot, nxt, hs), checked in children:
            if upper is not None and g + bound.value(hs) >= upper:
                continue  # cannot beat the incumbent
            child = _Node(nxt, node.angles, node.base, g, idx, rot, hs, checked)
            nodes.append(child)
            same = 0 if node.step is not None and node.step.joint == rot.joint else 1
            opening = 0 if _unfolds(space, node.rel, rot, nxt) else 1
            entry = (g + bound.value(hs), -g, opening, same, next(counter), len(nodes) - 1)
            heapq.heappush(open_list, entry)
    if incumbent is not None:
        return FeasibleOutcome(SearchStatus.OPTIMAL, incumbent, "", lower, False, expanded=pops)
    return FeasibleOutcome(
        SearchStatus.UNSOLVABLE,
        None,
        "no sequence of collision-free rotations reaches the goal (every reachable feasible "
        f"configuration was searched: {len(closed)})",
        lower,
        False,
        expanded=pops,
    )


def _greedy(
    task: PlanningTask,
    space: _Space,
    bound: _Bound,
    rotations: list[Rotation],
    lower: int,
    pops_before: int,
    deadline: float,
) -> FeasibleOutcome:
    """Greedy best-first search for some feasible plan after A*'s budget ran out (not optimal)."""
    rel0 = task.initial_relative.indices
    angles0, base0 = space.pose(rel0, space.base0)
    nodes = [_Node(rel0, angles0, base0, 0, -1, None, bound.state(rel0))]
    counter = itertools.count()
    heap: list[tuple[int, int, int, int]] = [(bound(rel0), 0, next(counter), 0)]
    seen: set[object] = {_key(space, rel0, base0)}
    pops = 0

    def skip(nxt: tuple[int, ...]) -> bool:
        return not space.base_matters and nxt in seen

    while heap and time.perf_counter() < deadline:
        h, _, _, idx = heapq.heappop(heap)
        node = nodes[idx]
        _materialise(space, nodes, node)
        pops += 1
        if h == 0:
            return FeasibleOutcome(
                SearchStatus.FOUND,
                _unwind(nodes, idx),
                f"search budget exceeded before optimality was proven (≥ {lower} steps; "
                f"{pops_before} configurations searched)",
                lower,
                False,
                expanded=pops_before + pops,
            )
        for rot, nxt, _deg in _expand(space, rotations, node, skip):
            child = _Node(nxt, node.angles, node.base, node.g + 1, idx, rot)
            child.hstate = bound.update(node.rel, nxt, rot, node.hstate)
            if space.base_matters:
                _materialise(space, nodes, child)
            key = _key(space, nxt, child.base)
            if key in seen:
                continue
            seen.add(key)
            nodes.append(child)
            opening = 0 if _unfolds(space, node.rel, rot, nxt) else 1
            heapq.heappush(
                heap, (bound.value(child.hstate), opening, next(counter), len(nodes) - 1)
            )
    return FeasibleOutcome(
        SearchStatus.TIMEOUT,
        None,
        f"search budget exceeded: no feasible plan found yet (≥ {lower} steps needed)",
        lower,
        False,
        expanded=pops_before + pops,
    )


def _unwind(nodes: list[_Node], idx: int) -> tuple[Rotation, ...]:
    steps: list[Rotation] = []
    while idx > 0:
        node = nodes[idx]
        assert node.step is not None
        steps.append(node.step)
        idx = node.parent
    return tuple(reversed(steps))
