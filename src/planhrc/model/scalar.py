"""The contact tests of :class:`planhrc.model.geometry.Feasibility` in pure Python (math module).

Why a second, hand-written kernel: ``planhrc plan`` is a one-shot process, and on a small object
importing numpy (100–150 ms on the reference host) costs far more than the whole check of a plan;
numpy's per-call overhead also dominates for a few links. This module answers the same questions
with the same arithmetic — the same shrunk rectangles, the separating-axis test of
:func:`planhrc.model.sweep.convex_overlap`, the exact rotation sweep of
:func:`planhrc.model.sweep.first_sweep_contact` (each vertex's circle against each edge, the first
crossing along the arc), the same pair order and the same :class:`Contact` values — one pair at a
time. Tests hold it against ``Feasibility`` on random objects, states and motions.
:func:`planhrc.model.contacts.contact_tests` is the one place that chooses between the two.

Points are ``(x, y)`` tuples; a polygon is a sequence of them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.physical import (
    TIE,
    Contact,
    ContactKind,
    Geometry,
    Region,
    earliest,
    fold_contact,
)

Point = tuple[float, float]
Polygon = Sequence[Point]

_TWO_PI = 2.0 * math.pi
_EPS = 1e-12
_REACH_EPS = 1e-9


# --- the kernel: sweep.py's tests, one polygon (pair) at a time ----------------------------------
def convex_overlap(a: Polygon, b: Polygon) -> bool:
    """Separating-axis test for two convex polygons: True when they meet."""
    for poly in (a, b):
        m = len(poly)
        for i in range(m):
            sx, sy = poly[i]
            ex, ey = poly[(i + 1) % m]
            nx, ny = sy - ey, ex - sx  # the edge's normal (−dy, dx)
            pa = [nx * x + ny * y for x, y in a]
            pb = [nx * x + ny * y for x, y in b]
            if max(pa) < min(pb) or max(pb) < min(pa):
                return False
    return True


def _orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def segments_cross(p1: Point, p2: Point, q1: Point, q2: Point) -> bool:
    """True when segment p1p2 meets segment q1q2 (collinear ones when their extents overlap)."""
    d1 = _orient(*q1, *q2, *p1)
    d2 = _orient(*q1, *q2, *p2)
    if abs(d1) < _EPS and abs(d2) < _EPS:
        return all(
            min(p1[c], p2[c]) <= max(q1[c], q2[c]) and min(q1[c], q2[c]) <= max(p1[c], p2[c])
            for c in (0, 1)
        )
    if d1 * d2 > 0:
        return False
    return _orient(*p1, *p2, *q1) * _orient(*p1, *p2, *q2) <= 0


def _edges_cross(a: Polygon, b: Polygon) -> bool:
    na, nb = len(a), len(b)
    return any(
        segments_cross(a[i], a[(i + 1) % na], b[k], b[(k + 1) % nb])
        for i in range(na)
        for k in range(nb)
    )


def point_in_polygon(point: Point, poly: Polygon) -> bool:
    """Even–odd rule: True when the point lies inside the simple polygon."""
    px, py = point
    inside = False
    m = len(poly)
    for i in range(m):
        sx, sy = poly[i]
        ex, ey = poly[(i + 1) % m]
        if (sy > py) != (ey > py) and px < sx + (py - sy) * (ex - sx) / (ey - sy):
            inside = not inside
    return inside


def polygons_meet(a: Polygon, b: Polygon) -> bool:
    """True when two simple polygons (either may be non-convex) share any point."""
    return _edges_cross(a, b) or point_in_polygon(a[0], b) or point_in_polygon(b[0], a)


def inside(rect: Polygon, poly: Polygon) -> bool:
    """True when a (shrunk) link rectangle lies inside the table polygon."""
    return all(point_in_polygon(p, poly) for p in rect) and not _edges_cross(rect, poly)


def _arc_hits(
    verts: Polygon, edges_of: Polygon, px: float, py: float, delta: float, best: float
) -> float:
    """The smallest of ``best`` and the angle along the turn (radians) at which a vertex of
    ``verts``, turning about ``(px, py)`` by ``delta``, first meets an edge of ``edges_of``."""
    span = abs(delta)
    sign = 1.0 if delta >= 0 else -1.0
    m = len(edges_of)
    edges = []  # per edge, what does not depend on the vertex (degenerate edges never meet)
    for i in range(m):
        sx, sy = edges_of[i]
        ex, ey = edges_of[(i + 1) % m]
        ax, ay = sx - px, sy - py
        dx, dy = ex - sx, ey - sy
        qa = dx * dx + dy * dy
        if qa > _EPS:
            edges.append((ax, ay, dx, dy, qa, 2.0 * (ax * dx + ay * dy), ax * ax + ay * ay))
    for x, y in verts:
        vx, vy = x - px, y - py
        r2 = vx * vx + vy * vy
        start = math.atan2(vy, vx)
        for ax, ay, dx, dy, qa, qb, a2 in edges:
            qc = a2 - r2
            disc = qb * qb - 4.0 * qa * qc
            if not disc >= 0:
                continue
            root = math.sqrt(disc)
            for s in ((-qb - root) / (2 * qa), (-qb + root) / (2 * qa)):
                if not (-1e-12 <= s <= 1 + 1e-12):
                    continue
                travel = (sign * (math.atan2(ay + s * dy, ax + s * dx) - start)) % _TWO_PI
                if travel > _TWO_PI - 1e-9:
                    travel = 0.0  # a vertex already on the segment: contact at angle 0
                if travel <= span + 1e-12 and travel < best:
                    best = travel
    return best


def first_sweep_contact(moving: Polygon, static: Polygon, pivot: Point, delta: float) -> float:
    """First contact angle (radians along the turn; 0 = already touching; inf = never) of the
    moving polygon turning about ``pivot`` by ``delta`` against the static one."""
    px, py = pivot
    # The moving polygon's vertices against the static edges; the static polygon's vertices,
    # seen from the moving one, turn the other way.
    best = _arc_hits(moving, static, px, py, delta, math.inf)
    return _arc_hits(static, moving, px, py, -delta, best)


def _centre(rect: Sequence[Point]) -> Point:
    """The centre of a rectangle (the mean of its corners)."""
    (ax, ay), (bx, by), (cx, cy), (dx, dy) = rect
    return ((ax + bx + cx + dx) / 4, (ay + by + cy + dy) / 4)


def rotate(point: Point, pivot: Point, angle: float) -> Point:
    """A point turned about a pivot by an angle in radians (counter-clockwise positive)."""
    c, s = math.cos(angle), math.sin(angle)
    rx, ry = point[0] - pivot[0], point[1] - pivot[1]
    return (rx * c - ry * s + pivot[0], rx * s + ry * c + pivot[1])


def _wrap(deg: float) -> float:
    """An angle brought into [−180, 180)."""
    return (deg + 180.0) % 360.0 - 180.0


# --- the tests ----------------------------------------------------------------------------------
class ScalarFeasibility:
    """:class:`planhrc.model.geometry.Feasibility`'s state and motion tests, without numpy."""

    def __init__(self, obj: ArticulatedObject, geometry: Geometry | None = None):
        geometry = geometry or Geometry()
        self.object = obj
        self.geometry = geometry
        self._fold = geometry.fold_limits(obj)
        self._lengths = [lk.length for lk in obj.links]
        self._widths = [lk.width for lk in obj.links]
        self._half_tol = geometry.tolerance / 2
        # Circumscribed radius of each shrunk rectangle: the motion test's broad phase.
        self._radius = [
            0.5 * math.hypot(lk.length - geometry.tolerance, lk.width - geometry.tolerance)
            for lk in obj.links
        ]
        regions: list[tuple[Region, ContactKind]] = [
            (r, ContactKind.OBSTACLE) for r in geometry.obstacles
        ]
        if geometry.table is not None:
            regions.append((geometry.table, ContactKind.TABLE))
        self._regions = regions

    @property
    def fold_limits(self) -> tuple[float, ...]:
        """Per joint j1..jn, the largest |θr_k| (degrees) a state may have (inf: no fold)."""
        return self._fold

    # --- shapes ---------------------------------------------------------------------------
    def joints(self, angles_deg: Sequence[float], base: Sequence[float]) -> list[Point]:
        """Positions of j1..jn and of ln's far end (n+1 points)."""
        return joint_positions(self.object, angles_deg, base)

    def corners(
        self, angles_deg: Sequence[float], base: Sequence[float], shrink: float
    ) -> list[tuple[Point, Point, Point, Point]]:
        """The four corners of every link rectangle, each shrunk by ``shrink`` per side."""
        bx, by = float(base[0]), float(base[1])
        sx = sy = 0.0
        out = []
        for length, width, a in zip(self._lengths, self._widths, angles_deg, strict=True):
            t = math.radians(a)
            ux, uy = math.cos(t), math.sin(t)
            stx, sty = ux * length, uy * length
            ox, oy = bx + sx, by + sy
            ax, ay = ox + ux * shrink, oy + uy * shrink
            ex, ey = ox + stx - ux * shrink, oy + sty - uy * shrink
            half = width / 2 - shrink
            hx, hy = half * -uy, half * ux
            out.append(
                ((ax - hx, ay - hy), (ex - hx, ey - hy), (ex + hx, ey + hy), (ax + hx, ay + hy))
            )
            sx += stx
            sy += sty
        return out

    # --- states ---------------------------------------------------------------------------
    def state_contact(self, angles_deg: Sequence[float], base: Sequence[float]) -> Contact | None:
        """The first contact of the object with absolute angles ``angles_deg`` and j1 at ``base``."""
        angles = [float(a) for a in angles_deg]
        prev = 0.0
        for k, a in enumerate(angles):
            folded = _wrap(a - prev)
            prev = a
            if abs(folded) > self._fold[k]:
                return fold_contact(self._fold[k], k + 1, folded)
        n = len(angles)
        if n >= 3:
            rects = self.corners(angles, base, self._half_tol)
            centres = [_centre(r) for r in rects]
            radius = self._radius
            # Feasibility reports the last overlapping pair in (i, j) order, i < j − 1; two links
            # whose circumscribed discs are apart cannot overlap.
            for i in range(n - 3, -1, -1):
                xi, yi = centres[i]
                for j in range(n - 1, i + 1, -1):
                    xj, yj = centres[j]
                    reach = radius[i] + radius[j] + _REACH_EPS
                    if (xi - xj) ** 2 + (yi - yj) ** 2 <= reach * reach and convex_overlap(
                        rects[j], rects[i]
                    ):
                        return Contact(ContactKind.LINKS, j + 1, i + 1)
        return self._workspace_contact(angles, base)

    def _workspace_contact(self, angles: Sequence[float], base: Sequence[float]) -> Contact | None:
        if not self._regions:
            return None
        rects = self.corners(angles, base, self.geometry.tolerance)
        table = self.geometry.table
        for k, rect in enumerate(rects):
            for region in self.geometry.obstacles:
                if polygons_meet(rect, region.points):
                    return Contact(ContactKind.OBSTACLE, k + 1, region=region.name)
            if table is not None and not inside(rect, table.points):
                return Contact(ContactKind.TABLE, k + 1, region=table.name)
        return None

    # --- motions --------------------------------------------------------------------------
    def motion_contact(
        self,
        angles_deg: Sequence[float],
        base: Sequence[float],
        joint: int,
        degrees: float,
        upstream: bool = False,
        check_start: bool = True,
    ) -> Contact | None:
        """The first contact while turning one side of ``joint`` by ``degrees`` from the state, or
        None when the whole arc is clear (``check_start=False``: the state is known feasible)."""
        self.object.check_joint(joint)
        if upstream and self.object.anchored:
            raise InvalidValueError(
                "an anchored object has no upstream rotations (docs/spec.md §8.5)"
            )
        n = self.object.n
        angles = [float(a) for a in angles_deg]
        j = joint - 1
        start = _wrap(angles[j] - (angles[j - 1] if j else 0.0))
        end = start + (-degrees if upstream else degrees)
        best: tuple[float, Contact] | None = None
        lim = self._fold[j]
        if abs(end) > lim:
            # The fold grows monotonically along the arc: where it crosses the limit.
            at = lim - start if end > start else start + lim
            best = (math.radians(max(0.0, at)), fold_contact(lim, joint, end))
        moving = range(j) if upstream else range(j, n)
        held = range(j, n) if upstream else range(j)
        pivot = self.joints(angles, base)[j]
        delta = math.radians(degrees)
        if len(moving) and len(held):
            rects = self.corners(angles, base, self._half_tol)
            hits = []
            for a, b in self._candidates(rects, pivot, delta, moving, held):
                if check_start and convex_overlap(rects[a], rects[b]):
                    hits.append((0.0, a, b))
                else:
                    t = first_sweep_contact(rects[a], rects[b], pivot, delta)
                    if t < math.inf:
                        hits.append((t, a, b))
            if hits:
                # The first pair, in order, of those meeting at the first angle (as Feasibility).
                least = min(t for t, _, _ in hits)
                first, a, b = next(h for h in hits if h[0] <= least + TIE)
                if best is None or first < best[0] - TIE:
                    a, b = a + 1, b + 1
                    best = (first, Contact(ContactKind.LINKS, max(a, b), min(a, b)))
        return earliest(best, self._workspace_sweep(angles, base, moving, pivot, delta))

    def _candidates(
        self,
        rects: list[tuple[Point, Point, Point, Point]],
        pivot: Point,
        delta: float,
        moving: range,
        held: range,
    ) -> list[tuple[int, int]]:
        """The non-adjacent (moving, held) pairs, in Feasibility's order, that can meet during
        the turn: a link lies within its circumscribed disc, so a pair can meet only when the arc
        the moving centre travels passes within the sum of the radii of the held centre."""
        px, py = pivot
        centre = []
        for r in rects:
            cx, cy = _centre(r)
            cx, cy = cx - px, cy - py
            centre.append((cx, cy, math.hypot(cx, cy), math.atan2(cy, cx)))
        c, s = math.cos(delta), math.sin(delta)
        sign, span = math.copysign(1.0, delta), abs(delta)
        radius = self._radius
        out = []
        for a in moving:
            mx, my, mr, mphi = centre[a]
            ex, ey = mx * c - my * s, mx * s + my * c
            for b in held:
                if abs(a - b) < 2:
                    continue
                hx, hy, hr, hphi = centre[b]
                reach = radius[a] + radius[b] + _REACH_EPS
                if abs(mr - hr) > reach:  # every gap below is at least the radial one
                    continue
                if (sign * (hphi - mphi)) % _TWO_PI <= span:
                    gap = abs(mr - hr)
                else:
                    gap = min(math.hypot(hx - mx, hy - my), math.hypot(hx - ex, hy - ey))
                if gap <= reach:
                    out.append((a, b))
        return out

    def _workspace_sweep(
        self,
        angles: Sequence[float],
        base: Sequence[float],
        moving: range,
        pivot: Point,
        delta: float,
    ) -> tuple[float, Contact] | None:
        if not len(moving) or not self._regions:
            return None
        rects = self.corners(angles, base, self.geometry.tolerance)
        best: tuple[float, Contact] | None = None
        for region, kind in self._regions:
            poly = region.points
            for k in moving:
                rect = rects[k]
                start_bad = (
                    polygons_meet(rect, poly)
                    if kind is ContactKind.OBSTACLE
                    else not inside(rect, poly)
                )
                t = 0.0 if start_bad else first_sweep_contact(rect, poly, pivot, delta)
                if math.isfinite(t) and (best is None or t < best[0] - TIE):
                    best = (t, Contact(kind, k + 1, region=region.name))
        return best

    def rotated(
        self,
        angles_deg: Sequence[float],
        base: Sequence[float],
        joint: int,
        degrees: float,
        upstream: bool,
    ) -> tuple[list[float], Point]:
        """Absolute angles and base after turning one side of ``joint`` by ``degrees``."""
        return turned(self.object, angles_deg, base, joint, degrees, upstream)


