"""Min-plus steps of the exact planner: one joint's options and L1 distance transforms.

A distance transform out[i] = min_j a[j] + dist(i, j) is the min-plus convolution of ``a`` with
the step-count kernel |u| (or the circular min(u, m − u)); two cumulative minima compute it,
instead of the size² table a direct minimisation would build. :func:`fold_units` is the
programme over Σu of :mod:`planhrc.planning.units`: one convolution with a unit's kernel
F(u) = |u| + min_{A ∈ S} |A + u| per unit.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from planhrc.model.orientations import JointRange
from planhrc.planning.targets import BIG, Deadline

Array = npt.NDArray[np.float64]
INF = np.inf


def _ramp(n: int, ndim: int, axis: int) -> Array:
    shape = [1] * ndim
    shape[axis] = n
    return np.arange(n, dtype=np.float64).reshape(shape)


def distance_transform(a: Array, axis: int = -1) -> Array:
    """out[..., i, ...] = min_j a[..., j, ...] + |i − j| along one axis."""
    idx = _ramp(a.shape[axis], a.ndim, axis)
    forward = np.minimum.accumulate(a - idx, axis=axis) + idx
    backward = np.flip(np.minimum.accumulate(np.flip(a + idx, axis), axis=axis), axis) - idx
    out: Array = np.minimum(forward, backward)
    return out


def circular_distance_transform(a: Array, axis: int = -1) -> Array:
    """out[i] = min_j a[j] + min(|i − j| mod m, m − |i − j| mod m) along one axis of length m.

    On the axis laid out twice, a forward pass ending in the second copy and a backward pass
    starting in the first each see every cell at every distance below m.
    """
    m = a.shape[axis]
    twice = np.concatenate([a, a], axis=axis)
    idx = _ramp(2 * m, a.ndim, axis)
    forward = np.minimum.accumulate(twice - idx, axis=axis) + idx
    backward = np.flip(np.minimum.accumulate(np.flip(twice + idx, axis), axis=axis), axis) - idx
    late = np.take(forward, np.arange(m, 2 * m), axis=axis)
    early = np.take(backward, np.arange(m), axis=axis)
    out: Array = np.minimum(late, early)
    return out


@lru_cache(maxsize=8)
def _diagonal_index(g_dim: int, s_dim: int, inverse: bool) -> npt.NDArray[np.intp]:
    rows = np.arange(g_dim)[:, None]
    cols = np.arange(s_dim)[None, :]
    src = (rows + cols) % g_dim if inverse else (rows - cols) % g_dim
    return src * s_dim + cols


def gather_antidiagonals(a: Array) -> Array:
    """d[q, s] = a[(q − s) mod G, s]: each row of the result is one anti-diagonal of ``a``."""
    out: Array = a.ravel()[_diagonal_index(*a.shape, False)]
    return out


def scatter_antidiagonals(d: Array) -> Array:
    """The inverse view: a[h, s] = d[(h + s) mod G, s]."""
    out: Array = d.ravel()[_diagonal_index(*d.shape, True)]
    return out


@dataclass(frozen=True)
class Choices:
    """One joint's options as parallel arrays: group-sum increment, upstream count, steps, cost."""

    g_add: npt.NDArray[np.int64]
    u: npt.NDArray[np.int64]
    d: npt.NDArray[np.int64]
    cost: npt.NDArray[np.int64]


def joint_choices(
    rng: JointRange,
    current: int,
    finals: list[int],
    us: list[int],
    may_down: bool,
    track: bool,
    m: int,
) -> Choices:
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
        return Choices(
            np.zeros(int(keep.sum()), dtype=np.int64), np.array(us)[keep], dd[keep], c[keep]
        )
    g = np.broadcast_to(f_arr % m, cost.shape).ravel()
    u = np.broadcast_to(u_arr, cost.shape).ravel()
    keep = cost.ravel() < 10**9
    return Choices(g[keep], u[keep], d.ravel()[keep], cost.ravel()[keep])


@dataclass(frozen=True)
class Kernel:
    """Backtracking record of an upstream joint outside a group: steps per upstream count."""

    u: npt.NDArray[np.int64]
    d: npt.NDArray[np.int64]
    best: npt.NDArray[np.int64]  # best[g, s]: index into u and d


@dataclass(frozen=True)
class CircularRecord:
    """Backtracking record of a circular joint inside an absolute group (two transforms)."""

    before: npt.NDArray[np.float32]  # the table the joint started from
    folded: npt.NDArray[np.float32]  # after folding its upstream count
    current: int
    u_values: npt.NDArray[np.int64]
    may_down: bool


