"""Exact planar contact tests for polygons at rest and for a polygon rotating about a point.

Written on numpy rather than shapely because the planner asks these questions thousands of times
per search on small fixed shapes (rectangles): a vectorised test over every pair at once costs
tens of microseconds, where one shapely call per pair costs that much for each pair.

Rotation sweeps are exact (no sampling): two closed polygons that are disjoint at the start of a
rigid rotation and meet later first touch where a vertex of one lies on an edge of the other.
So a rotation by ``delta`` is contact-free exactly when the polygons are disjoint at the start and
no vertex of the moving polygon, turning about the pivot, crosses an edge of the static one, and
no vertex of the static polygon, turning by ``−delta`` in the moving polygon's frame, crosses an
edge of the moving one. Each crossing is a circle–segment intersection whose angle along the arc
is the contact angle; the smallest one is the first contact.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
TWO_PI = 2.0 * np.pi
_EPS = 1e-12


def edges(polys: Array) -> tuple[Array, Array]:
    """Start and end points of every edge of polygons ``(..., V, 2)``: two ``(..., V, 2)`` arrays."""
    # (np.roll does the same, at several times the cost on these small arrays)
    return polys, np.concatenate([polys[..., 1:, :], polys[..., :1, :]], axis=-2)


def convex_overlap(a: Array, b: Array) -> npt.NDArray[np.bool_]:
    """Separating-axis test for convex polygons ``a[p]`` and ``b[p]`` (``(P, V, 2)``): True = meet."""
    axes = []
    for poly in (a, b):
        s, e = edges(poly)
        d = e - s
        axes.append(np.stack([-d[..., 1], d[..., 0]], axis=-1))
    ax = np.concatenate(axes, axis=1)  # (P, Va+Vb, 2)
    pa = np.einsum("pkd,pvd->pkv", ax, a)
    pb = np.einsum("pkd,pvd->pkv", ax, b)
    separated = (pa.max(axis=2) < pb.min(axis=2)) | (pb.max(axis=2) < pa.min(axis=2))
    result: npt.NDArray[np.bool_] = ~separated.any(axis=1)
    return result


def segments_cross(p1: Array, p2: Array, q1: Array, q2: Array) -> npt.NDArray[np.bool_]:
    """True where segment p1p2 meets segment q1q2 (broadcast shapes, last axis 2)."""

    def orient(a: Array, b: Array, c: Array) -> Array:
        return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (
            c[..., 0] - a[..., 0]
        )

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    result: npt.NDArray[np.bool_] = (d1 * d2 <= 0) & (d3 * d4 <= 0)
    # Collinear segments: the orientation test above is true; keep only overlapping extents.
    collinear = (np.abs(d1) < _EPS) & (np.abs(d2) < _EPS)
    if collinear.any():
        lo_p, hi_p = np.minimum(p1, p2), np.maximum(p1, p2)
        lo_q, hi_q = np.minimum(q1, q2), np.maximum(q1, q2)
        overlap = np.all((lo_p <= hi_q) & (lo_q <= hi_p), axis=-1)
        result = np.where(collinear, overlap, result)
    return result


def points_in_polygon(points: Array, poly: Array) -> npt.NDArray[np.bool_]:
    """Even–odd rule: which of ``points`` ``(K, 2)`` lie inside the simple polygon ``(V, 2)``."""
    s, e = edges(poly)
    px, py = points[:, None, 0], points[:, None, 1]
    sx, sy, ex, ey = s[None, :, 0], s[None, :, 1], e[None, :, 0], e[None, :, 1]
    straddles = (sy > py) != (ey > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = sx + (py - sy) * (ex - sx) / (ey - sy)
    crossings = straddles & (px < x_at)
    inside: npt.NDArray[np.bool_] = (crossings.sum(axis=1) % 2) == 1
    return inside


def polygons_meet(a: Array, b: Array) -> bool:
    """True when two simple polygons (either may be non-convex) share any point."""
    sa, ea = edges(a)
    sb, eb = edges(b)
    if segments_cross(sa[:, None], ea[:, None], sb[None, :], eb[None, :]).any():
        return True
    return bool(points_in_polygon(a[:1], b).any() or points_in_polygon(b[:1], a).any())


def arc_hits(
    vertices: Array, seg_start: Array, seg_end: Array, pivot: Array, delta: float | Array
) -> Array:
    """Angle (radians, ≥ 0, along the turn) at which each vertex, turning about ``pivot`` by
    ``delta``, first meets each segment; ``inf`` where it never does. Shapes broadcast over the
    leading axes: ``vertices`` ``(..., 2)`` against segments ``(..., 2)``."""
    v = vertices - pivot
    a = seg_start - pivot
    d = seg_end - seg_start
    vx, vy, ax, ay, dx, dy = v[..., 0], v[..., 1], a[..., 0], a[..., 1], d[..., 0], d[..., 1]
    r2 = vx * vx + vy * vy
    qa = dx * dx + dy * dy
    qb = 2.0 * (ax * dx + ay * dy)
    qc = ax * ax + ay * ay - r2
    disc = qb * qb - 4.0 * qa * qc
    out = np.full(np.broadcast_shapes(r2.shape, qa.shape), np.inf)
    ok = (disc >= 0) & (qa > _EPS)
    if not ok.any():
        return out
    root = np.sqrt(np.where(ok, disc, 0.0))
    qa_safe = np.where(ok, qa, 1.0)
    start_angle = np.arctan2(vy, vx)
    span = np.abs(delta)
    sign = np.where(np.asarray(delta) >= 0, 1.0, -1.0)
    for s in ((-qb - root) / (2 * qa_safe), (-qb + root) / (2 * qa_safe)):
        valid = ok & (s >= -1e-12) & (s <= 1 + 1e-12)
        q = a + s[..., None] * d
        ang = np.arctan2(q[..., 1], q[..., 0])
        travel = np.mod(sign * (ang - start_angle), TWO_PI)
        # A vertex already on the segment at the start is a contact at angle 0.
        travel = np.where(travel > TWO_PI - 1e-9, 0.0, travel)
        hit = valid & (travel <= span + 1e-12)
        out = np.where(hit, np.minimum(out, travel), out)
    return out


def rotate(points: Array, pivot: Array, angle: float) -> Array:
    """Points turned about a pivot by an angle in radians (counter-clockwise positive)."""
    c, s = np.cos(angle), np.sin(angle)
    rel = points - pivot
    return (
        np.stack([rel[..., 0] * c - rel[..., 1] * s, rel[..., 0] * s + rel[..., 1] * c], axis=-1)
        + pivot
    )


def first_sweep_contact(moving: Array, static: Array, pivot: Array, delta: float | Array) -> Array:
    """First contact angle (radians along the turn; 0 = already touching; inf = never) of each
    moving polygon ``(P, V, 2)`` turning about ``pivot`` by ``delta`` against ``static[p]``;
    ``pivot`` may be ``(P, 2)`` and ``delta`` ``(P,)`` for one turn per pair."""
    if np.ndim(pivot) == 2:
        pivot = pivot[:, None, None, :]
    if np.ndim(delta) == 1:
        delta = np.asarray(delta)[:, None, None]
    sm, em = edges(moving)
    ss, es = edges(static)
    if moving.shape[1] != static.shape[1]:
        # Vertices of the moving polygon against the static edges: (P, V, 1, 2) vs (P, 1, W, 2).
        t1 = arc_hits(moving[:, :, None, :], ss[:, None, :, :], es[:, None, :, :], pivot, delta)
        # Vertices of the static polygon, seen from the moving one, turn the other way.
        t2 = arc_hits(static[:, :, None, :], sm[:, None, :, :], em[:, None, :, :], pivot, -delta)
        both: Array = np.minimum(t1.min(axis=(1, 2)), t2.min(axis=(1, 2)))
        return both
    # One call for both halves: the vertices of the moving polygon against the static edges
    # (turning by delta), and the vertices of the static one, seen from the moving polygon,
    # against its edges (turning the other way); (P, 2V, 1, 2) against (P, 2V, W, 2).
    v = moving.shape[1]
    verts = np.concatenate([moving, static], axis=1)[:, :, None, :]
    starts = np.concatenate([np.repeat(ss[:, None], v, 1), np.repeat(sm[:, None], v, 1)], axis=1)
    ends = np.concatenate([np.repeat(es[:, None], v, 1), np.repeat(em[:, None], v, 1)], axis=1)
    turn = np.concatenate([np.ones(v), -np.ones(v)])[None, :, None] * delta
    t = arc_hits(verts, starts, ends, pivot, turn)
    first: Array = t.min(axis=(1, 2))
    return first


def polar_bounds(polys: Array, pivot: Array) -> tuple[Array, Array, Array, Array]:
    """Each convex polygon ``(P, V, 2)`` as seen from ``pivot``: nearest and farthest distance,
    the angle of its centre and the angular half-width (π when it holds or nearly holds the pivot).
    Used as a broad phase: a turning polygon stays inside its polar box swept by the turn."""
    rel = polys - pivot
    far = np.sqrt(np.max(np.sum(rel * rel, axis=-1), axis=-1))
    s, e = edges(rel)
    d = e - s
    dd = np.maximum(np.sum(d * d, axis=-1), _EPS)
    t = np.clip(-np.sum(s * d, axis=-1) / dd, 0.0, 1.0)
    closest = s + t[..., None] * d
    near = np.sqrt(np.min(np.sum(closest * closest, axis=-1), axis=-1))
    cross = s[..., 0] * e[..., 1] - s[..., 1] * e[..., 0]
    inside = np.all(cross >= 0, axis=-1) | np.all(cross <= 0, axis=-1)
    near = np.where(inside, 0.0, near)
    centre = rel.mean(axis=-2)
    c_ang = np.arctan2(centre[..., 1], centre[..., 0])
    v_ang = np.arctan2(rel[..., 1], rel[..., 0])
    spread = np.abs(np.mod(v_ang - c_ang[..., None] + np.pi, TWO_PI) - np.pi).max(axis=-1)
    half = np.where(inside | (near < 1e-9) | (spread >= np.pi / 2), np.pi, spread)
    return near, far, c_ang, half


def sweep_candidates(
    bounds: tuple[Array, Array, Array, Array],
    moving: npt.NDArray[np.intp],
    static: npt.NDArray[np.intp],
    delta: float,
) -> npt.NDArray[np.bool_]:
    """``(M, S)`` mask of the (moving, static) pairs whose polar boxes (from :func:`polar_bounds`
    of every polygon, indexed by ``moving`` and ``static``) meet during the turn."""
    near, far, centre, half = bounds
    mn, mf, mc, mh = near[moving], far[moving], centre[moving], half[moving]
    sn, sf, sc, sh = near[static], far[static], centre[static], half[static]
    mc = mc + delta / 2
    mh = np.where(mh >= np.pi, np.pi, mh + abs(delta) / 2)
    radial = (mn[:, None] <= sf[None, :]) & (sn[None, :] <= mf[:, None])
    gap = np.abs(np.mod(mc[:, None] - sc[None, :] + np.pi, TWO_PI) - np.pi)
    angular = gap <= mh[:, None] + sh[None, :] + 1e-9
    result: npt.NDArray[np.bool_] = radial & angular
    return result
