"""Sub-pixel marker corners from straight lines fitted to each marker's four outer edges."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
import numpy.typing as npt

from planhrc.perception.convention import FloatArray

#: One image, or one image per marker (the frames of a burst fitted in one pass).
Images = npt.NDArray[np.uint8] | Sequence[npt.NDArray[np.uint8]]
FloatArray32 = npt.NDArray[np.float32]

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
    grey: Images, quads: FloatArray, cells: int = 6, patches: Patches | None = None
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """TL, TR, BR, BL corners of M markers (M×4×2) fitted to their edges near the given ones, and
    for each marker whether the fit succeeded (all markers in one pass; ``grey`` is one image,
    or one image per marker; ``patches``: the markers' regions already gathered, e.g.
    ``Patches.around(grey, quads, search_pad(quads, cells))``, else gathered here).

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
    sampled = sample_xy(grey, xs, ys) if patches is None else patches.sample(xs, ys)
    prof = sampled.reshape(-1, SAMPLES_ACROSS)
    grad = np.diff(prof, axis=1)  # R×(S−1), R = M·4·T
    rows = grad.shape[0]
    per_row_step = np.repeat(step, 4 * SAMPLES_ALONG)
    half = np.maximum(1, np.round(WINDOW_PX / per_row_step)).astype(int)
    peak = np.argmax(grad, axis=1)
    idx = np.arange(grad.shape[1])
    # the rising gradient within ``half`` samples of its peak, and its centroid
    window = (idx >= (peak - half)[:, None]) & (idx <= (peak + half)[:, None])
    weights = np.maximum(grad, 0) * window
    pos = (weights @ idx.astype(np.float32)) / np.maximum(weights.sum(axis=1), 1e-6)
    off0 = np.repeat(offsets[:, 0], 4 * SAMPLES_ALONG)
    dist = (off0 + (pos + 0.5) * per_row_step).reshape(len(q), 4, SAMPLES_ALONG)
    strength = grad[np.arange(rows), peak].reshape(len(q), 4, SAMPLES_ALONG)
    edge = base + dist[..., None] * n[:, :, None, :]  # M×4×T×2
    good = strength > 0.25 * np.maximum(median_last(strength)[..., None], 1.0)
    centre, direction = _fit_lines(edge, good)
    out = _intersect(centre[:, [3, 0, 1, 2]], direction[:, [3, 0, 1, 2]], centre, direction)
    ok = (
        (good.sum(axis=2).min(axis=1) >= 4)
        & np.all(np.isfinite(out), axis=(1, 2))
        & (np.abs(out - q).max(axis=(1, 2)) <= np.maximum(2.0, cell))
    )
    return out, ok


