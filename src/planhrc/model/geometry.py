"""Physical feasibility (docs/spec.md §8): links as rectangles, contacts at rest and in motion.

The model (docs/feasibility.md): link lk is a rectangle of its length and width spanning from jk
to j(k+1). Adjacent links are pinned one on top of the other, so they never collide, but no joint
may fold flat back (|θr_k| = 180°) or beyond its ``max_fold``. Two non-adjacent links are in
contact when they overlap by more than the tolerance (default 1 mm): each rectangle is shrunk by
half the tolerance on every side and the shrunk rectangles must not meet. A link meets an obstacle
or leaves the table when, shrunk by the whole tolerance, it meets the obstacle polygon or crosses
the table's boundary. For a free object j1 has no fold (l0 is virtual); for an anchored object the
fixture l0 lies along the table's 0° axis behind j1, so j1 folds like any other joint.
A motion — one step, or merged steps about one joint — turns one side of the joint rigidly; it is
feasible when the region the moving side sweeps over the whole arc stays clear of the held side,
the obstacles and the table's edge (exact test: :mod:`planhrc.model.sweep`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.physical import (
    ANCHORED_UPSTREAM,
    DEFAULT_TOLERANCE,
    TIE,
    Contact,
    ContactKind,
    Geometry,
    Region,
    earliest,
    fold_contact,
    require_physical,
)
from planhrc.model.pose import ObjectPose
from planhrc.model.sweep import (
    Array,
    convex_overlap,
    first_sweep_contact,
    points_in_polygon,
    polar_bounds,
    polygons_meet,
    rotate,
    segments_cross,
    sweep_candidates,
)

# The values live in planhrc.model.physical (no numpy); they are served from here too.
__all__ = [
    "ANCHORED_UPSTREAM",
    "DEFAULT_TOLERANCE",
    "Contact",
    "ContactKind",
    "Feasibility",
    "Geometry",
    "Region",
    "require_physical",
]


class Feasibility:
    """Contact tests for one object in one geometry (the planner's, monitor's and simulator's)."""

    def __init__(self, obj: ArticulatedObject, geometry: Geometry | None = None):
        geometry = geometry or Geometry()
        n = obj.n
        self.object = obj
        self.geometry = geometry
        self._lengths: Array = np.array([lk.length for lk in obj.links])
        self._widths: Array = np.array([lk.width for lk in obj.links])
        self._fold: Array = np.array(geometry.fold_limits(obj))
        self._pairs = np.triu_indices(n, k=2)
        self._half_tol = geometry.tolerance / 2
        self._obstacles = [r.array() for r in geometry.obstacles]
        self._table = geometry.table.array() if geometry.table is not None else None

    @property
    def fold_limits(self) -> tuple[float, ...]:
        """Per joint j1..jn, the largest |θr_k| (degrees) a state may have (inf: no fold)."""
        return tuple(float(f) for f in self._fold)

    # --- shapes ---------------------------------------------------------------------------
    def corners(
        self, angles_deg: Sequence[float] | Array, base: Sequence[float] | Array, shrink: float
    ) -> Array:
        """``(n, 4, 2)`` corners of every link rectangle, each shrunk by ``shrink`` per side."""
        t = np.radians(np.asarray(angles_deg, dtype=float))
        u = np.stack([np.cos(t), np.sin(t)], axis=1)
        nrm = np.stack([-u[:, 1], u[:, 0]], axis=1)
        lengths: Array = self._lengths
        widths: Array = self._widths
        steps = u * lengths[:, None]
        starts = np.asarray(base, dtype=float) + np.vstack(
            [np.zeros(2), np.cumsum(steps, axis=0)[:-1]]
        )
        a = starts + u * shrink
        b = starts + steps - u * shrink
        h = (widths / 2 - shrink)[:, None] * nrm
        return np.stack([a - h, b - h, b + h, a + h], axis=1)

    def joints(self, angles_deg: Sequence[float] | Array, base: Sequence[float] | Array) -> Array:
        """``(n+1, 2)`` positions of j1..jn and of ln's far end."""
        t = np.radians(np.asarray(angles_deg, dtype=float))
        lengths: Array = self._lengths
        steps = np.stack([np.cos(t), np.sin(t)], axis=1) * lengths[:, None]
        pts: Array = np.vstack([np.zeros(2), np.cumsum(steps, axis=0)]) + np.asarray(base, float)
        return pts

    # --- states ---------------------------------------------------------------------------
    def pose_contact(self, pose: ObjectPose) -> Contact | None:
        """The first contact of a pose, or None when it is feasible."""
        return self.state_contact(pose.angles, pose.base)

    def state_contact(
        self, angles_deg: Sequence[float] | Array, base: Sequence[float]
    ) -> Contact | None:
        """The first contact of the object with absolute angles ``angles_deg`` and j1 at ``base``."""
        angles = np.asarray(angles_deg, dtype=float)
        rel = np.diff(np.concatenate([[0.0], angles]))
        folded = _wrap(rel)
        fold: Array = self._fold
        bad = np.nonzero(np.abs(folded) > fold)[0]
        if len(bad):
            return self._fold_contact(int(bad[0]) + 1, float(folded[bad[0]]))
        ii, jj = self._pairs
        if len(ii):
            rects = self.corners(angles, base, self._half_tol)
            hit = np.nonzero(convex_overlap(rects[jj], rects[ii]))[0]
            if len(hit):
                return Contact(ContactKind.LINKS, int(jj[hit[-1]]) + 1, int(ii[hit[-1]]) + 1)
        return self._workspace_contact(angles, base)

    def _fold_contact(self, joint: int, folded: float, at: float | None = None) -> Contact:
        return fold_contact(float(self._fold[joint - 1]), joint, folded, at)

    def _workspace_contact(self, angles: Array, base: Sequence[float] | Array) -> Contact | None:
        obstacles: list[Array] = self._obstacles
        table: Array | None = self._table
        if not obstacles and table is None:
            return None
        rects = self.corners(angles, base, self.geometry.tolerance)
        for k in range(self.object.n):
            for region, poly in zip(self.geometry.obstacles, obstacles, strict=True):
                if polygons_meet(rects[k], poly):
                    return Contact(ContactKind.OBSTACLE, k + 1, region=region.name)
            if table is not None and not _inside(rects[k], table):
                return Contact(ContactKind.TABLE, k + 1, region=self.geometry.table.name)  # type: ignore[union-attr]
        return None

    # --- motions --------------------------------------------------------------------------
    def motion_contact(
        self,
        angles_deg: Sequence[float] | Array,
        base: Sequence[float] | Array,
        joint: int,
        degrees: float,
        upstream: bool = False,
        check_start: bool = True,
    ) -> Contact | None:
        """The first contact while turning one side of ``joint`` by ``degrees`` from the state, or
        None when the whole arc is clear. ``check_start=False`` skips the test of the pairs at rest, for a
        caller that knows the state to be feasible."""
        self.object.check_joint(joint)
        if upstream and self.object.anchored:
            raise InvalidValueError(
                "an anchored object has no upstream rotations (docs/spec.md §8.5)"
            )
        n = self.object.n
        angles = np.asarray(angles_deg, dtype=float)
        rel = _wrap(np.diff(np.concatenate([[0.0], angles])))
        fold: Array = self._fold
        end = rel[joint - 1] + (-degrees if upstream else degrees)
        best: tuple[float, Contact] | None = None
        if abs(end) > fold[joint - 1]:
            # The fold grows monotonically along the arc: find where it crosses the limit
            # (a contact between links may still come first).
            lim, start = float(fold[joint - 1]), float(rel[joint - 1])
            at = lim - start if end > start else start + lim
            best = (math.radians(max(0.0, at)), self._fold_contact(joint, end))
        moving = np.arange(joint - 1) if upstream else np.arange(joint - 1, n)
        held = np.arange(joint - 1, n) if upstream else np.arange(joint - 1)
        pivot = self.joints(angles, base)[joint - 1]
        delta = math.radians(degrees)
        if len(moving) and len(held):
            rects = self.corners(angles, base, self._half_tol)
            mask = np.abs(moving[:, None] - held[None, :]) >= 2
            mask &= sweep_candidates(polar_bounds(rects, pivot), moving, held, delta)
            ia, ib = np.nonzero(mask)
            mi, hj = moving[ia], held[ib]
        else:
            mi = hj = np.zeros(0, dtype=np.intp)
        if len(mi):
            t = first_sweep_contact(rects[mi], rects[hj], pivot, delta)
            if check_start:
                t = np.where(convex_overlap(rects[mi], rects[hj]), 0.0, t)
            # The first pair, in order, of those meeting at the first angle (ties within float
            # error are common in symmetric poses): the scalar tests choose alike.
            i = int(np.flatnonzero(t <= t.min() + TIE)[0])
            if np.isfinite(t[i]) and (best is None or t[i] < best[0] - TIE):
                a, b = int(mi[i]) + 1, int(hj[i]) + 1
                best = (float(t[i]), Contact(ContactKind.LINKS, max(a, b), min(a, b)))
        return earliest(best, self._workspace_sweep(angles, base, moving, pivot, delta))

    def _workspace_sweep(
        self,
        angles: Array,
        base: Sequence[float] | Array,
        moving: npt.NDArray[np.intp],
        pivot: Array,
        delta: float,
    ) -> tuple[float, Contact] | None:
        obstacles: list[Array] = self._obstacles
        table: Array | None = self._table
        if not len(moving) or (not obstacles and table is None):
            return None
        rects = self.corners(angles, base, self.geometry.tolerance)[moving]
        best: tuple[float, Contact] | None = None
        regions: list[tuple[Array, Region, ContactKind]] = [
            (poly, r, ContactKind.OBSTACLE)
            for poly, r in zip(obstacles, self.geometry.obstacles, strict=True)
        ]
        if table is not None and self.geometry.table is not None:
            regions.append((table, self.geometry.table, ContactKind.TABLE))
        for poly, region, kind in regions:
            stat = np.broadcast_to(poly, (len(moving), *poly.shape))
            t = first_sweep_contact(rects, np.ascontiguousarray(stat), pivot, delta)
            for k, link in enumerate(moving):
                start_bad = (
                    polygons_meet(rects[k], poly)
                    if kind is ContactKind.OBSTACLE
                    else not _inside(rects[k], poly)
                )
                tk = 0.0 if start_bad else float(t[k])
                if math.isfinite(tk) and (best is None or tk < best[0] - TIE):
                    best = (tk, Contact(kind, int(link) + 1, region=region.name))
        return best

    def rotated(
        self,
        angles_deg: Sequence[float] | Array,
        base: Sequence[float] | Array,
        joint: int,
        degrees: float,
        upstream: bool,
    ) -> tuple[Array, Array]:
        """Absolute angles and base after turning one side of ``joint`` by ``degrees``."""
        angles = np.array(angles_deg, dtype=float)
        b = np.asarray(base, dtype=float)
        if upstream:
            pivot = self.joints(angles, b)[joint - 1]
            angles[: joint - 1] += degrees
            b = rotate(b, pivot, math.radians(degrees))
        else:
            angles[joint - 1 :] += degrees
        return np.mod(angles, 360.0), b


def _wrap(deg: Array) -> Array:
    """Angles brought into [−180, 180)."""
    out: Array = np.mod(deg + 180.0, 360.0) - 180.0
    return out


def _inside(rect: Array, poly: Array) -> bool:
    """True when a (shrunk) link rectangle lies inside the table polygon."""
    if not points_in_polygon(rect, poly).all():
        return False
    sa, ea = np.roll(rect, 0, axis=0), np.roll(rect, -1, axis=0)
    sb, eb = poly, np.roll(poly, -1, axis=0)
    return not bool(segments_cross(sa[:, None], ea[:, None], sb[None, :], eb[None, :]).any())
