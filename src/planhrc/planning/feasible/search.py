"""A* over feasible motions (bounded by an incumbent), and the greedy search for some plan.

Both evaluate edges lazily: a child is pushed with its motion untested, and the motion is tested
(one call of :class:`~planhrc.planning.feasible.motion.MotionTest`) when the child is taken off
the open list. A* then runs on the graph of feasible motions, whose infeasible edges are found
before they are used, so its answer is the one eager A* gives (docs/feasibility.md).
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import time

from planhrc.model.configuration import Configuration, Goal
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.task import PlanningTask
from planhrc.planning.feasible.bound import UNREACHABLE, Bound
from planhrc.planning.feasible.space import (
    FeasibleOutcome,
    Node,
    SearchStatus,
    Space,
    Step,
    state_key,
    unwind,
)

# Children are pushed untested, so the open list outgrows the configurations taken; this bounds it.
_GENERATED_PER_POP = 4


def arrive(space: Space, nodes: list[Node], node: Node) -> bool:
    """Test the motion into a node (if not yet done) and fill in its pose: False when blocked."""
    if node.parent < 0 or node.step is None:
        return True
    p = nodes[node.parent]
    up = node.step.moving is MovingSide.UPSTREAM
    deg = space.degrees(p.rel, node.step)
    if not node.checked:
        if p.shape is None:
            p.shape = space.motion.shape(p.angles, p.base, p.rel)
        if not space.motion.clear(p.shape, p.angles, p.base, node.step.joint, deg, up):
            return False
        node.checked = True
    angles, b = space.feasibility.rotated(p.angles, p.base, node.step.joint, deg, up)
    node.angles, node.base = angles, (float(b[0]), float(b[1]))
    return True


def settle(space: Space, nodes: list[Node], node: Node, closed: set[object]) -> bool:
    """Arrive at a node taken off the open list and close its state: False when the motion into
    it is blocked or the state is closed already."""
    if not arrive(space, nodes, node):
        return False
    key = state_key(space, node.rel, node.base)
    if key in closed:
        return False
    closed.add(key)
    return True


def children(
    space: Space, bound: Bound, node: Node, closed: set[object]
) -> list[tuple[Step, tuple[int, ...], tuple[int, int]]]:
    """The steps out of a node that stay on every joint's line, with the bound's state after."""
    rel = node.rel
    out = []
    for st in space.steps:
        if len(st.changes) == 1:
            k, table = st.changes[0]
            x = rel[k]
            y = table[x]
            if y < 0:
                continue
            nxt = (*rel[:k], y, *rel[k + 1 :])
            if not space.base_matters and nxt in closed:
                continue
            u = bound.unit_of[k]
            dist = bound.units[u][3] if u >= 0 else None
            if u < 0:
                hs = node.hstate
            elif dist is not None:
                rest, first = node.hstate
                if u == bound.first_unit:
                    hs = (rest, first + dist[y] - dist[x])
                else:
                    hs = (rest + dist[y] - dist[x], first)
            else:
                hs = bound.update(rel, nxt, st.rotation, node.hstate)
        else:
            moved = list(rel)
            for k, table in st.changes:
                moved[k] = table[rel[k]]
            if min(moved[k] for k, _ in st.changes) < 0:
                continue
            nxt = tuple(moved)
            if not space.base_matters and nxt in closed:
                continue
            hs = bound.update(rel, nxt, st.rotation, node.hstate)
        out.append((st, nxt, hs))
    return out


def _budget(incumbent: tuple[Rotation, ...] | None, lower: int, pops: int) -> FeasibleOutcome:
    if incumbent is not None:
        reason = (
            f"search budget exceeded before optimality was proven (≥ {lower} steps; "
            f"{pops} configurations searched)"
        )
        return FeasibleOutcome(SearchStatus.FOUND, incumbent, reason, lower, False, expanded=pops)
    return no_plan_yet(lower, pops)


class AStar:
    """A resumable A* over feasible motions from the task's start (:meth:`run` takes up to a
    number of configurations off the open list and pauses)."""

    def __init__(self, task: PlanningTask, space: Space, bound: Bound):
        self.space, self.bound = space, bound
        rel0 = task.initial_relative.indices
        angles0, base0 = space.pose(rel0, space.base0)
        self.nodes = [Node(rel0, angles0, base0, 0, -1, None, bound.state(rel0))]
        self.open: list[tuple[int, int, int, int, int, int]] = [(bound(rel0), 0, 0, 0, 0, 0)]
        self.closed: set[object] = set()
        self.pops = 0

    @property
    def generated(self) -> int:
        """Nodes made so far (the open list's entries and the closed configurations)."""
        return len(self.nodes)

    def run(self, pops: int, deadline: float) -> tuple[Rotation, ...] | bool | None:
        """Search on: a shortest plan when a goal is taken off the open list, False when the list
        is empty (no feasible plan exists), None when paused after ``pops`` or at ``deadline``."""
        space, bound, nodes, closed, open_list = (
            self.space,
            self.bound,
            self.nodes,
            self.closed,
            self.open,
        )
        stop = self.pops + pops
        while open_list:
            if self.pops >= stop or (self.pops % 32 == 0 and time.perf_counter() > deadline):
                return None
            f, neg_g, _, _, _, idx = heapq.heappop(open_list)
            self.pops += 1
            node = nodes[idx]
            if not space.base_matters and node.rel in closed:
                continue
            if not settle(space, nodes, node, closed):
                continue
            if f + neg_g == 0:  # h == 0: the goal holds
                return unwind(nodes, idx)
            g = node.g + 1
            last = node.step.joint if node.step is not None else 0
            for st, nxt, hs in children(space, bound, node, closed):
                f_child = g + bound.value(hs)
                if f_child >= UNREACHABLE:
                    continue  # some joint can no longer reach its target
                nodes.append(Node(nxt, node.angles, node.base, g, idx, st.rotation, hs, False))
                same = 0 if st.rotation.joint == last else 1
                opening = 0 if st.opens[node.rel[st.joint]] else 1
                # Deepest first, then merged turns, unfolding, and the joint nearest the tip.
                entry = (f_child, -g, same, opening, -st.joint, len(nodes) - 1)
                heapq.heappush(open_list, entry)
        return False


def astar(
    task: PlanningTask,
    space: Space,
    bound: Bound,
    deadline: float,
    node_limit: int,
    lower: int,
) -> FeasibleOutcome:
    """One A* search from the task's start, to the end or to the budget (``node_limit``
    configurations taken, or the deadline)."""
    search = AStar(task, space, bound)
    return _outcome(search.run(node_limit, deadline), search.pops, lower, len(search.closed))


def _outcome(
    found: tuple[Rotation, ...] | bool | None, pops: int, lower: int, closed: int
) -> FeasibleOutcome:
    if found is None:
        return _budget(None, lower, pops)
    if found is False:
        return FeasibleOutcome(
            SearchStatus.UNSOLVABLE,
            None,
            "no sequence of collision-free rotations reaches the goal (every reachable feasible "
            f"configuration was searched: {closed})",
            lower,
            False,
            expanded=pops,
        )
    assert found is not True
    return FeasibleOutcome(SearchStatus.OPTIMAL, found, "", lower, False, expanded=pops)


def prove(
    task: PlanningTask,
    space: Space,
    bound: Bound,
    deadline: float,
    node_limit: int,
    lower: int,
    chunk: int = 64,
) -> FeasibleOutcome:
    """Shortest feasible plan by two resumable A* searches, from the start and — for a full
    goal — from the goal back to the start (motions are reversible, so a shortest plan back,
    reversed, is a shortest plan there), taking turns by ``chunk`` configurations, the one with
    the shorter open list first. Either finishing is a whole A* search, so its answer is a proof;
    a dive, or a plateau to exhaust, is often far cheaper from one end (docs/feasibility.md)."""
    searches: list[tuple[AStar, bool]] = [(AStar(task, space, bound), False)]
    back = reversed_task(task) if not space.base_matters else None
    if back is not None:
        back_bound = Bound(back, space.feasibility.fold_limits)
        searches.append((AStar(back, space, back_bound), True))
    while True:
        pops = sum(s.pops for s, _ in searches)
        generated = sum(s.generated for s, _ in searches)
        if pops >= node_limit or generated > _GENERATED_PER_POP * node_limit:
            return _budget(None, lower, pops)
        if time.perf_counter() > deadline:
            return _budget(None, lower, pops)
        search, backwards = min(searches, key=lambda sb: len(sb[0].open))
        found = search.run(min(chunk, node_limit - pops), deadline)
        if found is None:
            continue
        if backwards and found is not False:
            assert found is not True
            found = reverse_plan(found)
        pops = sum(s.pops for s, _ in searches)
        return _outcome(found, pops, lower, len(search.closed))


def reversed_task(task: PlanningTask) -> PlanningTask | None:
    """The task from its (full) goal back to its start, or None for a partial goal."""
    if not task.goal.is_full:
        return None
    goal = task.goal
    start = Configuration(task.object, goal.frame, goal.full_indices())
    return dataclasses.replace(task, initial=start, goal=Goal.of(task.initial))


def reverse_plan(plan: tuple[Rotation, ...]) -> tuple[Rotation, ...]:
    """The plan that undoes ``plan``: its steps in reverse order, each the other way."""
    flip = {
        Direction.CLOCKWISE: Direction.ANTICLOCKWISE,
        Direction.ANTICLOCKWISE: Direction.CLOCKWISE,
    }
    return tuple(Rotation(r.joint, flip[r.direction], r.moving) for r in reversed(plan))


def greedy(
    task: PlanningTask,
    space: Space,
    bound: Bound,
    lower: int,
    pops_before: int,
    deadline: float,
) -> FeasibleOutcome:
    """Greedy best-first search for some feasible plan after A*'s budget ran out (not optimal)."""
    rel0 = task.initial_relative.indices
    angles0, base0 = space.pose(rel0, space.base0)
    nodes = [Node(rel0, angles0, base0, 0, -1, None, bound.state(rel0))]
    counter = itertools.count()
    heap: list[tuple[int, int, int, int]] = [(bound(rel0), 0, next(counter), 0)]
    closed: set[object] = set()
    pops = 0
    while heap and time.perf_counter() < deadline:
        h, _, _, idx = heapq.heappop(heap)
        node = nodes[idx]
        if not space.base_matters and node.rel in closed:
            continue
        pops += 1
        if not settle(space, nodes, node, closed):
            continue
        if h == 0:
            return FeasibleOutcome(
                SearchStatus.FOUND,
                unwind(nodes, idx),
                f"search budget exceeded before optimality was proven (≥ {lower} steps; "
                f"{pops_before} configurations searched)",
                lower,
                False,
                expanded=pops_before + pops,
            )
        for st, nxt, hs in children(space, bound, node, closed):
            if bound.value(hs) >= UNREACHABLE:
                continue
            nodes.append(Node(nxt, node.angles, node.base, node.g + 1, idx, st.rotation, hs, False))
            opening = 0 if st.opens[node.rel[st.joint]] else 1
            heapq.heappush(heap, (bound.value(hs), opening, next(counter), len(nodes) - 1))
    return no_plan_yet(lower, pops_before + pops)


def no_plan_yet(lower: int, expanded: int) -> FeasibleOutcome:
    """The budget ran out before any feasible plan was found."""
    return FeasibleOutcome(
        SearchStatus.TIMEOUT,
        None,
        f"search budget exceeded: no feasible plan found yet (≥ {lower} steps needed)",
        lower,
        False,
        expanded=expanded,
    )
