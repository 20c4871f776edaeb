"""Sub-pixel marker corners from straight lines fitted to each marker's four outer edges."""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from planhrc.perception.convention import FloatArray

SAMPLES_ALONG = 20  # points per edge
SAMPLES_ACROSS = 25  # profile samples on each edge's normal
WINDOW_PX = 1.5  # half-width of the gradient centroid window


def refine_corners(grey: npt.NDArray[np.uint8], quads: FloatArray, cells: int = 6) -> FloatArray:
    """Refined TL, TR, BR, BL corners of M markers (M×4×2), all markers in one pass.

    Along each edge, the dark-to-light step on the outward normal (within the black border
    cell) is located as the centroid of the rising intensity gradient around its peak,
    which is unbiased for the ramps that antialiasing and bilinear sampling produce; a
    total-least-squares line through those points, intersected with its neighbours, gives
    each corner. A marker whose edges cannot be fitted keeps its input corners.
    """
    q = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    if len(q) == 0:
        return q
    nxt = np.roll(q, -1, axis=1)
    sides = np.linalg.norm(nxt - q, axis=2)  # M×4
    cell = sides.mean(axis=1) / cells  # M
    reach = np.maximum(1.0, 0.7 * cell)
    unit = np.linspace(-1.0, 1.0, SAMPLES_ACROSS)
    offsets = reach[:, None] * unit[None, :]  # M×S
    step = 2 * reach / (SAMPLES_ACROSS - 1)  # M
    ts = np.linspace(0.12, 0.88, SAMPLES_ALONG)
    d = (nxt - q) / np.maximum(sides, 1e-9)[..., None]
    n = np.stack([-d[..., 1], d[..., 0]], axis=-1)  # M×4×2
    mid = (q + nxt) / 2 - q.mean(axis=1, keepdims=True)
    n = np.where((np.sum(n * mid, axis=-1) < 0)[..., None], -n, n)
    base = q[:, :, None, :] + ts[None, None, :, None] * (nxt - q)[:, :, None, :]  # M×4×T×2
    pts = base[:, :, :, None, :] + offsets[:, None, None, :, None] * n[:, :, None, None, :]
    flat = pts.reshape(-1, SAMPLES_ACROSS, 2).astype(np.float32)
    prof = cv2.remap(
        grey.astype(np.float32),
        flat[..., 0],
        flat[..., 1],
        cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_REPLICATE,
    )
    grad = np.diff(prof, axis=1)  # R×(S−1), R = M·4·T
    rows = grad.shape[0]
    per_row_step = np.repeat(step, 4 * SAMPLES_ALONG)
    half = np.maximum(1, np.round(WINDOW_PX / per_row_step)).astype(int)
    peak = np.argmax(grad, axis=1)
    idx = np.arange(grad.shape[1])[None, :]
    weights = np.where(np.abs(idx - peak[:, None]) <= half[:, None], np.maximum(grad, 0), 0)
    pos = (weights * idx).sum(axis=1) / np.maximum(weights.sum(axis=1), 1e-6)
    off0 = np.repeat(offsets[:, 0], 4 * SAMPLES_ALONG)
    dist = (off0 + (pos + 0.5) * per_row_step).reshape(len(q), 4, SAMPLES_ALONG)
    strength = grad[np.arange(rows), peak].reshape(len(q), 4, SAMPLES_ALONG)
    edge = base + dist[..., None] * n[:, :, None, :]  # M×4×T×2
    good = strength > 0.25 * np.maximum(np.median(strength, axis=2, keepdims=True), 1.0)
    centre, direction = _fit_lines(edge, good)
    out = _intersect(centre[:, [3, 0, 1, 2]], direction[:, [3, 0, 1, 2]], centre, direction)
    ok = (
        (good.sum(axis=2).min(axis=1) >= 4)
        & np.all(np.isfinite(out), axis=(1, 2))
        & (np.abs(out - q).max(axis=(1, 2)) <= np.maximum(2.0, cell))
    )
    return np.where(ok[:, None, None], out, q)


def _fit_lines(points: FloatArray, mask: npt.NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """Total-least-squares lines (a point and a unit direction) through masked points, batched."""
    w = mask.astype(np.float64)
    count = np.maximum(w.sum(axis=-1), 1.0)
    c = (points * w[..., None]).sum(axis=-2) / count[..., None]
    r = (points - c[..., None, :]) * np.sqrt(w)[..., None]
    sxx, syy = (r[..., 0] ** 2).sum(-1), (r[..., 1] ** 2).sum(-1)
    sxy = (r[..., 0] * r[..., 1]).sum(-1)
    theta = 0.5 * np.arctan2(2 * sxy, sxx - syy)
    return c, np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def _intersect(c1: FloatArray, d1: FloatArray, c2: FloatArray, d2: FloatArray) -> FloatArray:
    """Where line (c1, d1) meets line (c2, d2), elementwise; NaN for parallel lines."""
    det = d1[..., 0] * -d2[..., 1] + d2[..., 0] * d1[..., 1]
    rhs = c2 - c1
    t = (rhs[..., 0] * -d2[..., 1] + d2[..., 0] * rhs[..., 1]) / np.where(
        np.abs(det) < 1e-9, np.nan, det
    )
    return np.asarray(c1 + t[..., None] * d1, dtype=np.float64)