def joint_positions(
    obj: ArticulatedObject, angles_deg: Sequence[float], base: Sequence[float]
) -> list[Point]:
    """Positions of j1..jn and of ln's far end (n+1 points), summed as numpy's cumsum does."""
    bx, by = float(base[0]), float(base[1])
    sx = sy = 0.0
    out = [(0.0 + bx, 0.0 + by)]
    for link, a in zip(obj.links, angles_deg, strict=True):
        t = math.radians(a)
        sx += math.cos(t) * link.length
        sy += math.sin(t) * link.length
        out.append((sx + bx, sy + by))
    return out


def turned(
    obj: ArticulatedObject,
    angles_deg: Sequence[float],
    base: Sequence[float],
    joint: int,
    degrees: float,
    upstream: bool,
) -> tuple[list[float], Point]:
    """Absolute angles (in [0, 360)) and base after turning one side of ``joint`` by ``degrees``:
    :meth:`Feasibility.rotated`'s arithmetic on plain floats."""
    angles = [float(a) for a in angles_deg]
    b = (float(base[0]), float(base[1]))
    if upstream:
        pivot = joint_positions(obj, angles, b)[joint - 1]
        for m in range(joint - 1):
            angles[m] += degrees
        b = rotate(b, pivot, math.radians(degrees))
    else:
        for m in range(joint - 1, len(angles)):
            angles[m] += degrees
    return [a % 360.0 for a in angles], b
