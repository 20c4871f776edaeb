"""The simulated camera: table, links carrying their markers, a human hand, noise, blur, light."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np
import numpy.typing as npt

from planhrc.errors import InvalidValueError
from planhrc.model.pose import ObjectPose
from planhrc.perception.convention import (
    DEFAULT_CONVENTION,
    FloatArray,
    Homography,
    MarkerConvention,
    marker_corners,
)

Image = npt.NDArray[np.uint8]

FLOOR = (70, 72, 75)
TABLE = (188, 196, 200)
WOOD = (120, 170, 215)
WOOD_EDGE = (70, 110, 150)
DOWEL = (60, 80, 100)
LABEL = (245, 245, 245)
SKIN = (125, 160, 215)
_SHIFT = 4  # fixed-point bits for sub-pixel polygon vertices
_SUPER = 4  # supersampling of warped markers


@dataclass(frozen=True)
class Hand:
    """A human hand on the table: palm centre (m), direction the fingers point (deg), scale."""

    position: tuple[float, float]
    angle: float = 90.0
    scale: float = 1.0

    def shapes(self) -> list[FloatArray]:
        """Palm and fingers as table-frame polygons."""
        t = math.radians(self.angle)
        u = np.array([math.cos(t), math.sin(t)])
        v = np.array([-u[1], u[0]])
        c = np.asarray(self.position, dtype=np.float64)
        s = self.scale
        out = [_ellipse(c, u, v, 0.05 * s, 0.045 * s)]
        for off, length in ((-0.03, 0.07), (-0.01, 0.08), (0.01, 0.078), (0.03, 0.065)):
            base = c + u * 0.045 * s + v * off * s
            out.append(_ellipse(base + u * length * s / 2, u, v, length * s / 2, 0.009 * s))
        thumb = _rot(u, -55.0)
        base = c + v * -0.04 * s
        out.append(
            _ellipse(
                base + thumb * 0.03 * s,
                thumb,
                np.array([-thumb[1], thumb[0]]),
                0.035 * s,
                0.011 * s,
            )
        )
        return out


@dataclass(frozen=True)
class Scene:
    """What the camera sees: the object's true pose and, optionally, a hand over it."""

    pose: ObjectPose
    hand: Hand | None = None


@dataclass(frozen=True)
class Imaging:
    """Image degradations: Gaussian noise σ (grey levels), blur σ (px), uneven light amplitude."""

    noise: float = 0.0
    blur: float = 0.0
    light: float = 0.0

    def __post_init__(self) -> None:
        if self.noise < 0 or self.blur < 0 or not 0 <= self.light < 1:
            raise InvalidValueError(
                f"imaging needs noise >= 0, blur >= 0 and 0 <= light < 1, got {self}"
            )


#: A perfect image: no noise, no blur, even light.
NO_DEGRADATION = Imaging()


@dataclass(frozen=True)
class Camera:
    """An image size and the table-to-image homography of a camera above the table."""

    homography: Homography
    size: tuple[int, int] = (1280, 720)

    @classmethod
    def overhead(
        cls,
        centre: tuple[float, float] = (0.0, 0.0),
        width: float = 1.4,
        size: tuple[int, int] = (1280, 720),
    ) -> Camera:
        """Straight down at ``centre``, seeing ``width`` metres of table across the image."""
        return cls(Homography.overhead(centre, size[0] / width, size), size)

    @classmethod
    def framing(
        cls, pose: ObjectPose, margin: float = 0.08, size: tuple[int, int] = (1280, 720)
    ) -> Camera:
        """Straight down, zoomed so that the whole pose fits with ``margin`` metres around it."""
        pts = np.array(pose.joints())
        lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
        span = hi - lo
        scale = min(size[0] / span[0], size[1] / span[1])
        centre = (float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2))
        return cls(Homography.overhead(centre, scale, size), size)

    @classmethod
    def tilted(
        cls, view: FloatArray, size: tuple[int, int] = (1280, 720), keystone: float = 0.15
    ) -> Camera:
        """A perspective view: table rectangle ``view`` (4×2, BL BR TR TL) seen as a trapezoid."""
        w, h = size
        k = keystone * w
        dst = np.array([[0, h - 1], [w - 1, h - 1], [w - 1 - k, 0], [k, 0]], dtype=np.float32)
        m = cv2.getPerspectiveTransform(np.asarray(view, dtype=np.float32), dst)
        return cls(Homography.of(m), size)


