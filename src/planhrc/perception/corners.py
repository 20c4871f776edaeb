"""Sub-pixel marker corners from straight lines fitted to each marker's four outer edges."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from planhrc.perception import kernels
from planhrc.perception.convention import FloatArray

#: One image, or one image per marker (the frames of a burst fitted in one pass).
Images = npt.NDArray[np.uint8] | Sequence[npt.NDArray[np.uint8]]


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
    for each marker whether the fit succeeded (``grey``: one image, grey or BGR, or one image per
    marker; the markers of one image are fitted in one compiled pass, ``kernels.fit_edges``).

    Along each edge, the dark-to-light step on the outward normal (within the black border
    cell) is located as the centroid of the rising intensity gradient around its peak,
    which is unbiased for the ramps that antialiasing and bilinear sampling produce; a
    total-least-squares line through those points, intersected with its neighbours, gives
    each corner. A marker fails when an edge has fewer than 4 usable points or a corner would
    move by more than a cell (at least 2 px).
    """
    q = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    out, ok = q.copy(), np.zeros(len(q), dtype=bool)
    for image, rows in by_image(grey, len(q)):
        out[rows], ok[rows] = kernels.fit(image, q[rows], cells)
    return out, ok


def by_image(images: Images, m: int) -> list[tuple[npt.NDArray[np.uint8], npt.NDArray[np.intp]]]:
    """The M groups of one image, or of one image per group, gathered by image (each distinct
    image once, with the indices of its groups)."""
    if isinstance(images, np.ndarray):
        return [(images, np.arange(m))] if m else []
    if len(images) != m:
        raise ValueError(f"{len(images)} images for {m} groups of points")
    order: dict[int, tuple[npt.NDArray[np.uint8], list[int]]] = {}
    for k, image in enumerate(images):
        order.setdefault(id(image), (image, []))[1].append(k)
    return [(image, np.asarray(rows, dtype=np.intp)) for image, rows in order.values()]
