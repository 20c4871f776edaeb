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
from dataclasses import dataclass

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
        self._pairs: dict[tuple[object, ...], bool] = {}  # pair verdicts by relative pose

    def shape(
        self, angles: Array, base: tuple[float, float], indices: tuple[int, ...] | None = None
    ) -> Shape:
        """The geometry of the state with absolute angles ``angles`` and j1 at ``base``
        (``indices``: its relative orientation indices, which let pair verdicts be reused)."""
        feas = self.feasibility
        corners = feas.corners(angles, base, self.half)
        joints = feas.joints(angles, base)
        rel = np.diff(np.concatenate([[0.0], angles]))
        relative: Array = np.mod(rel + 180.0, 360.0) - 180.0
        return Shape(corners, joints, 0.5 * (joints[:-1] + joints[1:]), relative, indices)

    def clear(
        self,
        shape: Shape,
        angles: Array,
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
        n = len(self.radius)
        if upstream:
            moving, held = np.arange(joint - 1), np.arange(joint - 1, n)
        else:
            moving, held = np.arange(joint - 1, n), np.arange(joint - 1)
        if not len(moving) or not len(held):
            return True
        pivot = shape.joints[joint - 1]
        delta = math.radians(degrees)
        c = shape.centres - pivot
        r = np.hypot(c[:, 0], c[:, 1])
        phi = np.arctan2(c[:, 1], c[:, 0])
        cos, sin = math.cos(delta), math.sin(delta)
        cm, ch = c[moving], c[held]
        end_m = np.stack([cm[:, 0] * cos - cm[:, 1] * sin, cm[:, 0] * sin + cm[:, 1] * cos], 1)
        # Distance from each held centre to the arc each moving centre travels.
        along = np.mod(
            math.copysign(1.0, delta) * (phi[held][None, :] - phi[moving][:, None]), TWO_PI
        )
        on_arc = along <= abs(delta)
        to_start = np.hypot(*(ch[None, :, :] - cm[:, None, :]).transpose(2, 0, 1))
        to_end = np.hypot(*(ch[None, :, :] - end_m[:, None, :]).transpose(2, 0, 1))
        gap = np.where(
            on_arc, np.abs(r[moving][:, None] - r[held][None, :]), np.minimum(to_start, to_end)
        )
        reach = self.radius[moving][:, None] + self.radius[held][None, :] + _EPS
        near = (gap <= reach) & self.far_apart[np.ix_(moving, held)]
        ia, ib = np.nonzero(near)
        if not len(ia):
            return True
        mi, hj = moving[ia], held[ib]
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
