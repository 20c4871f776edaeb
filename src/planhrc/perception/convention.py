"""The marker convention and the table-to-image homography (docs/spec.md §6.1); numpy, no OpenCV.

Table frame: metres, right-handed, z towards the camera; angles counterclockwise seen from
above, θa_k being the direction from jk to j(k+1). The marker of lk (id k−1 by default, the
object's ``Link.marker_id``) is centred at the middle of lk, its x-axis (left to right of the
printed marker) along the link from jk towards j(k+1), its top towards the link's left side.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt

from planhrc.errors import InvalidValueError
from planhrc.model.orientations import wrap180

FloatArray = npt.NDArray[np.float64]

#: ArUco dictionaries OpenCV predefines that the convention accepts by name.
DICTIONARIES = (
    "DICT_4X4_50",
    "DICT_4X4_100",
    "DICT_4X4_250",
    "DICT_4X4_1000",
    "DICT_5X5_50",
    "DICT_5X5_100",
    "DICT_5X5_250",
    "DICT_5X5_1000",
    "DICT_6X6_50",
    "DICT_6X6_250",
    "DICT_7X7_50",
    "DICT_ARUCO_ORIGINAL",
    "DICT_APRILTAG_36h11",
)


@dataclass(frozen=True)
class Table:
    """The table top: a rectangle centred at ``centre`` with four calibration markers at its corners."""

    width: float = 1.6
    depth: float = 0.9
    centre: tuple[float, float] = (0.0, 0.0)
    corner_ids: tuple[int, int, int, int] = (46, 47, 48, 49)
    corner_side: float = 0.05

    def __post_init__(self) -> None:
        if not (self.width > 0 and self.depth > 0 and self.corner_side > 0):
            raise InvalidValueError("a table needs a positive width, depth and corner marker side")
        if len(set(self.corner_ids)) != 4:
            raise InvalidValueError(
                f"the four corner markers need distinct ids, got {self.corner_ids}"
            )

    def outline(self) -> FloatArray:
        """The table's four corners (4×2), anticlockwise from the bottom-left one."""
        cx, cy = self.centre
        w, d = self.width / 2, self.depth / 2
        return np.array([[cx - w, cy - d], [cx + w, cy - d], [cx + w, cy + d], [cx - w, cy + d]])

    def corner_centres(self) -> dict[int, tuple[float, float]]:
        """Centre of each corner marker, inset from the table's corners by one marker side."""
        inset = self.corner_side
        pts = self.outline()
        signs = ((1, 1), (-1, 1), (-1, -1), (1, -1))
        return {
            mid: (float(p[0] + sx * inset), float(p[1] + sy * inset))
            for mid, p, (sx, sy) in zip(self.corner_ids, pts, signs, strict=True)
        }

    def corner_points(self) -> dict[int, FloatArray]:
        """The printed corners (TL, TR, BR, BL) of each corner marker, axis-aligned on the table."""
        return {
            mid: marker_corners(c, 0.0, self.corner_side)
            for mid, c in self.corner_centres().items()
        }


@dataclass(frozen=True)
class MarkerConvention:
    """Which ArUco dictionary, how big a link's marker is, and the table it lies on."""

    dictionary: str = "DICT_4X4_50"
    marker_fraction: float = 0.85
    table: Table = Table()

    def __post_init__(self) -> None:
        if self.dictionary not in DICTIONARIES:
            raise InvalidValueError(
                f"unknown marker dictionary {self.dictionary!r}; known: {', '.join(DICTIONARIES)}"
            )
        if not 0.2 <= self.marker_fraction <= 1.0:
            raise InvalidValueError(
                f"marker_fraction {self.marker_fraction} must be in [0.2, 1] of the link width"
            )

    def marker_side(self, width: float) -> float:
        """Side of the marker printed on a link of the given width."""
        return self.marker_fraction * width


#: The default convention: DICT_4X4_50, markers 85 % of the link width, the default table.
DEFAULT_CONVENTION = MarkerConvention()