def kernel(
    rng: JointRange, current: int, target: int | None, u_values: list[int], may: bool, m: int
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """Per upstream count u: the downstream steps d and the cost |d| + |u| (inf: impossible)."""
    u = np.array(u_values)
    if rng.circular:
        if target is None:
            d = np.zeros_like(u)
        else:
            x = (target - current + u) % m
            d = np.where(x <= m // 2, x, x - m)
        cost = (np.abs(d) + np.abs(u)).astype(float)
    else:
        finals = [target] if target is not None else list(rng.positions)
        ch = joint_choices(rng, current, finals, u_values, may, False, m)
        d = np.zeros_like(u)
        cost = np.full(len(u), INF)
        where = np.searchsorted(u, ch.u)
        d[where], cost[where] = ch.d, ch.cost
    if not may:
        cost = np.where(d == 0, cost, INF)
    return d, cost


def fold_upstream(dp: npt.NDArray[np.float64], s_mod: bool) -> npt.NDArray[np.float64]:
    """B[h, s] = min_u dp[h + u, s − u] + |u|: a distance transform along each anti-diagonal."""
    diag = gather_antidiagonals(dp)
    diag = circular_distance_transform(diag) if s_mod else distance_transform(diag)
    return scatter_antidiagonals(diag)


def fold_downstream(
    folded: npt.NDArray[np.float64], current: int, may_down: bool
) -> npt.NDArray[np.float64]:
    """new[g, s] = min_d B[g − c − d, s] + min(d, m − d): a circular transform along g."""
    out = circular_distance_transform(folded, axis=0) if may_down else folded
    return np.roll(out, current, axis=0)


def backtrack_circular(rec: CircularRecord, g: int, s: int, s_mod: bool, m: int) -> tuple[int, int]:
    """The (downstream residue, upstream count) of a circular group joint that reaches (g, s)."""
    g_dim, s_dim = rec.before.shape
    d_res = 0
    if rec.may_down:
        ds = np.arange(m)
        vals = rec.folded[(g - rec.current - ds) % g_dim, s] + np.minimum(ds, m - ds)
        d_res = int(np.argmin(vals))
    h = (g - rec.current - d_res) % g_dim
    if len(rec.u_values) == 1:
        return d_res, 0
    span = m - 1 if s_mod else s_dim - 1
    us = np.arange(-span, span + 1)
    src = s - us
    if s_mod:
        src = src % s_dim
        ok = np.ones(len(us), dtype=bool)
    else:
        ok = (src >= 0) & (src < s_dim)
        src = np.clip(src, 0, s_dim - 1)
    vals = np.where(ok, rec.before[(h + us) % g_dim, src] + np.abs(us), np.inf)
    return d_res, int(us[int(np.argmin(vals))])


@dataclass(frozen=True)
class BoundedRecord:
    """Backtracking record of a bounded joint inside an absolute group: its arc and table."""

    before: npt.NDArray[np.float32]
    lo: int  # the arc's first orientation index: position x is (lo + x) mod |O|
    size: int
    place: int  # the joint's current position x_c on the arc
    upstream: bool
    may_down: bool


def _shift(a: Array, by: int, s_mod: bool) -> Array:
    """out[:, s] = a[:, s + by] (circular, or inf beyond the window)."""
    if s_mod:
        return np.roll(a, -by, axis=1)
    out = np.full_like(a, INF)
    n = a.shape[1]
    if abs(by) >= n:
        return out
    if by >= 0:
        out[:, : n - by] = a[:, by:]
    else:
        out[:, -by:] = a[:, : n + by]
    return out


def fold_bounded(dp: Array, rec: BoundedRecord, s_mod: bool) -> Array:
    """new[g, s] = min_{x, u} dp[g − (lo + x), s − u] + |x − x_c + u| + |u| over the arc.

    For a = x − x_c the kernel |u| + |u + a| is |a| plus twice the distance of u from the
    interval between 0 and −a: a window minimum (grown by one cell per x) and a slope-2
    distance transform, instead of the |arc| × |u| table per cell.
    """
    m = dp.shape[0]
    dt = circular_distance_transform if s_mod else distance_transform
    # On a ring of s the transform commutes with the shifts: transform once, then take window
    # minima of the transformed table (on a window of s, transform each window instead).
    base = 2 * dt(dp / 2, axis=1) if s_mod and rec.upstream and rec.may_down else dp
    best = np.full_like(dp, INF)
    for direction in (1, -1):
        window = base.copy()
        for step in range(0 if direction > 0 else 1, rec.size):
            x = rec.place + direction * step
            if not 0 <= x < rec.size:
                break
            a = x - rec.place
            if step:
                window = np.minimum(window, _shift(base, a, s_mod))  # u = −a joins the interval
            if not rec.upstream:
                if a and not rec.may_down:
                    continue
                here = dp + abs(a)
            elif not rec.may_down:
                here = _shift(dp, a, s_mod) + abs(a)  # d = 0: u = −a exactly
            elif s_mod:
                here = window + abs(a)
            else:
                here = 2 * dt(window / 2, axis=1) + abs(a)
            best = np.minimum(best, np.roll(here, (rec.lo + x) % m, axis=0))
    return best


def backtrack_bounded(rec: BoundedRecord, g: int, s: int, s_mod: bool) -> tuple[int, int, int]:
    """The (downstream steps, upstream count, orientation reached) that give cell (g, s)."""
    g_dim, s_dim = rec.before.shape
    xs = np.arange(rec.size)[:, None]
    span = (g_dim - 1 if s_mod else s_dim - 1) if rec.upstream else 0
    us = np.arange(-span, span + 1)[None, :]
    d = xs - rec.place + us
    src = s - us
    ok = np.ones(src.shape, dtype=bool) if s_mod else (src >= 0) & (src < s_dim)
    src = src % s_dim if s_mod else np.clip(src, 0, s_dim - 1)
    cost = rec.before[(g - rec.lo - xs) % g_dim, src] + np.abs(d) + np.abs(us)
    cost = np.where(ok & ((d == 0) | rec.may_down), cost, INF)
    i, j = np.unravel_index(int(np.argmin(cost)), cost.shape)
    return int(d[i, j]), int(us[0, j]), (rec.lo + int(i)) % g_dim


Span = tuple[int, int, int, int]  # lo, hi, res, period: lo ≤ A ≤ hi and A ≡ res (mod period)


def unit_kernels(spans: Sequence[Span], us: npt.NDArray[np.int64]) -> Array:
    """F(u) = |u| + min_{A ∈ S} |A + u| for every span (rows) and upstream count u (columns)."""
    if not spans:
        return np.empty((0, len(us)))
    lo, hi, res, per = (np.array(col, dtype=np.int64)[:, None] for col in zip(*spans, strict=True))
    x = -us[None, :]
    y = np.clip(x, lo, hi)
    below = y - (y - res) % per
    above = below + per
    e1 = np.where(below >= lo, np.abs(below - x), BIG)
    e2 = np.where(above <= hi, np.abs(above - x), BIG)
    dist = np.minimum(e1, e2)
    out: Array = np.where(dist < BIG, (np.abs(us)[None, :] + dist).astype(np.float64), INF)
    return out


@dataclass(frozen=True)
class UnitTrace:
    """Backtracking record of :func:`fold_units`: the option each unit took at each cell."""

    picks: npt.NDArray[np.int16]
    kernel_of: list[int]
    src: npt.NDArray[np.intp]
    choice: npt.NDArray[np.int64]

    def back(self, i: int, s: int) -> tuple[int, int]:
        """Unit i's upstream count on the best path through cell s after it, and the cell before."""
        j = int(self.picks[i, s])
        return int(self.choice[self.kernel_of[i], j]), int(self.src[s, j])


def fold_units(
    spans: Sequence[Span],
    u_lo: int,
    u_hi: int,
    s_dim: int,
    s_off: int,
    s_mod: bool,
    deadline: float | None = None,
) -> tuple[list[float], UnitTrace]:
    """The table over Σu (mod ``s_dim`` when ``s_mod``, else a window offset by ``s_off``) after
    every unit, and the record to walk it back; raises Deadline once ``deadline`` has passed."""
    us = np.arange(u_lo, u_hi + 1)
    keys = {span: i for i, span in enumerate(dict.fromkeys(spans))}
    table = unit_kernels(list(keys), us)
    src, choice, cost = _unit_transitions(table, us, s_dim, s_mod)
    dp = np.full(s_dim + 1, INF)  # the last cell is a sentinel for sources outside the window
    dp[s_off] = 0.0
    rows = np.arange(s_dim)
    kernel_of = [keys[span] for span in spans]
    picks = np.empty((len(spans), s_dim), dtype=np.int16)
    cand = np.empty((s_dim, src.shape[1]))
    for i, k in enumerate(kernel_of):
        if deadline is not None and i % 64 == 0 and time.perf_counter() > deadline:
            raise Deadline
        np.add(dp.take(src), cost[k], out=cand)
        best = cand.argmin(axis=1)
        dp[:s_dim] = cand[rows, best]
        picks[i] = best
    return dp[:s_dim].tolist(), UnitTrace(picks, kernel_of, src, choice)


def _unit_transitions(
    table: Array, us: npt.NDArray[np.int64], s_dim: int, s_mod: bool
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.int64], Array]:
    """For each cell s and option j: the source cell, and per kernel the u and cost of j.

    On a ring of Σu (mod |O|) the options are the residues x, each the cheaper of u = x and
    u = x − |O|; on a window the options are the u themselves, sources outside it the sentinel.
    """
    cells = np.arange(s_dim)[:, None]
    if s_mod and s_dim > 1:
        m = s_dim
        xs = np.arange(m)
        pos = table[:, xs + m - 1]  # u = x
        neg = np.full_like(pos, INF)
        neg[:, 1:] = table[:, xs[1:] - 1]  # u = x − m
        take_neg = neg < pos
        choice = np.where(take_neg, xs[None, :] - m, xs[None, :])
        return (cells - xs[None, :]) % m, choice, np.minimum(pos, neg)
    src = cells - us[None, :]
    src = np.where((src >= 0) & (src < s_dim), src, s_dim)
    return src, np.broadcast_to(us, table.shape).copy(), table
