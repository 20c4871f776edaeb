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

from planhrc.model.configuration import Frame
from planhrc.model.orientations import JointRange
from planhrc.model.rotation import Direction, MovingSide, Rotation, apply_rotation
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


@dataclass(frozen=True)
class _Choices:
    """One joint's options as parallel arrays: group-sum increment, upstream count, steps, cost."""

    g_add: npt.NDArray[np.int64]
    u: npt.NDArray[np.int64]
    d: npt.NDArray[np.int64]
    cost: npt.NDArray[np.int64]


def _signed_min(delta: int, m: int) -> int:
    """The representative of delta mod m with the smallest magnitude (ties: clockwise)."""
    r = delta % m
    return r if r <= m // 2 else r - m


def _choices(
    rng: JointRange,
    current: int,
    finals: list[int],
    us: list[int],
    may_down: bool,
    track: bool,
    m: int,
) -> _Choices:
    """Every (final angle, upstream count) of one joint with its cost; dominated ones dropped."""
    f_arr = np.array(finals)[:, None]
    u_arr = np.array(us)[None, :]
    if rng.circular:
        d = (f_arr - current + u_arr) % m
        d = np.where(d <= m // 2, d, d - m)
    else:
        pos = np.array([rng.position(f) for f in finals])[:, None]
        d = pos - rng.position(current) + u_arr
    cost = np.abs(d) + np.abs(u_arr)
    if not may_down:
        cost = np.where(d == 0, cost, 10**9)
    if not track:  # the final angle is free: keep the cheapest per upstream count
        best = np.argmin(cost, axis=0)
        cols = np.arange(len(us))
        c, dd = cost[best, cols], d[best, cols]
        keep = c < 10**9
        return _Choices(
            np.zeros(int(keep.sum()), dtype=np.int64), np.array(us)[keep], dd[keep], c[keep]
        )
    g = np.broadcast_to(f_arr % m, cost.shape).ravel()
    u = np.broadcast_to(u_arr, cost.shape).ravel()
    keep = cost.ravel() < 10**9
    return _Choices(g[keep], u[keep], d.ravel()[keep], cost.ravel()[keep])


@dataclass(frozen=True)
class _TwoStage:
    """Backtracking record of a circular joint inside an absolute group (two 1-D stages)."""

    u_values: npt.NDArray[np.int64]
    arg_u: npt.NDArray[np.int64]
    arg_d: npt.NDArray[np.int64]
    current: int


def _two_stage(
    dp: npt.NDArray[np.float64],
    current: int,
    us: list[int],
    may_down: bool,
    m: int,
    s_mod: bool,
) -> tuple[npt.NDArray[np.float64], _TwoStage]:
    """new[g, s] = min_{u,d} dp[g − c − d + u, s − u] + |u| + |d| without enumerating (d, u) pairs.

    Stage 1 folds the upstream count: B[h, s] = min_u dp[h + u, s − u] + |u|. Stage 2 folds the
    downstream steps: new[g, s] = min_d B[g − c − d, s] + min(d, m − d).
    """
    g_dim, s_dim = dp.shape
    u_arr = np.array(us)
    gi = np.arange(g_dim)[None, :, None]
    si = np.arange(s_dim)[None, None, :]
    src_g = (gi + u_arr[:, None, None]) % g_dim
    src_s = si - u_arr[:, None, None]
    if s_mod:
        stage1 = dp[src_g, src_s % s_dim]
    else:
        ok = (src_s >= 0) & (src_s < s_dim)
        stage1 = np.where(ok, dp[src_g, np.clip(src_s, 0, s_dim - 1)], INF)
    stage1 = stage1 + np.abs(u_arr)[:, None, None]
    arg_u = np.argmin(stage1, axis=0)
    b = np.take_along_axis(stage1, arg_u[None], axis=0)[0]
    ds = np.arange(m) if may_down else np.array([0])
    dcost = np.minimum(ds, m - ds)
    src = (np.arange(g_dim)[None, :] - current - ds[:, None]) % g_dim
    stage2 = b[src] + dcost[:, None, None]
    arg_d = np.argmin(stage2, axis=0)
    new = np.take_along_axis(stage2, arg_d[None], axis=0)[0]
    return new, _TwoStage(u_arr, arg_u, ds[arg_d], current)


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

    dp = np.full((g_dim, s_dim), INF)
    dp[0, s_off] = 0.0
    trace: list[tuple[int, _Choices | _TwoStage, npt.NDArray[np.int64], bool]] = []
    gi = np.arange(g_dim)[:, None]
    si = np.arange(s_dim)[:, None]
    for k in range(n, 1, -1):
        rng = obj.ranges[k - 1]
        tgt = rel_target[k - 1]
        finals = [tgt] if tgt is not None else list(rng.positions)
        us = u_values if k in moves.upstream else [0]
        in_group = group_of[k - 1] >= 0
        record: _Choices | _TwoStage
        if in_group and rng.circular:
            dp, record = _two_stage(
                dp, rel[k - 1], us, k in moves.downstream, m, base_circular or not up_any
            )
            best = np.zeros((1, 1), dtype=np.int64)
            dp, reset = _reset(dp, k, group_of, group_start, group_target)
            trace.append((k, record, best, reset))
            continue
        choices = _choices(rng, rel[k - 1], finals, us, k in moves.downstream, in_group, m)
        if len(choices.cost) == 0:
            return ExactOutcome(None, _diagnose(task))
        g_add, u_arr = choices.g_add, choices.u
        cost = choices.cost.astype(float)
        src_g = (gi - g_add[None, :]) % g_dim
        if base_circular or not up_any:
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

    # The base joint j1: r_1' = r_1 + d_1 + s.
    best_total, best_state, best_d1 = INF, (0, 0), 0
    for g in range(g_dim):
        for s in range(s_dim):
            if dp[g, s] == INF:
                continue
            d1 = _base_steps(task, g, s - s_off, rel_target[0], group_of, group_target)
            if d1 is None:
                continue
            total = dp[g, s] + abs(d1)
            if total < best_total:
                best_total, best_state, best_d1 = total, (g, s), d1
    if best_total == INF:
        return ExactOutcome(None, _diagnose(task))

    # Backtrack j2..jn.
    counts: dict[int, tuple[int, int]] = {1: (best_d1, 0)}
    g, s = best_state
    for k, rec, best, reset in reversed(trace):
        if reset:
            g = group_target[group_of[k - 1]]
        if isinstance(rec, _TwoStage):
            d_res = int(rec.arg_d[g, s])
            h = (g - rec.current - d_res) % g_dim
            u = int(rec.u_values[rec.arg_u[h, s]])
            counts[k] = (_signed_min(d_res, m), u)
            g = (h + u) % g_dim
            s = (s - u) % s_dim if (base_circular or not up_any) else s - u
            continue
        choices = rec
        i = int(best[g, s])
        cd, cu, cg = int(choices.d[i]), int(choices.u[i]), int(choices.g_add[i])
        counts[k] = (cd, cu)
        g = (g - cg) % g_dim
        s = (s - cu) % s_dim if (base_circular or not up_any) else s - cu
    _normalize(counts, task)
    return ExactOutcome(_schedule(task, counts))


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
        d = _signed_min(target - here, m)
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
                d = _signed_min(d, m)
            counts[k] = (d, u)


def _schedule(task: PlanningTask, counts: dict[int, tuple[int, int]]) -> tuple[Rotation, ...]:
    """Steps joint by joint from the base outward, ordered within a joint to respect its limits."""
    state = task.initial_relative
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
                    while left:
                        try:
                            state = apply_rotation(state, rot)
                        except ValueError:
                            break
                        left -= 1
                        plan.append(rot)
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
