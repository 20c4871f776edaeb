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
from planhrc.perception import kernels
from planhrc.perception.convention import FloatArray, Homography
from planhrc.perception.corners import Images, by_image, fit_corners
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
    if was is None or now is None or was == now or not markers:
        return list(markers)
    corners = now.to_image(was.to_table(np.concatenate([m.corners for m in markers])))
    return [
        MarkerObservation(m.marker_id, c)
        for m, c in zip(markers, corners.reshape(-1, 4, 2), strict=True)
    ]


@lru_cache(maxsize=1024)
def marker_code(dictionary: str, marker_id: int) -> npt.NDArray[np.bool_]:
    """The printed cells of a marker, border included (True = white), row by row from its TL."""
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    cells = int(d.markerSize) + 2
    img = cv2.aruco.generateImageMarker(d, marker_id, cells, borderBits=1)
    code = np.asarray(img) > 127
    code.setflags(write=False)
    return code


@lru_cache(maxsize=64)
def marker_codes(dictionary: str, marker_ids: tuple[int, ...]) -> npt.NDArray[np.bool_]:
    """``marker_code`` of several markers, stacked (N×C×C; the same lists come every frame)."""
    codes = np.stack([marker_code(dictionary, i) for i in marker_ids])
    codes.setflags(write=False)
    return codes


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
    fitted, ok = fit_corners(per_marker, quads, cells)
    codes = marker_codes(dictionary, tuple(m.marker_id for m in every))
    fits = np.flatnonzero(ok)  # a failed fit's corners can be anywhere: its code is not read
    ok[fits] = _code_matches([per_marker[k] for k in fits], fitted[fits], codes[fits])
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
def _cell_points(cells: int, spots: tuple[float, ...] = _SPOTS, ring: int = 4) -> FloatArray:
    """Where a marker is read, in its unit square: ``spots``×``spots`` in each cell (row by
    row), then a ring just outside the border, ``ring`` points per cell of each side (P×2,
    read-only: it is shared)."""
    u = ((np.arange(cells) + 0.5)[:, None] + np.array(spots)[None, :]).ravel() / cells
    gu, gv = np.meshgrid(u, u)  # rows of spots (v) by columns (u)
    t = np.linspace(0, 1, ring * cells + 1)[:-1]
    lo, hi = -_MARGIN / cells, 1 + _MARGIN / cells
    ring_u = np.concatenate([t, np.full_like(t, hi), 1 - t, np.full_like(t, lo)])
    ring_v = np.concatenate([np.full_like(t, lo), t, np.full_like(t, hi), 1 - t])
    uv = np.concatenate([np.stack([gu.ravel(), gv.ravel()], 1), np.stack([ring_u, ring_v], 1)])
    uv.setflags(write=False)
    return uv


def _code_matches(
    grey: Images,
    quads: FloatArray,
    codes: npt.NDArray[np.bool_],
    quick: bool = False,
) -> npt.NDArray[np.bool_]:
    """For each quad (M×4×2), whether its cells read as its code (M×C×C) with a clear contrast
    (``grey``: one image, or one per quad; ``quick``: each cell read at its centre only and the
    margin at one point per cell, a first look that confirms nothing). The cells are read at a
    3×3 pattern each and averaged, the white margin just outside the border by its median
    (robust to a bright spot or a dark neighbour), in one compiled pass per image
    (``kernels.read_codes``)."""
    quads = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    matches = np.zeros(len(quads), dtype=bool)
    spots = (0.0,) if quick else _SPOTS
    unit = _cell_points(codes.shape[1], spots, 1 if quick else 4)
    for image, rows in by_image(grey, len(quads)):
        matches[rows] = kernels.codes(
            image, quads[rows], codes[rows], unit, len(spots), MIN_CONTRAST
        )
    return matches


def held(
    image: npt.NDArray[np.uint8],
    predicted: Sequence[MarkerObservation],
    dictionary: str,
) -> npt.NDArray[np.bool_]:
    """For each predicted marker, whether its own code reads at the predicted corners as they
    are (no fit: a quick look telling the markers that stayed from those that moved)."""
    if not predicted:
        return np.zeros(0, dtype=bool)
    quads = np.stack([m.corners for m in predicted]).astype(np.float64)
    codes = marker_codes(dictionary, tuple(m.marker_id for m in predicted))
    return _code_matches(image, quads, codes, quick=True)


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
    marker next to the joint, then fitting all of them where that turn puts them
    (``turn_guess``, then ``track``)."""
    guess = turn_guess(image, obj, before, hom, lost, dictionary)
    return track(image, guess, dictionary) if guess else []


def turn_guess(
    image: npt.NDArray[np.uint8],
    obj: ArticulatedObject,
    before: Reading,
    hom: Homography,
    lost: set[int],
    dictionary: str,
) -> list[MarkerObservation]:
    """Where the lost links' markers are when they turned together about one joint by a whole
    number of steps of O (unfitted corners, a guess for ``track``): the one turn under which
    the code of the marker next to the joint reads.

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

    def moved(marker_ids: Sequence[int], degrees: Sequence[float]) -> FloatArray:
        """The markers' corners in this image under each turn (T×K×4×2), mapped in one go."""
        r = np.radians(np.asarray(degrees, dtype=np.float64))
        c, s = np.cos(r), np.sin(r)
        rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # T×2×2
        corners = np.concatenate([by_id[i].corners for i in marker_ids])  # (K·4)×2
        table = was.to_table(corners) - pivot
        turned_table = np.einsum("tij,pj->tpi", rot, table) + pivot  # T×(K·4)×2
        image_points = hom.to_image(turned_table.reshape(-1, 2))
        return image_points.reshape(len(r), len(marker_ids), 4, 2)

    # read the code where each turn puts the marker next to the joint (cheap: no edge fit)
    tries = moved([link.marker_id], turns)[:, 0]
    code = marker_code(dictionary, link.marker_id)
    ok = _code_matches(image, tries, np.broadcast_to(code, (len(turns), *code.shape)))
    fits = [d for d, hit in zip(turns, ok, strict=True) if hit]
    if len(fits) != 1:
        return []
    ids = [obj.links[k - 1].marker_id for k in sorted(lost)]
    if any(i not in by_id for i in ids):
        return []
    return [MarkerObservation(i, q) for i, q in zip(ids, moved(ids, fits)[0], strict=True)]
