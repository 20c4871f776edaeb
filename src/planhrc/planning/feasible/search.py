"""A* over feasible motions (bounded by an incumbent), and the greedy search for some plan."""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Callable

from planhrc.model.rotation import MovingSide, Rotation
from planhrc.model.task import PlanningTask
from planhrc.planning.feasible.bound import UNREACHABLE, Bound
from planhrc.planning.feasible.orders import unfolds
from planhrc.planning.feasible.space import (
    FeasibleOutcome,
    Node,
    SearchStatus,
    Space,
    rotations_of,
    state_key,
    unwind,
)


def expand(
    space: Space, rotations: list[Rotation], node: Node, skip: Callable[[tuple[int, ...]], bool]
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


def materialise(space: Space, nodes: list[Node], node: Node) -> None:
    """Fill in a node's pose from its parent's (poses are computed only for nodes taken)."""
    if node.parent < 0 or node.step is None:
        return
    p = nodes[node.parent]
    up = node.step.moving is MovingSide.UPSTREAM
    angles, b = space.feasibility.rotated(
        p.angles, p.base, node.step.joint, space.degrees(p.rel, node.step), up
    )
    node.angles, node.base = angles, (float(b[0]), float(b[1]))


def astar(
    task: PlanningTask,
    space: Space,
    bound: Bound,
    deadline: float,
    node_limit: int,
    lower: int,
    incumbent: tuple[Rotation, ...] | None,
) -> FeasibleOutcome:
    """A* over feasible motions, looking only for plans shorter than the incumbent (if any):
    when none exists the incumbent is proven optimal."""
    upper = len(incumbent) if incumbent is not None else UNREACHABLE
    rotations = rotations_of(task)
    rel0 = task.initial_relative.indices
    angles0, base0 = space.pose(rel0, space.base0)
    nodes = [Node(rel0, angles0, base0, 0, -1, None, bound.state(rel0))]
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
        materialise(space, nodes, node)
        key = state_key(space, node.rel, node.base)
        if key in closed:
            continue
        closed.add(key)
        if f + neg_g == 0:  # h == 0: the goal holds
            return FeasibleOutcome(
                SearchStatus.OPTIMAL, unwind(nodes, idx), "", lower, False, expanded=pops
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
            if g + bound.value(hs) >= upper:
                continue  # cannot beat the incumbent (or cannot reach the goal at all)
            child = Node(nxt, node.angles, node.base, g, idx, rot, hs, checked)
            nodes.append(child)
            same = 0 if node.step is not None and node.step.joint == rot.joint else 1
            opening = 0 if unfolds(space, node.rel, rot, nxt) else 1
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


def greedy(
    task: PlanningTask,
    space: Space,
    bound: Bound,
    rotations: list[Rotation],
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
    seen: set[object] = {state_key(space, rel0, base0)}
    pops = 0

    def skip(nxt: tuple[int, ...]) -> bool:
        return not space.base_matters and nxt in seen

    while heap and time.perf_counter() < deadline:
        h, _, _, idx = heapq.heappop(heap)
        node = nodes[idx]
        materialise(space, nodes, node)
        pops += 1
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
        for rot, nxt, _deg in expand(space, rotations, node, skip):
            child = Node(nxt, node.angles, node.base, node.g + 1, idx, rot)
            child.hstate = bound.update(node.rel, nxt, rot, node.hstate)
            if bound.value(child.hstate) >= UNREACHABLE:
                continue
            if space.base_matters:
                materialise(space, nodes, child)
            key = state_key(space, nxt, child.base)
            if key in seen:
                continue
            seen.add(key)
            nodes.append(child)
            opening = 0 if unfolds(space, node.rel, rot, nxt) else 1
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
