"""Perception on images the project's renderer did not make: markers placed by OpenCV and PIL."""

from __future__ import annotations

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2", reason="perception needs the camera extra (opencv)")
PIL = pytest.importorskip("PIL.Image", reason="PIL draws the second kind of foreign image")

from planhrc.model.articulated import ArticulatedObject  # noqa: E402
from planhrc.model.orientations import OrientationSet  # noqa: E402
from planhrc.perception.analysis import SceneReader  # noqa: E402
from planhrc.perception.convention import Homography  # noqa: E402

OBJ = ArticulatedObject.chain(4, OrientationSet.uniform(8))
DICT = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)


def printed(marker_id: int, side: int, margin: int) -> np.ndarray:
    """A marker as printed on paper: black and white with a white margin."""
    m = cv2.aruco.generateImageMarker(DICT, marker_id, side)
    return cv2.copyMakeBorder(m, margin, margin, margin, margin, cv2.BORDER_CONSTANT, value=255)


def paste_cv2(
    canvas: np.ndarray, tag: np.ndarray, centre: tuple[float, float], angle: float, scale: float
) -> None:
    """Rotate (anticlockwise on screen) and scale a tag with warpAffine, pasted over a canvas."""
    h, w = tag.shape
    m = cv2.getRotationMatrix2D(((w - 1) / 2, (h - 1) / 2), angle, scale)
    m[:, 2] += np.array(centre) - np.array([(w - 1) / 2, (h - 1) / 2])
    size = (canvas.shape[1], canvas.shape[0])
    warped = cv2.warpAffine(tag, m, size, flags=cv2.INTER_CUBIC, borderValue=0)
    mask = cv2.warpAffine(np.full_like(tag, 255), m, size, flags=cv2.INTER_LINEAR)
    a = mask.astype(np.float32)[:, :, None] / 255.0
    canvas[:] = (canvas * (1 - a) + warped[:, :, None] * a).astype(np.uint8)


def error(a: float | None, b: float) -> float:
    assert a is not None
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("scale", [0.45, 0.8, 1.6])
def test_markers_pasted_by_warp_affine_at_other_scales_and_rotations(scale: float) -> None:
    canvas = np.full((720, 1100, 3), (90, 140, 120), np.uint8)
    angles = [3.0, 47.5, 178.0, 268.4]
    for k, angle in enumerate(angles):
        paste_cv2(canvas, printed(k, 84, 14), (180.0 + 240 * k, 330.0 + 60 * (k % 2)), angle, scale)
    reader = SceneReader(OBJ, homography=Homography.image_frame(canvas.shape[0]))
    p = reader.read(canvas).perception
    assert p.certain, p.describe()
    assert [float(a) for a in p.configuration.angles] == [0.0, 45.0, 180.0, 270.0]
    for m, t in zip(p.measured, angles, strict=True):
        assert error(m, t) < 1.0


def test_markers_drawn_with_pil_and_photographed_with_noise() -> None:
    from PIL import Image, ImageFilter

    rng = np.random.default_rng(4)
    canvas = Image.new("L", (1280, 720), 170)
    angles = [91.0, 134.0, 316.0, 2.0]
    for k, angle in enumerate(angles):
        tag = Image.fromarray(printed(k, 60, 12))
        rotated = tag.rotate(angle, resample=Image.Resampling.BICUBIC, expand=True, fillcolor=0)
        mask = Image.new("L", tag.size, 255).rotate(angle, expand=True, fillcolor=0)
        canvas.paste(rotated, (150 + 260 * k, 250), mask)
    blurred = canvas.filter(ImageFilter.GaussianBlur(0.8))
    img = np.asarray(blurred, dtype=np.float32) + rng.normal(0, 4.0, (720, 1280))
    img = np.clip(img, 0, 255).astype(np.uint8)
    p = SceneReader(OBJ, homography=Homography.image_frame(720)).read(img).perception
    assert p.certain, p.describe()
    assert [float(a) for a in p.configuration.angles] == [90.0, 135.0, 315.0, 0.0]
    assert max(error(m, t) for m, t in zip(p.measured, angles, strict=True)) < 1.0


def test_a_marker_seen_twice_and_a_missing_one_are_uncertain() -> None:
    canvas = np.full((600, 1000, 3), 200, np.uint8)
    for k, (mid, angle) in enumerate([(0, 0.0), (1, 45.0), (1, 90.0)]):
        paste_cv2(canvas, printed(mid, 80, 16), (150.0 + 300 * k, 300.0), angle, 1.0)
    p = SceneReader(OBJ, homography=Homography.image_frame(600)).read(canvas).perception
    assert p.configuration is None
    reasons = {i.link: i.reason for i in p.issues}
    assert reasons[2] == "marker 1 seen 2 times"
    assert "not visible" in reasons[3] and "not visible" in reasons[4] and 1 not in reasons


def test_without_a_homography_or_corner_markers_nothing_is_guessed() -> None:
    canvas = np.full((600, 1000, 3), 200, np.uint8)
    for k in range(4):
        paste_cv2(canvas, printed(k, 80, 16), (150.0 + 220 * k, 300.0), 0.0, 1.0)
    p = SceneReader(OBJ).read(canvas).perception
    assert p.configuration is None and len(p.issues) == 4
    assert all("homography" in i.reason for i in p.issues)
