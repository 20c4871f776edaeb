"""Sub-pixel marker corners from straight lines fitted to each marker's four outer edges."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
import numpy.typing as npt

from planhrc.perception.convention import FloatArray

#: One image, or one image per marker (the frames of a burst fitted in one pass).
Images = npt.NDArray[np.uint8] | Sequence[npt.NDArray[np.uint8]]

SAMPLES_ALONG = 20  # points per edge
SAMPLES_ACROSS = 25  # profile samples on each edge's normal
WINDOW_PX = 1.5  # half-width of the gradient centroid window


def refine_corners(grey: npt.NDArray[np.uint8], quads: FloatArray, cells: int = 6) -> FloatArray:
    """Refined TL, TR, BR, BL corners of M markers (M×4×2); a marker that cannot be fitted keeps
    its input corners (see ``fit_corners``)."""
    fitted, ok = fit_corners(grey, quads, cells)
    return np.where(
        ok[:, None, None], fitted, np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    )


def fit_corners(
    grey: Images, quads: FloatArray, cells: int = 6
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """TL, TR, BR, BL corners of M markers (M×4×2) fitted to their edges near the given ones, and
    for each marker whether the fit succeeded (all markers in one pass; ``grey`` is one image,
    or one image per marker).

    Along each edge, the dark-to-light step on the outward normal (within the black border
    cell) is located as the centroid of the rising intensity gradient around its peak,
    which is unbiased for the ramps that antialiasing and bilinear sampling produce; a
    total-least-squares line through those points, intersected with its neighbours, gives
    each corner. A marker fails when an edge has fewer than 4 usable points or a corner would
    move by more than a cell (at least 2 px).
    """
    q = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    if len(q) == 0:
        return q, np.zeros(0, dtype=bool)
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
    # the profile points' x and y apart (M×(4·T·S) each): no strided copies of a pair axis
    xs, ys = (
        (base[..., k, None] + offsets[:, None, None, :] * n[:, :, None, None, k])
        .astype(np.float32)
        .reshape(len(q), -1)
        for k in (0, 1)
    )
    prof = sample_xy(grey, xs, ys).reshape(-1, SAMPLES_ACROSS)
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
    return out, ok


def sample(grey: npt.NDArray[np.uint8], points: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
    """Bilinear grey levels at M groups of points (M×K×2; edge pixels replicated outside the
    image), converting to float only the pixels around each group. A BGR image is converted to
    grey around each group only (the same values as converting it whole)."""
    xs = np.ascontiguousarray(points[..., 0], dtype=np.float32)
    ys = np.ascontiguousarray(points[..., 1], dtype=np.float32)
    return sample_xy(grey, xs, ys)


def sample_xy(
    grey: Images, xs: npt.NDArray[np.float32], ys: npt.NDArray[np.float32]
) -> npt.NDArray[np.float32]:
    """``sample`` with the points' x and y given apart (M×K each); ``grey`` is one image, or
    one image per group (several frames read in one pass)."""
    images = [grey] * len(xs) if isinstance(grey, np.ndarray) else list(grey)
    if len(images) != len(xs):
        raise ValueError(f"{len(images)} images for {len(xs)} groups of points")
    h = np.array([im.shape[0] for im in images], dtype=np.int64)
    w = np.array([im.shape[1] for im in images], dtype=np.int64)
    out = np.zeros(xs.shape, dtype=np.float32)
    if np.isfinite(xs).all() and np.isfinite(ys).all():
        some = np.ones(len(xs), dtype=bool)
        lo = np.stack([xs.min(axis=1), ys.min(axis=1)], axis=1)  # M×2
        hi = np.stack([xs.max(axis=1), ys.max(axis=1)], axis=1)
    else:
        finite = np.isfinite(xs) & np.isfinite(ys)
        some = np.asarray(finite.any(axis=1))
        lo = np.stack([np.where(finite, c, np.inf).min(axis=1) for c in (xs, ys)], axis=1)
        hi = np.stack([np.where(finite, c, -np.inf).max(axis=1) for c in (xs, ys)], axis=1)
    lo = np.floor(np.where(some[:, None], lo, 0.0)) - 1
    hi = np.ceil(np.where(some[:, None], hi, 0.0)) + 2
    x0s = np.clip(lo[:, 0], 0, w - 1).astype(int)
    y0s = np.clip(lo[:, 1], 0, h - 1).astype(int)
    x1s = np.minimum(np.maximum(hi[:, 0], x0s + 1), w).astype(int)
    y1s = np.minimum(np.maximum(hi[:, 1], y0s + 1), h).astype(int)
    for k in range(len(xs)):
        if not some[k]:
            continue
        x0, y0, x1, y1 = int(x0s[k]), int(y0s[k]), int(x1s[k]), int(y1s[k])
        region = images[k][y0:y1, x0:x1]
        if region.ndim == 3:
            region = np.asarray(cv2.cvtColor(region, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
        crop = region.astype(np.float32)
        values = cv2.remap(
            crop,
            (xs[k] - np.float32(x0)).reshape(1, -1),
            (ys[k] - np.float32(y0)).reshape(1, -1),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        out[k] = values.ravel()
    return out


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