def median_last(values: npt.NDArray[np.floating]) -> npt.NDArray[np.floating]:
    """``np.median(values, axis=-1)`` by one sort (cheaper for the short rows read here)."""
    k = values.shape[-1]
    ordered = np.sort(values, axis=-1)
    if k % 2:
        return ordered[..., k // 2]
    return (ordered[..., k // 2 - 1] + ordered[..., k // 2]) / 2


def search_pad(quads: FloatArray, cells: int) -> FloatArray:
    """How far (px, per quad of M×4×2) around a marker's given corners its fit and its code
    check read when the fit succeeds: the edge profiles reach 0.7 cell out, the fitted corners
    move at most a cell (2 px at least) and the code's white margin is 0.35 cell out of them."""
    q = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    cell = np.linalg.norm(np.roll(q, -1, axis=1) - q, axis=2).mean(axis=1) / cells
    return np.asarray(np.maximum(2.0, cell) + 1.5 * cell + 3.0, dtype=np.float64)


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
    return Patches.covering(grey, xs, ys).sample(xs, ys)


#: The most rows of grey pixels gathered into one array for a single ``cv2.remap`` call
#: (OpenCV's remap keeps its integer coordinates in 16 bits).
ATLAS_ROWS = 16384


class Patches:
    """Grey levels (float32) of M image regions, one per group of points, gathered into a few
    stacked arrays so that the points of every group are sampled by one ``cv2.remap`` call.

    A BGR image is made grey in each region only (the same values as converting it whole).
    Sampling is bilinear; a point outside its region reads the region's nearest edge pixel,
    which is the image's own edge pixel (``BORDER_REPLICATE``) for a region at the border.
    """

    def __init__(
        self,
        images: Images,
        lo: npt.NDArray[np.int64],
        hi: npt.NDArray[np.int64],
        some: npt.NDArray[np.bool_],
    ) -> None:
        """Regions [lo, hi) (M×2, x then y, already within each image); ``some``: the groups
        that have a region (the others read 0)."""
        m = len(lo)
        images = [images] * m if isinstance(images, np.ndarray) else list(images)
        if len(images) != m:
            raise ValueError(f"{len(images)} images for {m} groups of points")
        self.x0, self.y0 = lo[:, 0].astype(np.float32), lo[:, 1].astype(np.float32)
        self.w = np.where(some, hi[:, 0] - lo[:, 0], 1).astype(np.float32)
        self.h = np.where(some, hi[:, 1] - lo[:, 1], 1).astype(np.float32)
        self.some = some
        self.atlas = np.zeros(m, dtype=np.int64)  # which stacked array each region is in
        self.row = np.zeros(m, dtype=np.float32)  # its first row there
        heights = [int(v) for v in self.h]
        sheets: list[list[int]] = [[]]
        rows = 0
        for k in range(m):
            if rows + heights[k] > ATLAS_ROWS and sheets[-1]:
                sheets.append([])
                rows = 0
            sheets[-1].append(k)
            self.atlas[k], self.row[k] = len(sheets) - 1, rows
            rows += heights[k]
        self.sheets: list[npt.NDArray[np.float32]] = []
        colour = all(images[k].ndim == 3 for k in range(m))  # BGR pasted, made grey at once
        for members in sheets:
            width = max((int(self.w[k]) for k in members), default=1)
            shape = (max(1, sum(heights[k] for k in members)), width)
            sheet = np.zeros((*shape, 3) if colour else shape, np.uint8)
            for k in members:
                if not some[k]:
                    continue
                x0, y0 = int(lo[k, 0]), int(lo[k, 1])
                region = images[k][y0 : int(hi[k, 1]), x0 : int(hi[k, 0])]
                if region.ndim == 3 and not colour:
                    region = np.asarray(cv2.cvtColor(region, cv2.COLOR_BGR2GRAY), np.uint8)
                r = int(self.row[k])
                sheet[r : r + region.shape[0], : region.shape[1]] = region
            grey = cv2.cvtColor(sheet, cv2.COLOR_BGR2GRAY) if colour else sheet
            self.sheets.append(np.asarray(grey, dtype=np.float32))

    @classmethod
    def covering(
        cls, images: Images, xs: npt.NDArray[np.float32], ys: npt.NDArray[np.float32]
    ) -> Patches:
        """The regions around each group of points (M×K): their bounding box, 1 px more on the
        low side and 2 on the high side, within the image."""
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
        return cls._within(images, lo, hi, some)

    @classmethod
    def around(cls, images: Images, quads: FloatArray, pad: FloatArray) -> Patches:
        """The regions around M quads (M×4×2): their bounding box grown by ``pad`` px (M)."""
        q = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
        some = np.asarray(np.isfinite(q).all(axis=(1, 2)), dtype=bool)
        safe = np.where(some[:, None, None], q, 0.0)
        grow = np.where(some, pad, 0.0)[:, None]
        lo = np.floor(safe.min(axis=1) - grow) - 1
        hi = np.ceil(safe.max(axis=1) + grow) + 2
        return cls._within(images, lo, hi, some)

    @classmethod
    def _within(
        cls, images: Images, lo: FloatArray, hi: FloatArray, some: npt.NDArray[np.bool_]
    ) -> Patches:
        """The regions [lo, hi) clipped to each group's image."""
        if isinstance(images, np.ndarray):
            shapes = np.array([images.shape[:2]], dtype=np.int64)
        else:
            if len(images) != len(lo):
                raise ValueError(f"{len(images)} images for {len(lo)} groups of points")
            shapes = np.array([im.shape[:2] for im in images], dtype=np.int64).reshape(-1, 2)
        h, w = shapes[:, 0], shapes[:, 1]
        x0 = np.clip(lo[:, 0], 0, w - 1).astype(np.int64)
        y0 = np.clip(lo[:, 1], 0, h - 1).astype(np.int64)
        x1 = np.minimum(np.maximum(hi[:, 0], x0 + 1), w).astype(np.int64)
        y1 = np.minimum(np.maximum(hi[:, 1], y0 + 1), h).astype(np.int64)
        return cls(images, np.stack([x0, y0], axis=1), np.stack([x1, y1], axis=1), some)

    def sample(self, xs: npt.NDArray[np.float32], ys: npt.NDArray[np.float32]) -> FloatArray32:
        """Bilinear grey levels at M groups of points (M×K each, x and y apart), group k read
        in region k; a group without a region reads 0."""
        if len(xs) != len(self.x0):
            raise ValueError(f"{len(xs)} groups of points for {len(self.x0)} regions")
        # within the region (its edge pixel replicated), then moved to the region's rows in
        # its sheet (float32: a coordinate is rounded by at most 1/2048 px there)
        u = np.subtract(xs, self.x0[:, None], dtype=np.float32)
        v = np.subtract(ys, self.y0[:, None], dtype=np.float32)
        for c, size in ((u, self.w), (v, self.h)):
            np.maximum(c, 0.0, out=c)
            np.minimum(c, (size - 1)[:, None], out=c)
        v += self.row[:, None]
        out = np.zeros(xs.shape, dtype=np.float32)
        for a, sheet in enumerate(self.sheets):
            if len(self.sheets) == 1:
                out = _remap(sheet, u, v)
            else:
                rows = self.atlas == a
                out[rows] = _remap(sheet, u[rows], v[rows])
        if not self.some.all():
            out[~self.some] = 0.0
        return np.asarray(out, dtype=np.float32)


def _remap(sheet: FloatArray32, u: FloatArray32, v: FloatArray32) -> FloatArray32:
    """``cv2.remap`` (bilinear) at the points (u, v) (M×K), in blocks under OpenCV's 16-bit
    size limit."""
    limit = 32000
    u = np.ascontiguousarray(u, dtype=np.float32)
    v = np.ascontiguousarray(v, dtype=np.float32)
    m, k = u.shape
    if m < limit and k < limit:
        return np.asarray(
            cv2.remap(sheet, u, v, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE),
            dtype=np.float32,
        )
    n, cols = m * k, 8192
    pad = np.zeros(-n % cols, np.float32)
    fu = np.concatenate([u.ravel(), pad]).reshape(-1, cols)
    fv = np.concatenate([v.ravel(), pad]).reshape(-1, cols)
    parts = [
        cv2.remap(
            sheet,
            fu[r : r + limit],
            fv[r : r + limit],
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        for r in range(0, len(fu), limit)
    ]
    return np.asarray(np.concatenate(parts).ravel()[:n].reshape(m, k), dtype=np.float32)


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
