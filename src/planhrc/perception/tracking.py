"""Markers followed from the frame before: edges fitted where they were, the code read back.

A frame whose markers were all found is a good guess for the next one: the markers that did not
move are where they were. ``track`` fits each marker's four edges near its predicted corners
with the same edge fitting that refines ArUco's corners (``corners.fit_corners``), then reads
the marker's cells at the fitted corners and keeps the marker only when the black border is
whole and the inner bits are exactly its id's code in the dictionary, in the same orientation.
The corners are measured on this frame's pixels, as in the whole-frame path; a marker that
moved, is covered or is blurred fails the fit or the code and is not returned, and the caller
then reads the whole frame (``SceneReader.read``): a missing marker is never guessed.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import cv2
import numpy as np
import numpy.typing as npt

from planhrc.model.articulated import ArticulatedObject
from planhrc.perception.convention import FloatArray, Homography
from planhrc.perception.corners import Images, Patches, fit_corners, sample_xy, search_pad
from planhrc.perception.detect import MarkerObservation, Reading

#: Where each cell is read, in cells from its centre (a 3×3 pattern, averaged).
_SPOTS = (-0.25, 0.0, 0.25)
#: Where the white margin around the border is read, in cells outside it.
_MARGIN = 0.35
#: Least grey-level difference between the white margin and the black border.
MIN_CONTRAST = 25.0


def predict(
    markers: Sequence[MarkerObservation], was: Homography | None, now: Homography | None
) -> list[MarkerObservation]:
    """Where the markers of an earlier frame are in this one if nothing on the table moved: the
    same pixels, or through the table frame when the camera's homography changed."""
    if was is None or now is None or was == now:
        return list(markers)
    return [MarkerObservation(m.marker_id, now.to_image(was.to_table(m.corners))) for m in markers]


@lru_cache(maxsize=1024)
def marker_code(dictionary: str, marker_id: int) -> npt.NDArray[np.bool_]:
    """The printed cells of a marker, border included (True = white), row by row from its TL."""
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    cells = int(d.markerSize) + 2
    img = cv2.aruco.generateImageMarker(d, marker_id, cells, borderBits=1)
    code = np.asarray(img) > 127
    code.setflags(write=False)
    return code


def track(
    image: npt.NDArray[np.uint8],
    predicted: Sequence[MarkerObservation],
    dictionary: str,
) -> list[MarkerObservation]:
    """The predicted markers found again in this frame (fitted corners), the others left out."""
    return track_frames([image], [predicted], dictionary)[0]


def track_frames(
    images: Sequence[npt.NDArray[np.uint8]],
    predicted: Sequence[Sequence[MarkerObservation]],
    dictionary: str,
) -> list[list[MarkerObservation]]:
    """``track`` on several frames in one pass (a burst): each frame's predicted markers found
    again in it, the others left out; every corner is fitted on its own frame's pixels."""
    if len(images) != len(predicted):
        raise ValueError(f"{len(images)} frames but {len(predicted)} lists of predicted markers")
    every = [m for guess in predicted for m in guess]
    if not every:
        return [[] for _ in images]
    cells = int(marker_code(dictionary, every[0].marker_id).shape[0])
    quads = np.stack([m.corners for m in every]).astype(np.float64)
    per_marker = [image for image, guess in zip(images, predicted, strict=True) for _ in guess]
    # each marker's region made grey once, read twice: to fit, then for the code
    patches = Patches.around(per_marker, quads, search_pad(quads, cells))
    fitted, ok = fit_corners(per_marker, quads, cells, patches)
    codes = np.stack([marker_code(dictionary, m.marker_id) for m in every])
    ok &= _code_matches(per_marker, fitted, codes, patches)
    out: list[list[MarkerObservation]] = []
    k = 0
    for guess in predicted:
        out.append(
            [
                MarkerObservation(m.marker_id, fitted[k + i])
                for i, m in enumerate(guess)
                if bool(ok[k + i])
            ]
        )
        k += len(guess)
    return out


@lru_cache(maxsize=8)
def _cell_points(cells: int) -> FloatArray:
    """Where a marker is read, in its unit square: 3×3 spots in each cell (row by row), then a
    ring just outside the border (homogeneous coordinates, P×3)."""
    u = ((np.arange(cells) + 0.5)[:, None] + np.array(_SPOTS)[None, :]).ravel() / cells
    gu, gv = np.meshgrid(u, u)  # rows of spots (v) by columns (u)
    t = np.linspace(0, 1, 4 * cells + 1)[:-1]
    lo, hi = -_MARGIN / cells, 1 + _MARGIN / cells
    ring_u = np.concatenate([t, np.full_like(t, hi), 1 - t, np.full_like(t, lo)])
    ring_v = np.concatenate([np.full_like(t, lo), t, np.full_like(t, hi), 1 - t])
    uv = np.concatenate([np.stack([gu.ravel(), gv.ravel()], 1), np.stack([ring_u, ring_v], 1)])
    return np.hstack([uv, np.ones((len(uv), 1))])


