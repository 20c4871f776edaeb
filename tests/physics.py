"""An independent physical checker for the tests, written with shapely (not the planner's code).

States are checked exactly (shapely polygon intersection of the links shrunk by half the tolerance,
docs/spec.md §8.1); motions are checked at densely sampled intermediate configurations, each of
which is a real configuration along the arc — so a motion the planner calls clear can never fail
here, and any contact present at a sample is caught.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame
from planhrc.model.rotation import MovingSide, Rotation, apply_rotation
from planhrc.model.task import PlanningTask
from tests.bfs import bfs_length

TOL = 0.001
SAMPLE_DEG = 0.5


def link_polygons(obj: ArticulatedObject, angles: Sequence[float], base: Sequence[float]) -> list:  # type: ignore[type-arg]
    """Shapely rectangles of every link, each shrunk by half the tolerance on every side."""
    out = []
    x, y = float(base[0]), float(base[1])
    for link, a in zip(obj.links, angles, strict=True):
        t = math.radians(a)
        ex, ey = x + link.length * math.cos(t), y + link.length * math.sin(t)
        seg = shapely.LineString([(x, y), (ex, ey)])
        rect = seg.buffer(link.width / 2, cap_style="flat")
        out.append(rect.buffer(-TOL / 2, join_style="mitre"))
        x, y = ex, ey
    return out


def fold_violation(obj: ArticulatedObject, angles: Sequence[float]) -> int | None:
    """The first joint folded flat back (|θr| = 180°), or None."""
    prev = 0.0
    for k, a in enumerate(angles, start=1):
        rel = (a - prev + 180.0) % 360.0 - 180.0
        prev = a
        if (k > 1 or obj.anchored) and abs(abs(rel) - 180.0) < 1e-6:
            return k
    return None


def state_contacts(obj: ArticulatedObject, angles: Sequence[float]) -> list[tuple[int, int]]:
    """Pairs of non-adjacent links (1-based) that overlap by more than the tolerance."""
    polys = link_polygons(obj, angles, (0.0, 0.0))
    return [
        (i + 1, j + 1)
        for i in range(obj.n)
        for j in range(i + 2, obj.n)
        if polys[i].intersects(polys[j])
    ]


def state_ok(obj: ArticulatedObject, angles: Sequence[float]) -> bool:
    """True when the state has no contact and no fold."""
    return fold_violation(obj, angles) is None and not state_contacts(obj, angles)


def abs_degrees(config: Configuration) -> list[float]:
    """θa in degrees."""
    return list(config.absolute_degrees())


def motion_ok(config: Configuration, rotation: Rotation, sample_deg: float = SAMPLE_DEG) -> bool:
    """True when every sampled configuration along the step is free of contacts and folds."""
    obj = config.object
    after = apply_rotation(config, rotation)
    a0, a1 = abs_degrees(config), abs_degrees(after)
    up = rotation.moving is MovingSide.UPSTREAM
    k = rotation.joint
    moving = list(range(k - 1)) if up else list(range(k - 1, obj.n))
    delta = ((a1[moving[0]] - a0[moving[0]] + 180.0) % 360.0) - 180.0
    rel0 = config.to(Frame.RELATIVE).angles[k - 1]
    start = (float(rel0) + 180.0) % 360.0 - 180.0
    end = start - delta if up else start + delta
    if (k > 1 or obj.anchored) and max(abs(start), abs(end)) >= 180.0 - 1e-9:
        return False  # the joint folds flat back somewhere along the arc
    steps = max(2, math.ceil(abs(delta) / sample_deg) + 1)
    for t in np.linspace(0.0, 1.0, steps):
        angles = list(a0)
        for m in moving:
            angles[m] = a0[m] + t * delta
        if not state_ok(obj, angles):
            return False
    return True


def plan_ok(initial: Configuration, plan: Sequence[Rotation]) -> tuple[bool, str]:
    """Every state and motion of the plan checked; the first failure described."""
    c = initial.to(Frame.RELATIVE)
    if not state_ok(c.object, abs_degrees(c)):
        return False, f"initial state {c.describe()} in contact"
    for i, r in enumerate(plan, start=1):
        if not motion_ok(c, r):
            return False, f"step {i} ({r.describe()}) from {c.describe()} meets a contact"
        c = apply_rotation(c, r)
    return True, ""


def bfs_feasible_length(task: PlanningTask, limit: int = 50_000) -> int | None:
    """Shortest plan over feasible states and sampled-feasible motions (brute force)."""
    start = task.initial.to(Frame.RELATIVE)
    if not state_ok(start.object, abs_degrees(start)):
        return None
    return bfs_length(task, lambda c, r: motion_ok(c, r, sample_deg=1.0), limit)
