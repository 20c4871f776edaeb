"""The coupled programme over units: each absolute group, or each lone joint, is one unit.

For a unit — the joints of one absolute group (between two specified links), or one joint
outside any group — let a_k = d_k − u_k be each joint's net change of position, A = Σ a_k and
U = Σ u_k. The goal allows a set S of totals A (a residue class mod |O| when the unit has a
circular joint, cut to the interval its arcs allow), and the fewest steps giving U are

    F(U) = |U| + min_{A ∈ S} |A + U|,

since Σ|u_k| ≥ |U| and Σ|d_k| ≥ |Σ d_k| = |A + U|, both bounds met by splitting A and U over
the joints with consistent signs (:func:`split`). So a group folds into one kernel over U, and
the programme is a chain of 1-D min-plus convolutions over Σu: |O|² per unit, where
:mod:`planhrc.planning.coupled` tracks the group's sum too, (|O| × |O|) cells per joint. That
programme stays for the motion models this one does not cover (:func:`applies`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import NamedTuple

from planhrc.model.task import PlanningTask
from planhrc.planning.targets import BIG, Deadline, Targets, base_steps, is_arc, signed_min

INF = float("inf")


class Span(NamedTuple):
    """The totals A a unit may reach: lo ≤ A ≤ hi and A ≡ res (mod period)."""

    lo: int
    hi: int
    res: int
    period: int

    def nearest(self, x: int) -> int | None:
        """The member closest to x (the lower one on a tie), or None if the span is empty."""
        y = min(max(x, self.lo), self.hi)
        below = y - (y - self.res) % self.period
        best: int | None = None
        for a in (below, below + self.period):
            if self.lo <= a <= self.hi and (best is None or abs(a - x) < abs(best - x)):
                best = a
        return best


class Unit(NamedTuple):
    """Joints whose steps the programme chooses together, the range of each a_k, their span."""

    joints: tuple[int, ...]
    bounds: tuple[tuple[int, int], ...]
    span: Span


def applies(task: PlanningTask, targets: Targets) -> bool:
    """True for the motion models of :meth:`MotionModel.for_object`: every jk (k ≥ 2) turns
    downstream, and upstream too when any joint does; and j1 is alone in its absolute group
    unless its range is a ring."""
    moves, n = task.moves, task.object.n
    joints = set(range(2, n + 1))
    if not joints <= moves.downstream:
        return False
    if moves.upstream and not joints <= moves.upstream:
        return False
    shares_base = any(targets.group_of[k - 1] == 0 for k in range(2, n + 1))
    if shares_base and not task.object.ranges[0].circular:
        return False
    m = task.object.orientations.size
    return all(r.circular or is_arc(r, m) for r in task.object.ranges)


def _bounds(task: PlanningTask, rel: tuple[int, ...], k: int) -> tuple[int, int]:
    """The range of a_k: unbounded on a ring, the positions left and right on an arc."""
    rng = task.object.ranges[k - 1]
    if rng.circular:
        return (-BIG, BIG)
    p = rng.position(rel[k - 1])
    return (-p, rng.size - 1 - p)


def first_group(task: PlanningTask, targets: Targets) -> Unit | None:
    """The joints after j1 in j1's absolute group (a goal that leaves l1 free), or None.

    Their upstream steps cancel in the group's sum (θr_1 gains what θr_k loses), so they do
    not take part in the programme over Σu: only their total downstream change meets j1's."""
    ks = [k for k in range(2, task.object.n + 1) if targets.group_of[k - 1] == 0]
    if not ks:
        return None
    rel = task.initial_relative.indices
    bs = [_bounds(task, rel, k) for k in ks]
    lo, hi = max(-BIG, sum(b[0] for b in bs)), min(BIG, sum(b[1] for b in bs))
    return Unit(tuple(ks), tuple(bs), Span(lo, hi, 0, 1))


