"""The planner's motion test: the exact sweep of :mod:`planhrc.model.sweep` behind a cheap filter.

:meth:`Feasibility.motion_contact` answers *where* a motion first meets a contact, for the monitor,
the simulator and plan checks. The search asks only *whether*, hundreds of times per plan, so its
cost is numpy's per-call overhead. This test does the same exact sweep on the same link shapes
(the shrunk rectangles at the same pose, the same pivot and angle), preceded by a conservative
filter with few array operations: a link lies within its circumscribed disc, so a moving link can
meet a held one only if the arc its centre travels passes within the sum of the two radii of the
held link's centre. Pairs that pass the filter go to the exact test, so the verdict is the one
``motion_contact`` gives (tests hold the two against each other and against shapely).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from planhrc.model.geometry import Feasibility
from planhrc.model.sweep import TWO_PI, Array, first_sweep_contact

_EPS = 1e-9
_CACHE_LIMIT = 1_000_000


@dataclass(frozen=True)
class Shape:
    """One state's geometry as the motion test needs it, computed once per searched state."""

    corners: Array  # (n, 4, 2): every link's rectangle, shrunk by half the tolerance
    joints: Array  # (n + 1, 2): j1..jn and ln's far end
    centres: Array  # (n, 2)
    relative: Array  # (n,): θr_k in degrees, in [−180, 180)
    indices: tuple[int, ...] | None = None  # θr as orientation indices, when known (for the cache)
    distances: Array = field(default_factory=lambda: np.zeros((0, 0)))  # (n, n) between centres


