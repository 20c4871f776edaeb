"""The exact planner's dynamic programme for coupled joints (upstream steps, absolute groups).

The table is indexed by (g, s): g the running sum of final relative angles inside the current
absolute group (|O| values, or 1 when no group is tracked) and s the sum of upstream counts Σu_k
(|O| values mod |O|, a window for a bounded base, or 1 without upstream rotations). Joints are
folded in from jn down to j2 (see :mod:`planhrc.planning.exact` for the model), then j1 closes
the table and a backtrack reads every joint's (d_k, u_k).
"""

from __future__ import annotations

import time

import numpy as np
import numpy.typing as npt

from planhrc.model.task import PlanningTask
from planhrc.planning.minplus import (
    INF,
    BoundedRecord,
    Choices,
    CircularRecord,
    Kernel,
    backtrack_bounded,
    backtrack_circular,
    fold_bounded,
    fold_downstream,
    fold_upstream,
    joint_choices,
    kernel,
)
from planhrc.planning.targets import (
    Deadline,
    Targets,
    base_steps,
    is_arc,
    own_steps,
    signed_min,
)


def solve_coupled(
    task: PlanningTask, targets: Targets, deadline: float | None = None
) -> dict[int, tuple[int, int]] | None:
    """Net (downstream, upstream) counts per joint of an optimal plan, or None if none exists;
    raises :class:`~planhrc.planning.targets.Deadline` once ``deadline`` has passed."""
    obj, moves = task.object, task.moves
    n, m = obj.n, obj.orientations.size
    rel = task.initial_relative.indices
    base_rng = obj.ranges[0]
    g_dim = m if targets.absolute else 1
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
    trace: list[
        tuple[int, Choices | Kernel | CircularRecord | BoundedRecord, npt.NDArray[np.int64], bool]
    ] = []
    fixed: dict[int, int] = {}  # joints whose steps do not depend on the others: k -> d_k
    kernels: dict[tuple[object, ...], tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]] = {}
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
        if deadline is not None and time.perf_counter() > deadline:
            raise Deadline
        rng = obj.ranges[k - 1]
        tgt = targets.relative[k - 1]
        us = u_values if k in moves.upstream else [0]
        in_group = targets.group_of[k - 1] >= 0
        may = k in moves.downstream
        record: Choices | Kernel | CircularRecord
        if len(us) == 1 and not in_group:  # no coupling: the joint's own cheapest move
            d_k = own_steps(rng, rel[k - 1], tgt, may, m)
            if d_k is None:
                return None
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
            dp, reset = _reset(dp, k, targets)
            trace.append((k, record, none, reset))
            continue
        if in_group and is_arc(rng, m):
            arc = BoundedRecord(
                dp.astype(np.float32),
                rng.positions[0],
                rng.size,
                rng.position(rel[k - 1]),
                len(us) > 1,
                may,
            )
            dp = fold_bounded(dp, arc, s_mod)
            dp, reset = _reset(dp, k, targets)
            trace.append((k, arc, none, reset))
            continue
        if not in_group:  # an upstream joint whose final angle is its own affair
            key = (
                ("ring", None if tgt is None else (tgt - rel[k - 1]) % m, may)
                if rng.circular
                else ("arc", rng.positions, rel[k - 1], tgt, may)
            )
            if key not in kernels:  # circular joints share one kernel per target offset
                kernels[key] = kernel(rng, rel[k - 1], tgt, us, may, m)
            d_arr, cost = kernels[key]
            cand = dp[:, src_u] + cost
            if not s_mod:
                cand[:, ~ok_u] = INF
            best = cand.argmin(axis=2)
            dp = cand.min(axis=2)
            trace.append((k, Kernel(u_all, d_arr, best), best, False))
            continue
        finals = [tgt] if tgt is not None else list(rng.positions)
        choices = joint_choices(rng, rel[k - 1], finals, us, may, in_group, m)
        if len(choices.cost) == 0:
            return None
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
        best = cand.argmin(axis=2)
        dp = cand.min(axis=2)
        dp, reset = _reset(dp, k, targets)
        trace.append((k, choices, best, reset))

    found = best_base(task, dp, s_off, targets)
    if found is None:
        return None
    best_state, best_d1 = found

    # Backtrack j2..jn.
    counts: dict[int, tuple[int, int]] = {1: (best_d1, 0)}
    counts.update((k, (d_k, 0)) for k, d_k in fixed.items())
    g, s = best_state
    for k, rec, best, reset in reversed(trace):
        if reset:
            g = targets.group_target[targets.group_of[k - 1]]
        if isinstance(rec, BoundedRecord):
            d_k, u, reached = backtrack_bounded(rec, g, s, s_mod)
            counts[k] = (d_k, u)
            g = (g - reached) % g_dim
        elif isinstance(rec, CircularRecord):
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
    return counts


def best_base(
    task: PlanningTask,
    dp: npt.NDArray[np.float64],
    s_off: int,
    targets: Targets,
) -> tuple[tuple[int, int], int] | None:
    """The cheapest final table cell once j1's own steps are added, and those steps (or None)."""
    rng, m = task.object.ranges[0], task.object.orientations.size
    g_dim, s_dim = dp.shape
    if rng.circular:
        gg, ss = np.meshgrid(np.arange(g_dim), np.arange(s_dim), indexing="ij")
        here = (task.initial_relative.indices[0] + ss - s_off) % m
        if targets.group_of[0] >= 0:
            target = (targets.group_target[0] - gg) % m
        elif targets.relative[0] is not None:
            target = np.full_like(gg, targets.relative[0])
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
    c1 = task.initial_relative.indices[0]
    for g in range(g_dim):
        for s in range(s_dim):
            if dp[g, s] == INF:
                continue
            steps = base_steps(task, c1, g, s - s_off, targets)
            if steps is not None and dp[g, s] + abs(steps) < best_total:
                best_total, best = dp[g, s] + abs(steps), ((g, s), steps)
    return best


def _reset(
    dp: npt.NDArray[np.float64],
    k: int,
    targets: Targets,
) -> tuple[npt.NDArray[np.float64], bool]:
    """At the first joint of a group (other than j1's), require its sum and start afresh."""
    gid = targets.group_of[k - 1]
    if gid <= 0 or targets.group_start[gid] != k:
        return dp, False
    out = np.full_like(dp, INF)
    out[0] = dp[targets.group_target[gid]]
    return out, True