def _unit_to_quads(quads: FloatArray) -> FloatArray:
    """The homographies (M×3×3) taking the unit square's TL, TR, BR, BL to each quad's corners."""
    m = len(quads)
    a = np.zeros((m, 8, 8))
    unit = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))
    for i, (u, v) in enumerate(unit):
        x, y = quads[:, i, 0], quads[:, i, 1]
        a[:, 2 * i, 0:3] = (u, v, 1.0)
        a[:, 2 * i, 6], a[:, 2 * i, 7] = -u * x, -v * x
        a[:, 2 * i + 1, 3:6] = (u, v, 1.0)
        a[:, 2 * i + 1, 6], a[:, 2 * i + 1, 7] = -u * y, -v * y
    b = quads.reshape(m, 8)[..., None]
    try:
        h = np.linalg.solve(a, b)[..., 0]
    except np.linalg.LinAlgError:  # a degenerate quad: NaN for it, which then reads as no code
        h = np.stack([_solve_or_nan(a[k], b[k]) for k in range(m)])
    return np.concatenate([h, np.ones((m, 1))], axis=1).reshape(m, 3, 3)


def _solve_or_nan(a: FloatArray, b: FloatArray) -> FloatArray:
    try:
        return np.asarray(np.linalg.solve(a, b)[:, 0], dtype=np.float64)
    except np.linalg.LinAlgError:
        return np.full(8, np.nan)


def _code_matches(
    grey: Images,
    quads: FloatArray,
    codes: npt.NDArray[np.bool_],
    patches: Patches | None = None,
) -> npt.NDArray[np.bool_]:
    """For each quad (M×4×2), whether its cells read as its code (M×C×C) with a clear contrast
    (``grey``: one image, or one per quad; ``patches``: their regions already gathered)."""
    m, cells = len(quads), codes.shape[1]
    unit = _cell_points(cells)
    x, y = quads[..., 0], quads[..., 1]
    area = 0.5 * np.abs((x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1))
    usable = np.isfinite(quads).all(axis=(1, 2)) & (area > 16.0)  # at least 4×4 px
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    quads = np.where(usable[:, None, None], quads, square)  # placeholders, reported as failed
    p = unit[None] @ _unit_to_quads(quads).transpose(0, 2, 1)  # M×P×3
    xs, ys = ((p[..., k] / p[..., 2]).astype(np.float32) for k in (0, 1))
    sampled = sample_xy(grey, xs, ys) if patches is None else patches.sample(xs, ys)
    values = sampled.astype(np.float64)  # M×P
    n = (3 * cells) ** 2
    grid = values[:, :n].reshape(m, cells, 3, cells, 3).mean(axis=(2, 4))  # M×C×C
    white = np.median(values[:, n:], axis=1)  # robust to a bright spot or a dark neighbour
    border = np.ones((cells, cells), dtype=bool)
    border[1:-1, 1:-1] = False
    black = grid[:, border].mean(axis=1)
    bits = grid > ((white + black) / 2)[:, None, None]
    matches = (white - black >= MIN_CONTRAST) & (bits == codes).all(axis=(1, 2))
    return np.asarray(usable & matches)


def turned(
    image: npt.NDArray[np.uint8],
    obj: ArticulatedObject,
    before: Reading,
    hom: Homography,
    lost: set[int],
    dictionary: str,
) -> list[MarkerObservation]:
    """The lost links' markers, when they turned together about one joint (a rotation of the
    plan, or a human's) by a whole number of steps of O: found by trying each turn on the
    marker next to the joint, then fitting all of them where that turn puts them.

    ``lost``: link indices (1-based) not found again; they must be the links on one side of a
    joint (every link from some lk on, or every link up to some lk). Returns [] when they are
    not, when O is not i·360/|O|, or when not exactly one turn fits.
    """
    n, o = obj.n, obj.orientations
    was = before.homography
    if not lost or was is None or not o.is_group or not was.metric:
        return []
    first, last = min(lost), max(lost)
    if len(lost) != last - first + 1 or (first != 1 and last != n) or len(lost) == n:
        return []
    downstream = last == n  # the links from lk on turned about jk; else those up to lk
    anchor = first if downstream else last  # the lost link next to the joint
    by_id = {m.marker_id: m for m in before.markers}
    angle = before.perception.measured[anchor - 1]
    link = obj.links[anchor - 1]
    if angle is None or link.marker_id not in by_id:
        return []
    centre = was.to_table(by_id[link.marker_id].corners).mean(axis=0)
    t = np.radians(angle)
    along = np.array([np.cos(t), np.sin(t)]) * link.length / 2
    pivot = centre - along if downstream else centre + along
    step = 360.0 / o.size
    turns = [s * k * step for k in range(1, o.size // 2 + 1) for s in (1, -1)][: o.size - 1]

    def moved(marker_id: int, degrees: float) -> MarkerObservation:
        r = np.radians(degrees)
        rot = np.array([[np.cos(r), -np.sin(r)], [np.sin(r), np.cos(r)]])
        table = (was.to_table(by_id[marker_id].corners) - pivot) @ rot.T + pivot
        return MarkerObservation(marker_id, hom.to_image(table))

    # read the code where each turn puts the marker next to the joint (cheap: no edge fit)
    tries = np.stack([moved(link.marker_id, d).corners for d in turns])
    code = marker_code(dictionary, link.marker_id)
    ok = _code_matches(image, tries, np.broadcast_to(code, (len(turns), *code.shape)))
    fits = [d for d, hit in zip(turns, ok, strict=True) if hit]
    if len(fits) != 1:
        return []
    ids = [obj.links[k - 1].marker_id for k in sorted(lost)]
    if any(i not in by_id for i in ids):
        return []
    return track(image, [moved(i, fits[0]) for i in ids], dictionary)