def units_of(task: PlanningTask, targets: Targets) -> list[Unit] | None:
    """The units of j2..jn (free joints merged into one; j1's group apart, see
    :func:`first_group`), or None if a target is out of range."""
    obj, m = task.object, task.object.orientations.size
    rel = task.initial_relative.indices

    def bounds(k: int) -> tuple[int, int]:
        return _bounds(task, rel, k)

    units: list[Unit] = []
    free: list[int] = []
    groups: dict[int, list[int]] = {}
    for k in range(2, obj.n + 1):
        gid, tgt, rng = targets.group_of[k - 1], targets.relative[k - 1], obj.ranges[k - 1]
        if gid == 0:
            continue
        if gid > 0:
            groups.setdefault(gid, []).append(k)
        elif tgt is None:
            free.append(k)
        elif not rng.contains(tgt):
            return None
        elif rng.circular:
            units.append(Unit((k,), (bounds(k),), Span(-BIG, BIG, (tgt - rel[k - 1]) % m, m)))
        else:
            a = rng.position(tgt) - rng.position(rel[k - 1])
            units.append(Unit((k,), (bounds(k),), Span(a, a, 0, 1)))
    for gid, ks in sorted(groups.items()):
        units.append(_unit(ks, [bounds(k) for k in ks], targets.group_target[gid], rel, m))
    if free:  # free joints share the upstream count at |U| whichever takes it: one unit
        bs = [bounds(k) for k in free]
        lo = max(-BIG, sum(b[0] for b in bs))
        hi = min(BIG, sum(b[1] for b in bs))
        units.append(Unit(tuple(free), tuple(bs), Span(lo, hi, 0, 1)))
    return units


def _unit(
    ks: list[int], bs: list[tuple[int, int]], target: int, rel: tuple[int, ...], m: int
) -> Unit:
    lo = max(-BIG, sum(b[0] for b in bs))
    hi = min(BIG, sum(b[1] for b in bs))
    return Unit(tuple(ks), tuple(bs), Span(lo, hi, (target - sum(rel[k - 1] for k in ks)) % m, m))


def split(unit: Unit, total_a: int, total_u: int) -> list[tuple[int, int]]:
    """Each joint's (d_k, u_k): Σ(d_k − u_k) = A, Σ u_k = U, Σ|d_k| = |A + U|, Σ|u_k| = |U|."""
    sa = 1 if total_a > 0 else -1
    a = [0] * len(unit.bounds)
    left = abs(total_a)
    # a_k all of A's sign, within each joint's range, the outermost joints first: a step about
    # jk turns lk..ln, so the links a partial goal leaves free keep their angles where they can
    for i in range(len(a) - 1, -1, -1):
        lo, hi = unit.bounds[i]
        take = min(hi if sa > 0 else -lo, left)
        a[i] = sa * take
        left -= take
    assert left == 0, f"A = {total_a} is outside the unit's range"
    su = 1 if total_u > 0 else -1
    u = [0] * len(a)
    pick = next((i for i, (lo, _) in enumerate(unit.bounds) if lo == -BIG), 0)
    if total_u == 0:
        pass
    elif total_a == 0 or (total_a > 0) == (total_u > 0):
        u[pick] = total_u
    elif abs(total_a) >= abs(total_u):  # |u_k| ≤ |a_k|: every d_k keeps A's sign
        left = abs(total_u)
        for i, ak in enumerate(a):
            take = min(abs(ak), left)
            u[i] = su * take
            left -= take
    else:  # |u_k| ≥ |a_k|: every d_k takes U's sign
        u = [-ak for ak in a]
        u[pick] += su * (abs(total_u) - abs(total_a))
    return [(ak + uk, uk) for ak, uk in zip(a, u, strict=True)]


def solve_units(
    task: PlanningTask, targets: Targets, deadline: float | None = None
) -> dict[int, tuple[int, int]] | None:
    """Net (downstream, upstream) counts per joint of an optimal plan, or None if none exists;
    raises :class:`~planhrc.planning.targets.Deadline` once ``deadline`` has passed. Pure
    Python unless the free steps fall short and the programme over Σu must run (numpy)."""
    if deadline is not None and time.perf_counter() > deadline:
        raise Deadline  # the table's loop checks again every 64 units
    units = units_of(task, targets)
    if units is None:
        return None
    obj, m = task.object, task.object.orientations.size
    base = obj.ranges[0]
    if not task.moves.upstream:  # Σu = 0: each unit on its own
        free_steps = [u.span.nearest(0) for u in units]
        if any(a is None for a in free_steps):
            return None
        closed = close(task, targets, [float(sum(abs(a or 0) for a in free_steps))], 0)
        if closed is None:
            return None
        counts = closed[1]
        for unit, a in zip(units, free_steps, strict=True):
            counts.update(zip(unit.joints, split(unit, a or 0, 0), strict=True))
        return counts
    if base.circular:
        quick = _within_free_steps(task, targets, units, m)
        if quick is not None:
            return quick
        lo, hi, s_dim, s_off, s_mod = -(m - 1), m - 1, m, 0, True
    else:
        w = base.size - 1
        lo, hi, s_dim, s_off, s_mod = -w, w, 2 * w + 1, w, False
    from planhrc.planning.minplus import fold_units  # numpy: only when the free steps fall short

    dp, trace = fold_units([u.span for u in units], lo, hi, s_dim, s_off, s_mod, deadline)
    closed = close(task, targets, dp, s_off)
    if closed is None:
        return None
    s, counts = closed
    for i in range(len(units) - 1, -1, -1):
        unit = units[i]
        u, s = trace.back(i, s)
        _assign(counts, unit, u)
    return counts