class MotionTest:
    """Whether motions out of feasible states are free of contacts (the planner's predicate)."""

    def __init__(self, feasibility: Feasibility):
        self.feasibility = feasibility
        self.workspace = feasibility.geometry.has_workspace
        obj = feasibility.object
        half = feasibility.geometry.tolerance / 2
        lengths = np.array([lk.length for lk in obj.links]) - 2 * half
        widths = np.array([lk.width for lk in obj.links]) - 2 * half
        self.radius: Array = 0.5 * np.hypot(lengths, widths)
        self.fold = feasibility.fold_limits
        self.half = half
        idx = np.arange(obj.n)
        self.far_apart = np.abs(idx[:, None] - idx[None, :]) >= 2
        self.reach = self.radius[:, None] + self.radius[None, :] + _EPS
        self.lengths = np.array([lk.length for lk in obj.links])
        self.half_widths = np.array([lk.width for lk in obj.links]) / 2 - half
        self._pairs: dict[tuple[object, ...], bool] = {}  # pair verdicts by relative pose

    def shape(
        self,
        angles: Sequence[float] | Array,
        base: tuple[float, float],
        indices: tuple[int, ...] | None = None,
    ) -> Shape:
        """The geometry of the state with absolute angles ``angles`` and j1 at ``base``
        (``indices``: its relative orientation indices, which let pair verdicts be reused)."""
        # Feasibility.corners and .joints, fused (one set of sines and one cumulative sum) and
        # element for element the same arithmetic, so the exact test sees the same corners.
        n = len(self.radius)
        t = np.radians(np.asarray(angles, dtype=float))
        cos, sin = np.cos(t), np.sin(t)
        u = np.empty((n, 2))
        u[:, 0], u[:, 1] = cos, sin
        steps = u * self.lengths[:, None]
        joints = np.empty((n + 1, 2))
        joints[0] = 0.0
        np.cumsum(steps, axis=0, out=joints[1:])
        joints += np.asarray(base, dtype=float)
        starts = joints[:-1]
        a = starts + u * self.half
        b = starts + steps - u * self.half
        hx, hy = self.half_widths * -sin, self.half_widths * cos
        corners = np.empty((n, 4, 2))
        corners[:, 0, 0], corners[:, 0, 1] = a[:, 0] - hx, a[:, 1] - hy
        corners[:, 1, 0], corners[:, 1, 1] = b[:, 0] - hx, b[:, 1] - hy
        corners[:, 2, 0], corners[:, 2, 1] = b[:, 0] + hx, b[:, 1] + hy
        corners[:, 3, 0], corners[:, 3, 1] = a[:, 0] + hx, a[:, 1] + hy
        rel = np.diff(np.concatenate([[0.0], angles]))
        relative: Array = np.mod(rel + 180.0, 360.0) - 180.0
        centres = 0.5 * (joints[:-1] + joints[1:])
        d = centres[None, :, :] - centres[:, None, :]
        distances = np.hypot(d[..., 0], d[..., 1])
        return Shape(corners, joints, centres, relative, indices, distances)

    def clear(
        self,
        shape: Shape,
        angles: Sequence[float] | Array,
        base: tuple[float, float],
        joint: int,
        degrees: float,
        upstream: bool,
    ) -> bool:
        """True when turning one side of ``joint`` by ``degrees`` from the (feasible) state is free
        of contacts: the verdict of ``motion_contact(..., check_start=False) is None``."""
        if self.workspace:
            feas = self.feasibility
            return feas.motion_contact(angles, base, joint, degrees, upstream, False) is None
        end = float(shape.relative[joint - 1]) + (-degrees if upstream else degrees)
        if abs(end) > self.fold[joint - 1]:
            return False
        j = joint - 1
        # Moving and held links are the two sides of the joint: slices, not index arrays.
        mov, held = (slice(0, j), slice(j, None)) if upstream else (slice(j, None), slice(0, j))
        if j == 0 or j >= len(self.radius):
            return True
        pivot = shape.joints[j]
        delta = math.radians(degrees)
        cx, cy = shape.centres[:, 0] - pivot[0], shape.centres[:, 1] - pivot[1]
        r = np.hypot(cx, cy)
        phi = np.arctan2(cy, cx)
        cos, sin = math.cos(delta), math.sin(delta)
        mx, my = cx[mov], cy[mov]
        ex, ey = mx * cos - my * sin, mx * sin + my * cos
        # Distance from each held centre to the arc each moving centre travels.
        along = np.mod(math.copysign(1.0, delta) * (phi[held][None, :] - phi[mov][:, None]), TWO_PI)
        to_end = np.hypot(cx[held][None, :] - ex[:, None], cy[held][None, :] - ey[:, None])
        gap = np.where(
            along <= abs(delta),
            np.abs(r[mov][:, None] - r[held][None, :]),
            np.minimum(shape.distances[mov, held], to_end),
        )
        near = (gap <= self.reach[mov, held]) & self.far_apart[mov, held]
        ia, ib = np.nonzero(near)
        if not len(ia):
            return True
        mi, hj = ia + mov.start, ib + held.start
        if shape.indices is None:
            t = first_sweep_contact(shape.corners[mi], shape.corners[hj], pivot, delta)
            return not bool(np.isfinite(t).any())
        # A pair's verdict depends only on the two links' pose relative to each other and to the
        # pivot: the relative angles between them (the links' own dimensions are fixed).
        rel = shape.indices
        todo: list[tuple[int, tuple[object, ...]]] = []
        for p, (a, b) in enumerate(zip(mi.tolist(), hj.tolist(), strict=True)):
            lo, hi = (a, b) if a < b else (b, a)
            key: tuple[object, ...] = (lo, hi, joint, upstream, degrees, rel[lo + 1 : hi + 1])
            known = self._pairs.get(key)
            if known is None:
                todo.append((p, key))
            elif known:
                return False
        if not todo:
            return True
        sel = np.array([p for p, _ in todo])
        t = first_sweep_contact(shape.corners[mi[sel]], shape.corners[hj[sel]], pivot, delta)
        hits = np.isfinite(t).tolist()
        if len(self._pairs) > _CACHE_LIMIT:
            self._pairs.clear()
        for (_, key), hit in zip(todo, hits, strict=True):
            self._pairs[key] = hit
        return not any(hits)
