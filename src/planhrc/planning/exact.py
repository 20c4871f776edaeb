"""The built-in exact planner: minimum rotation steps by dynamic programming over the joints.

A plan is described by net step counts: d_k downstream steps about jk and u_k upstream steps
(signed: clockwise positive). A downstream step moves θr_k; an upstream step about jk moves θr_1
by its sign and θr_k by the opposite (SPEC §2), so the final relative angles are

    r_k' = r_k + d_k − u_k   (k ≥ 2),        r_1' = r_1 + d_1 + Σ u_k,

and the cost is Σ |d_k| + Σ |u_k|. Only the sum of the u_k couples the joints, so a dynamic
programme over the joints (jn down to j2) whose state is that sum — and, for goals in the absolute
frame, the running sum of final relative angles inside the current group of joints between two
specified links (θa_m is the prefix sum of θr) — finds the optimum exactly. Steps are then ordered
joint by joint (the paper's H4), each joint's steps kept within its limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planhrc.model.chain import ChainState
from planhrc.model.configuration import Frame
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.planning.minplus import (
    Choices,
    CircularRecord,
    Kernel,
    backtrack_circular,
    fold_downstream,
    fold_upstream,
    joint_choices,
    kernel,
    own_steps,
    signed_min,
)
from planhrc.planning.task import PlanningTask

INF = np.inf


@dataclass(frozen=True)
class ExactOutcome:
    """The optimum (plan and length) or the reason none exists."""

    plan: tuple[Rotation, ...] | None
    reason: str = ""

    @property
    def solved(self) -> bool:
        """True when a plan exists."""
        return self.plan is not None


def plan_exact(task: PlanningTask) -> ExactOutcome:
    """The minimum-length plan for the task, or why none exists."""
    obj, moves = task.object, task.moves
    n, m = obj.n, obj.orientations.size
    rel = task.initial_relative.indices
    goal = task.goal.to(Frame.RELATIVE) if task.goal.is_full else task.goal
    base_rng = obj.ranges[0]
    absolute = goal.frame is Frame.ABSOLUTE

    # Relative targets per joint, or absolute groups (joint ranges ending at specified links).
    rel_target: list[int | None] = [None] * n
    group_of = [-1] * n  # index into groups, -1 = unconstrained
    group_start: list[int] = []
    group_target: list[int] = []
    if absolute:
        prev_link, prev_val = 0, 0
        for link, t in enumerate(goal.targets, start=1):
            if t is None:
                continue
            gid = len(group_start)
            for k in range(prev_link + 1, link + 1):
                group_of[k - 1] = gid
            group_start.append(prev_link + 1)
            group_target.append((t - prev_val) % m)
            prev_link, prev_val = link, t
    else:
        rel_target = list(goal.targets)
    track = absolute
    g_dim = m if track else 1

    up_any = bool(moves.upstream)
    base_circular = base_rng.circular
    if not up_any:
        s_dim, s_off = 1, 0
        u_values = [0]
    elif base_circular:
        s_dim, s_off = m, 0
        u_values = list(range(-(m - 1), m))
    else:
        w = base_rng.size - 1
        s_dim, s_off = 2 * w + 1, w
        u_values = list(range(-w, w + 1))

    s_mod = base_circular or not up_any
    dp = np.full((g_dim, s_dim), INF)
    dp[0, s_off] = 0.0
    trace: list[tuple[int, Choices | Kernel | CircularRecord, npt.NDArray[np.int64], bool]] = []
    fixed: dict[int, int] = {}  # joints whose steps do not depend on the others: k -> d_k
    none = np.zeros((1, 1), dtype=np.int64)
    gi = np.arange(g_dim)[:, None]
    si = np.arange(s_dim)[:, None]
    u_all = np.array(u_values)
    src_u = (si - u_all[None, :]) % s_dim if s_mod else np.clip(si - u_all[None, :], 0, s_dim - 1)
    ok_u = (
        np.ones_like(src_u, dtype=bool)
        if s_mod
        else (si - u_all[None, :] >= 0) & (si - u_all[None, :] < s_dim)
    )
    for k in range(n, 1, -1):
        rng = obj.ranges[k - 1]
        tgt = rel_target[k - 1]
        us = u_values if k in moves.upstream else [0]
        in_group = group_of[k - 1] >= 0
        may = k in moves.downstream
        record: Choices | Kernel | CircularRecord
        if len(us) == 1 and not in_group:  # no coupling: the joint's own cheapest move
            d_k = own_steps(rng, rel[k - 1], tgt, may, m)
            if d_k is None:
                return ExactOutcome(None, _diagnose(task))
            dp = dp + abs(d_k)
            fixed[k] = d_k
            continue
        if in_group and rng.circular:
            before = dp.astype(np.float32)
            folded = fold_upstream(dp, s_mod) if len(us) > 1 else dp
            dp = fold_downstream(folded, rel[k - 1], may)
            record = CircularRecord(
                before, folded.astype(np.float32), rel[k - 1], np.array(us), may
            )
            dp, reset = _reset(dp, k, group_of, group_start, group_target)
            trace.append((k, record, none, reset))
            continue
        if not in_group:  # an upstream joint whose final angle is its own affair
            d_arr, cost = kernel(rng, rel[k - 1], tgt, us, may, m)
            cand = np.where(ok_u[None], dp[:, src_u] + cost[None, None, :], INF)
            best = np.argmin(cand, axis=2)
            dp = np.take_along_axis(cand, best[:, :, None], axis=2)[:, :, 0]
            trace.append((k, Kernel(u_all, d_arr, best), best, False))
            continue
        finals = [tgt] if tgt is not None else list(rng.positions)
        choices = joint_choices(rng, rel[k - 1], finals, us, may, in_group, m)
        if len(choices.cost) == 0:
            return ExactOutcome(None, _diagnose(task))
        g_add, u_arr = choices.g_add, choices.u
        cost = choices.cost.astype(float)
        src_g = (gi - g_add[None, :]) % g_dim
        if s_mod:
            src_s = (si - u_arr[None, :]) % s_dim
            ok = np.ones_like(src_s, dtype=bool)
        else:
            src_s = si - u_arr[None, :]
            ok = (src_s >= 0) & (src_s < s_dim)
            src_s = np.clip(src_s, 0, s_dim - 1)
        cand = dp[src_g[:, None, :], src_s[None, :, :]] + cost[None, None, :]
        cand = np.where(ok[None, :, :], cand, INF)
        best = np.argmin(cand, axis=2)
        dp = np.take_along_axis(cand, best[:, :, None], axis=2)[:, :, 0]
        dp, reset = _reset(dp, k, group_of, group_start, group_target)
        trace.append((k, choices, best, reset))

    found = _best_base(task, dp, s_off, rel_target[0], group_of, group_target)
    if found is None:
        return ExactOutcome(None, _diagnose(task))
    best_state, best_d1 = found

    # Backtrack j2..jn.
    counts: dict[int, tuple[int, int]] = {1: (best_d1, 0)}
    counts.update((k, (d_k, 0)) for k, d_k in fixed.items())
    g, s = best_state
    for k, rec, best, reset in reversed(trace):
        if reset:
            g = group_target[group_of[k - 1]]
        if isinstance(rec, CircularRecord):
            d_res, u = backtrack_circular(rec, g, s, s_mod, m)
            h = (g - rec.current - d_res) % g_dim
            counts[k] = (signed_min(d_res, m), u)
            g = (h + u) % g_dim
        elif isinstance(rec, Kernel):
            i = int(rec.best[g, s])
            u = int(rec.u[i])
            counts[k] = (int(rec.d[i]), u)
        else:
            i = int(best[g, s])
            u, cg = int(rec.u[i]), int(rec.g_add[i])
            counts[k] = (int(rec.d[i]), u)
            g = (g - cg) % g_dim
        s = (s - u) % s_dim if s_mod else s - u
    _normalize(counts, task)
    return ExactOutcome(_schedule(task, counts))


def _best_base(
    task: PlanningTask,
    dp: npt.NDArray[np.float64],
    s_off: int,
    rel_target: int | None,
    group_of: list[int],
    group_target: list[int],
) -> tuple[tuple[int, int], int] | None:
    """The cheapest final table cell once j1's own steps are added, and those steps (or None)."""
    rng, m = task.object.ranges[0], task.object.orientations.size
    g_dim, s_dim = dp.shape
    if rng.circular:
        gg, ss = np.meshgrid(np.arange(g_dim), np.arange(s_dim), indexing="ij")
        here = (task.initial_relative.indices[0] + ss - s_off) % m
        if group_of[0] >= 0:
            target = (group_target[0] - gg) % m
        elif rel_target is not None:
            target = np.full_like(gg, rel_target)
        else:
            target = here
        x = (target - here) % m
        d1 = np.where(x <= m // 2, x, x - m)
        total = dp + np.abs(d1)
        if 1 not in task.moves.downstream:
            total = np.where(d1 == 0, total, INF)
        i = int(np.argmin(total))
        if total.flat[i] == INF:
            return None
        g, s = divmod(i, s_dim)
        return (g, s), int(d1[g, s])
    best_total, best = INF, None
    for g in range(g_dim):
        for s in range(s_dim):
            if dp[g, s] == INF:
                continue
            steps = _base_steps(task, g, s - s_off, rel_target, group_of, group_target)
            if steps is not None and dp[g, s] + abs(steps) < best_total:
                best_total, best = dp[g, s] + abs(steps), ((g, s), steps)
    return best


def _reset(
    dp: npt.NDArray[np.float64],
    k: int,
    group_of: list[int],
    group_start: list[int],
    group_target: list[int],
) -> tuple[npt.NDArray[np.float64], bool]:
    """At the first joint of a group (other than j1's), require its sum and start afresh."""
    gid = group_of[k - 1]
    if gid <= 0 or group_start[gid] != k:
        return dp, False
    out = np.full_like(dp, INF)
    out[0] = dp[group_target[gid]]
    return out, True


def _base_steps(
    task: PlanningTask,
    g: int,
    s: int,
    rel_target: int | None,
    group_of: list[int],
    group_target: list[int],
) -> int | None:
    """The fewest d_1 steps that satisfy the base's constraint, or None."""
    obj, moves = task.object, task.moves
    m = obj.orientations.size
    rng = obj.ranges[0]
    c1 = task.initial_relative.indices[0]
    may = 1 in moves.downstream
    target: int | None = rel_target
    if group_of[0] >= 0:
        target = (group_target[0] - g) % m
    if rng.circular:
        here = (c1 + s) % m
        if target is None:
            return 0
        d = signed_min(target - here, m)
        return d if (d == 0 or may) else None
    pos = rng.position(c1) + s
    if target is None:
        if 0 <= pos < rng.size:
            return 0
        if not may:
            return None
        return -pos if pos < 0 else (rng.size - 1) - pos
    if not rng.contains(target):
        return None
    d = rng.position(target) - pos
    return d if (d == 0 or may) else None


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
    state = ChainState(task.initial_relative)
    plan: list[Rotation] = []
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
