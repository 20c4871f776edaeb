"""The feasible search's lower bound: per-joint step distances on each joint's fold-cut line.

A joint other than a free object's j1 may never fold flat back (|θr_k| = 180°) nor past its
``max_fold`` (docs/spec.md §8.2), at rest or during a motion. Its relative angle therefore lives on
the ring of O *cut* at the fold limit: a line (a path graph) from −max_fold to +max_fold. Every
feasible plan moves the joint along that line, so it needs at least the line distance to the joint's
target, which exceeds the ring distance whenever the short way round passes the fold. The search's
heuristic sums these distances (docs/feasibility.md proves it admissible and consistent).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Frame
from planhrc.model.rotation import Rotation
from planhrc.model.task import PlanningTask

#: The bound of a configuration from which some joint cannot reach its target at all.
UNREACHABLE = 1 << 20
# A fold or step is excluded only when it passes the limit by more than float error could explain,
# so the bound never excludes a motion the exact contact test would admit.
_SLACK = 1e-7


def _wrap(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0


def joint_line(obj: ArticulatedObject, k: int, fold: float) -> dict[int, list[int]]:
    """The fold-feasible neighbours of each index of joint jk (0-based ``k``): one step of its
    range that neither starts at nor passes a fold beyond ``fold`` degrees."""
    rng = obj.ranges[k]
    deg = [float(a) for a in obj.orientations.angles]
    out: dict[int, list[int]] = {}
    for x in rng.positions:
        here = _wrap(deg[x])
        out[x] = []
        if abs(here) > fold + _SLACK:
            continue
        for sign in (1, -1):
            y = rng.step(x, sign)
            if y is None:
                continue
            span = (deg[y] - deg[x]) % 360.0
            if sign < 0:
                span -= 360.0
            if abs(here + span) <= fold + _SLACK:
                out[x].append(y)
    return out


def line_distances(neighbours: dict[int, list[int]], target: int, m: int) -> list[int]:
    """Steps from every orientation index to ``target`` along the joint's line (UNREACHABLE
    for indices outside it or cut off from the target)."""
    dist = [UNREACHABLE] * m
    if target not in neighbours:
        return dist
    dist[target] = 0
    todo = deque([target])
    while todo:
        x = todo.popleft()
        for y in neighbours[x]:  # the line is symmetric: y → x is a step iff x → y is
            if dist[y] == UNREACHABLE:
                dist[y] = dist[x] + 1
                todo.append(y)
    return dist


class Bound:
    """A consistent lower bound on the steps still needed (one term per target or goal group).

    Relative targets count each joint's distance along its fold-cut line (``folds``: the
    geometry's limit per joint, inf where there is none; None: the abstract model, the ring).
    Absolute goals count, per group of joints between two fixed links, the ring distance of the
    group's summed angle."""

    def __init__(self, task: PlanningTask, folds: Sequence[float] | None = None):
        obj = task.object
        self.obj = obj
        self.m = obj.orientations.size
        goal = task.goal.to(Frame.RELATIVE) if task.goal.is_full else task.goal
        # (joints 0-based, target, group, distance table of a single joint or None)
        self.units: list[tuple[tuple[int, ...], int, bool, list[int] | None]] = []
        lines = [joint_line(obj, k, f) for k, f in enumerate(folds)] if folds is not None else None
        self.lines = lines
        if goal.frame is Frame.RELATIVE:
            for k, t in enumerate(goal.targets):
                if t is not None:
                    table = line_distances(lines[k], t, self.m) if lines is not None else None
                    self.units.append(((k,), t, False, table))
        else:
            prev_link, prev_val = 0, 0
            for link, t in enumerate(goal.targets, start=1):
                if t is None:
                    continue
                joints = tuple(range(prev_link, link))
                self.units.append((joints, (t - prev_val) % self.m, True, None))
                prev_link, prev_val = link, t
        self.first_unit = next((i for i, u in enumerate(self.units) if 0 in u[0]), None)
        self.upstream = task.moves.has_upstream
        self.unit_of = [-1] * obj.n
        for i, unit in enumerate(self.units):
            for j in unit[0]:
                self.unit_of[j] = i

    def _term(
        self, rel: tuple[int, ...], unit: tuple[tuple[int, ...], int, bool, list[int] | None]
    ) -> int:
        joints, target, group, table = unit
        m = self.m
        if group:
            r = (sum(rel[j] for j in joints) - target) % m
            return min(r, m - r)
        k = joints[0]
        if table is not None:
            return table[rel[k]]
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
        """The bound of a state (0 exactly when the goal holds; ≥ UNREACHABLE: a dead end)."""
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

    def blocked_joint(self, rel: tuple[int, ...]) -> int | None:
        """A joint (1-based) that cannot reach its target along its line from ``rel``, if any."""
        for unit in self.units:
            if not unit[2] and self._term(rel, unit) >= UNREACHABLE:
                return unit[0][0] + 1
        return None