@dataclass(frozen=True)
class RenderedFrame:
    """A rendered image, the homography used, and the fraction of each link's marker in sight."""

    image: Image
    homography: Homography
    visibility: tuple[float, ...] = field(default=())


@lru_cache(maxsize=256)
def marker_image(dictionary: str, marker_id: int) -> Image:
    """The printed marker (black border and bits), 16 px per cell."""
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    cells = d.markerSize + 2
    img = np.asarray(
        cv2.aruco.generateImageMarker(d, marker_id, cells * 16, borderBits=1), np.uint8
    )
    img.setflags(write=False)  # shared by the cache: nobody may draw on it
    return img


def render(
    scene: Scene,
    camera: Camera,
    convention: MarkerConvention = DEFAULT_CONVENTION,
    imaging: Imaging = NO_DEGRADATION,
    rng: np.random.Generator | None = None,
) -> RenderedFrame:
    """Draw the scene as the camera sees it (BGR), with ground truth of marker visibility."""
    w, h = camera.size
    hom = camera.homography
    img = np.empty((h, w, 3), np.uint8)
    img[:] = FLOOR
    owner = np.zeros((h, w), np.int16)
    table = convention.table
    _fill(img, hom.to_image(table.outline()), TABLE)
    for mid, corners in table.corner_points().items():
        _draw_marker(img, hom, corners, convention.dictionary, mid, 1.4)
    pose = scene.pose
    joints = pose.joints()
    for k, (link, angle) in enumerate(zip(pose.object.links, pose.angles, strict=True)):
        rect = link_rect(joints[k], angle, link.length, link.width)
        px = hom.to_image(rect)
        _fill(img, px, WOOD)
        cv2.polylines(img, [_fixed(px)], True, WOOD_EDGE, 1, cv2.LINE_AA, _SHIFT)
        _fill(owner, px, 0)
        centre = pose.link_centres()[k]
        side = convention.marker_side(link.width)
        corners = marker_corners(centre, angle, side)
        label = marker_corners(centre, angle, min(link.width, side * 1.25))
        _fill(img, hom.to_image(label), LABEL)
        _draw_marker(img, hom, corners, convention.dictionary, link.marker_id, 1.0)
        _fill(owner, hom.to_image(corners), k + 1)
    for j in joints[1:-1]:
        r = min(link.width for link in pose.object.links) * 0.12
        _fill(
            img,
            hom.to_image(_ellipse(np.asarray(j), np.array([1.0, 0]), np.array([0, 1.0]), r, r)),
            DOWEL,
        )
    if scene.hand is not None:
        for shape in scene.hand.shapes():
            px = hom.to_image(shape)
            _fill(img, px, SKIN)
            _fill(owner, px, 0)
    visibility = _visibility(owner, hom, pose, convention)
    out = degrade(img, imaging, rng or np.random.default_rng(0))
    return RenderedFrame(out, hom, visibility)


def _visibility(
    owner: npt.NDArray[np.int16], hom: Homography, pose: ObjectPose, conv: MarkerConvention
) -> tuple[float, ...]:
    """Fraction of each marker's area still owned by it after everything drawn over it."""
    out = []
    for k, (link, angle, centre) in enumerate(
        zip(pose.object.links, pose.angles, pose.link_centres(), strict=True)
    ):
        px = hom.to_image(marker_corners(centre, angle, conv.marker_side(link.width)))
        area = abs(float(cv2.contourArea(px.astype(np.float32))))
        seen = int(np.count_nonzero(owner == k + 1))
        out.append(min(1.0, seen / area) if area > 0 else 0.0)
    return tuple(out)