def _assign(counts: dict[int, tuple[int, int]], unit: Unit, u: int) -> None:
    """The (downstream, upstream) counts of a unit's joints for its upstream total ``u``, at the
    nearest allowed total (a finite cost was chosen, so there is one)."""
    a = unit.span.nearest(-u)
    assert a is not None
    if len(unit.joints) == 1:
        counts[unit.joints[0]] = (a + u, u)
    else:
        counts.update(zip(unit.joints, split(unit, a, u), strict=True))


def _within_free_steps(
    task: PlanningTask, targets: Targets, units: list[Unit], m: int
) -> dict[int, tuple[int, int]] | None:
    """The optimum without the programme, when the units' free upstream counts reach every Σu.

    F(U) ≥ F(0) = min_{A ∈ S} |A| for every unit, with equality for U between 0 and −A (the
    upstream steps replace downstream ones one for one). When those free intervals sum to a
    range of |O| consecutive totals, every residue of Σu costs the lower bound Σ F(0): only the
    base's own steps remain to choose. None when the ranges fall short (or a span is empty).
    """
    free: list[tuple[int, int]] = []
    floor = 0
    for unit in units:
        a = unit.span.nearest(0)
        if a is None:
            return None
        lo, hi = sorted((0, -a))
        if a and unit.span.nearest(-a) == -a:  # −a and a both in S: free on both sides
            lo, hi = -abs(a), abs(a)
        free.append((lo, hi))
        floor += abs(a)
    low, high = sum(f[0] for f in free), sum(f[1] for f in free)
    if high - low < m - 1:
        return None
    closed = close(task, targets, [float(floor)] * m, 0)
    if closed is None:
        return None
    s, counts = closed
    left = (s - low) % m  # Σu = low + left ≡ s, within [low, high]
    for unit, (lo, hi) in zip(units, free, strict=True):
        u = lo + min(hi - lo, left)
        left -= u - lo
        _assign(counts, unit, u)
    return counts


def close(
    task: PlanningTask, targets: Targets, dp: Sequence[float], s_off: int
) -> tuple[int, dict[int, tuple[int, int]]] | None:
    """The cheapest final cell s once j1 (and the rest of its group) meet the goal, with the
    counts of those joints; None if no cell can.

    With joints after j1 in its group, the group's sum r_1 + d_1 + Σu + Σ(r_k + d_k) ≡ T (the
    group's own u_k cancel): j1's steps d_1 and the group's total downstream change D cost
    |d_1| + |D| plus, where D leaves the group's arcs, the upstream steps that bring it back."""
    inner = first_group(task, targets)
    if inner is None:
        best_here: tuple[float, int, int] | None = None  # (cost, s, d_1)
        c1 = task.initial_relative.indices[0]
        for s in range(len(dp)):
            steps = None if dp[s] == INF else base_steps(task, c1, 0, s - s_off, targets)
            if steps is not None and (best_here is None or dp[s] + abs(steps) < best_here[0]):
                best_here = (dp[s] + abs(steps), s, steps)
        if best_here is None:
            return None
        return best_here[1], {1: (best_here[2], 0)}
    m, rel = task.object.orientations.size, task.initial_relative.indices
    c = (targets.group_target[0] - rel[0] - sum(rel[k - 1] for k in inner.joints)) % m
    may_base, up = 1 in task.moves.downstream, bool(task.moves.upstream)
    lo, hi = inner.span.lo, inner.span.hi
    best: tuple[float, int, int, int] | None = None  # (cost, s, d_1, D)
    for s in range(len(dp)):
        if dp[s] == INF:
            continue
        x = (c - s) % m
        if may_base:
            options = [(abs(signed_min(x, m)), signed_min(x, m), 0)]
        else:
            options = []
            for d in (x, x - m):
                out = max(lo - d, d - hi, 0)
                if out == 0 or up:
                    options.append((abs(d) + out, 0, d))
        for extra, d1, d in options:
            if best is None or dp[s] + extra < best[0]:
                best = (float(dp[s] + extra), s, d1, d)
    if best is None:
        return None
    _, s, d1, d = best
    u = d - min(max(d, lo), hi)  # upstream steps where D leaves the arcs
    counts = {1: (d1, 0)}
    counts.update(zip(inner.joints, split(inner, d - u, u), strict=True))
    return s, counts