@dataclass(frozen=True)
class Homography:
    """A 3×3 projective map from the table frame to image pixels; ``metric`` if the table is in metres."""

    matrix: tuple[float, ...]
    metric: bool = True

    def __post_init__(self) -> None:
        if len(self.matrix) != 9 or not all(math.isfinite(v) for v in self.matrix):
            raise InvalidValueError("a homography needs 9 finite numbers (a 3×3 matrix, row-major)")
        if abs(float(np.linalg.det(self.array()))) < 1e-12:
            raise InvalidValueError("the homography is singular")

    @classmethod
    def of(cls, matrix: npt.ArrayLike, metric: bool = True) -> Homography:
        """From any 3×3 array-like (normalised so that h33 = 1 when possible)."""
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (3, 3):
            raise InvalidValueError(f"a homography is 3×3, got shape {m.shape}")
        if not np.isfinite(m).all() or np.abs(m).max() > 1e12:
            raise InvalidValueError("a homography's entries must be finite numbers below 1e12")
        if abs(m[2, 2]) > 1e-12:
            m = m / m[2, 2]
        return cls(tuple(float(v) for v in m.ravel()), metric)

    @classmethod
    def overhead(
        cls, centre: tuple[float, float], scale: float, size: tuple[int, int]
    ) -> Homography:
        """A camera looking straight down: ``scale`` px per metre, ``centre`` at the image centre."""
        if not scale > 0:
            raise InvalidValueError(f"scale must be positive px/m, got {scale}")
        w, h = size
        cx, cy = centre
        m = [[scale, 0.0, (w - 1) / 2 - scale * cx], [0.0, -scale, (h - 1) / 2 + scale * cy]]
        return cls.of(np.array([*m, [0.0, 0.0, 1.0]]))

    @classmethod
    def image_frame(cls, height: int) -> Homography:
        """No calibration: the table frame is the image itself, x right and y up, in pixels."""
        return cls.of(np.array([[1.0, 0, 0], [0, -1.0, height - 1], [0, 0, 1.0]]), metric=False)

    def array(self) -> FloatArray:
        """The matrix as a numpy array."""
        return np.array(self.matrix, dtype=np.float64).reshape(3, 3)

    def to_image(self, points: npt.ArrayLike) -> FloatArray:
        """Table points (N×2) to pixels (N×2)."""
        return _apply(self._forward, points)

    @cached_property
    def _forward(self) -> FloatArray:
        """The matrix as an array, made once."""
        forward = self.array()
        forward.setflags(write=False)
        return forward

    def to_table(self, points: npt.ArrayLike) -> FloatArray:
        """Pixels (N×2) to table points (N×2)."""
        return _apply(self._inverse, points)

    @cached_property
    def _inverse(self) -> FloatArray:
        """The inverse matrix, computed once (every marker of every frame goes through it)."""
        inverse = np.linalg.inv(self.array()).astype(np.float64)
        inverse.setflags(write=False)
        return inverse

    def as_list(self) -> list[list[float]]:
        """Row-major nested lists, for JSON."""
        return [list(self.matrix[i : i + 3]) for i in (0, 3, 6)]


def _apply(m: FloatArray, points: npt.ArrayLike) -> FloatArray:
    """The homography m applied to points (N×2), without building homogeneous coordinates."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    q = p @ m[:, :2].T + m[:, 2]
    return q[:, :2] / q[:, 2:3]


def marker_corners(centre: Sequence[float], angle_deg: float, side: float) -> FloatArray:
    """Table positions of a printed marker's TL, TR, BR, BL corners (its x-axis at ``angle_deg``)."""
    t = math.radians(angle_deg)
    u = np.array([math.cos(t), math.sin(t)]) * side / 2
    v = np.array([-math.sin(t), math.cos(t)]) * side / 2
    c = np.asarray(centre, dtype=np.float64)
    return np.array([c - u + v, c + u + v, c + u - v, c - u - v])


def marker_axis(corners: FloatArray) -> tuple[float, float]:
    """The x-axis angle (degrees, [0, 360)) of a marker from its TL, TR, BR, BL table corners.

    Averages the two x-edges and the two y-edges turned by +90°; also returns the largest
    deviation of any single edge from that mean, a check that the quad is a square.
    """
    tl, tr, br, bl = corners
    edges = [tr - tl, br - bl, _left(bl - tl), _left(br - tr)]
    units = [e / max(float(np.hypot(*e)), 1e-12) for e in edges]
    mean = np.sum(units, axis=0)
    angle = math.degrees(math.atan2(mean[1], mean[0])) % 360.0
    spread = max(abs(wrap180(math.degrees(math.atan2(u[1], u[0])) - angle)) for u in units)
    return angle, spread


def marker_axes(corners: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``marker_axis`` and ``marker_size`` of M quads at once (M×4×2): angles, spreads, sides."""
    tl, tr, br, bl = (corners[:, i] for i in range(4))
    edges = np.stack([tr - tl, br - bl, _left_all(bl - tl), _left_all(br - tr)], axis=1)  # M×4×2
    units = edges / np.maximum(np.hypot(edges[..., 0], edges[..., 1]), 1e-12)[..., None]
    mean = units.sum(axis=1)
    angle = np.degrees(np.arctan2(mean[:, 1], mean[:, 0])) % 360.0
    each = np.degrees(np.arctan2(units[..., 1], units[..., 0]))
    spread = np.abs((each - angle[:, None] + 180.0) % 360.0 - 180.0).max(axis=1)
    sides = corners[:, [1, 2, 3, 0]] - corners
    return angle, spread, np.hypot(sides[..., 0], sides[..., 1]).mean(axis=1)


def _left_all(v: FloatArray) -> FloatArray:
    """Each row of v (M×2) turned by +90°."""
    return np.stack([-v[:, 1], v[:, 0]], axis=1)


def marker_size(corners: FloatArray) -> float:
    """Mean side length of a quad (TL, TR, BR, BL)."""
    return float(np.mean([np.hypot(*(corners[(i + 1) % 4] - corners[i])) for i in range(4)]))


def _left(v: FloatArray) -> FloatArray:
    """v turned by +90° (the marker's downward edge becomes its x-axis)."""
    return np.array([-v[1], v[0]])