def degrade(img: Image, imaging: Imaging, rng: np.random.Generator) -> Image:
    """An image with blur, uneven light and sensor noise, in that order (a camera's flaws)."""
    if imaging.light == 0 and imaging.blur == 0 and imaging.noise == 0:
        return img
    if imaging.blur > 0:
        img = np.asarray(cv2.GaussianBlur(img, (0, 0), imaging.blur), dtype=np.uint8)
    f = img.astype(np.float32)
    h, w = img.shape[:2]
    if imaging.light > 0:
        # a smooth gain field (a ramp and a bright spot), computed coarse and scaled up
        gh, gw = max(2, h // 16), max(2, w // 16)
        t = rng.uniform(0, 2 * math.pi)
        ys, xs = np.mgrid[0:gh, 0:gw].astype(np.float32)
        ys, xs = ys / (gh - 1) - 0.5, xs / (gw - 1) - 0.5
        ramp = (xs * math.cos(t) + ys * math.sin(t)) * 2
        cx, cy = rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)
        spot = np.exp(-((xs - cx) ** 2 + (ys - cy) ** 2) * 3)
        gain = 1 + imaging.light * (0.5 * ramp + spot - 0.5)
        f *= cv2.resize(gain.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR)[:, :, None]
    if imaging.noise > 0:
        grain = rng.standard_normal((h, w), dtype=np.float32) * np.float32(imaging.noise)
        f += grain[:, :, None]
    return np.clip(f, 0, 255).astype(np.uint8)


def _draw_marker(
    img: Image, hom: Homography, corners: FloatArray, dictionary: str, mid: int, label: float
) -> None:
    """Warp the printed marker into the image, antialiased by supersampling its bounding box."""
    if label > 1.0:
        centre = corners.mean(axis=0)
        _fill(img, hom.to_image(centre + (corners - centre) * label), LABEL)
    src = marker_image(dictionary, mid)
    px = hom.to_image(corners)
    h, w = img.shape[:2]
    x0, y0 = np.floor(px.min(axis=0)).astype(int) - 1
    x1, y1 = np.ceil(px.max(axis=0)).astype(int) + 2
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if x1 <= x0 or y1 <= y0:
        return
    m = src.shape[0]
    s = np.array([[-0.5, -0.5], [m - 0.5, -0.5], [m - 0.5, m - 0.5], [-0.5, m - 0.5]], np.float32)
    to_ss = (px - [x0 - 0.5, y0 - 0.5]) * _SUPER - 0.5
    warp = cv2.getPerspectiveTransform(s, to_ss.astype(np.float32))
    size = ((x1 - x0) * _SUPER, (y1 - y0) * _SUPER)
    tile = cv2.warpPerspective(src, warp, size, flags=cv2.INTER_LINEAR, borderValue=255)
    mask = cv2.warpPerspective(np.full_like(src, 255), warp, size, flags=cv2.INTER_LINEAR)
    tile = cv2.resize(tile, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    alpha = cv2.resize(mask, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    a = (alpha.astype(np.float32) / 255.0)[:, :, None]
    roi = img[y0:y1, x0:x1].astype(np.float32)
    img[y0:y1, x0:x1] = (roi * (1 - a) + tile[:, :, None].astype(np.float32) * a).astype(np.uint8)


def link_rect(start: Sequence[float], angle: float, length: float, width: float) -> FloatArray:
    """A link's four corners on the table, from its joint end, angle (degrees) and size."""
    t = math.radians(angle)
    u = np.array([math.cos(t), math.sin(t)])
    v = np.array([-u[1], u[0]]) * width / 2
    s = np.asarray(start, dtype=np.float64)
    e = s + u * length
    return np.array([s + v, e + v, e - v, s - v])


def _ellipse(c: FloatArray, u: FloatArray, v: FloatArray, a: float, b: float) -> FloatArray:
    t = np.linspace(0, 2 * math.pi, 28, endpoint=False)
    return c + np.outer(np.cos(t) * a, u) + np.outer(np.sin(t) * b, v)


def _rot(u: FloatArray, deg: float) -> FloatArray:
    t = math.radians(deg)
    return np.array(
        [u[0] * math.cos(t) - u[1] * math.sin(t), u[0] * math.sin(t) + u[1] * math.cos(t)]
    )


def _fixed(px: FloatArray) -> npt.NDArray[np.int32]:
    return np.round(px * (1 << _SHIFT)).astype(np.int32)


def _fill(
    img: Image | npt.NDArray[np.int16], px: FloatArray, colour: tuple[int, ...] | int
) -> None:
    aa = cv2.LINE_AA if img.dtype == np.uint8 else cv2.LINE_8
    cv2.fillConvexPoly(img, _fixed(px), colour, aa, _SHIFT)
