"""ArUco marker detection and the homography calibrated from the table's four corner markers."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from planhrc.model.perception import Perception
from planhrc.perception.convention import FloatArray, Homography, MarkerConvention
from planhrc.perception.corners import refine_corners


@dataclass(frozen=True)
class MarkerObservation:
    """One detected marker: its id and its TL, TR, BR, BL corners in pixels (4×2)."""

    marker_id: int
    corners: FloatArray


@dataclass(frozen=True)
class Reading:
    """One analysed frame: the perception, the markers seen and the homography used; ``tracked``
    when the markers were found around an earlier frame's (``SceneReader.read(near=...)``)."""

    perception: Perception
    markers: tuple[MarkerObservation, ...]
    homography: Homography | None
    tracked: bool = False


class MarkerDetector:
    """OpenCV's ArUco detector for one dictionary, with corners refined by edge fitting.

    ``denoise_above``: search a smoothed copy when the estimated noise σ exceeds it (faster
    on grainy images, but it loses markers under ~25 px; off by default).
    """

    def __init__(
        self,
        dictionary: str = "DICT_4X4_50",
        refine: bool = True,
        denoise_above: float | None = None,
    ) -> None:
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE  # refine_corners does it
        params.minMarkerPerimeterRate = 0.03  # markers down to ~10 px on a 1280 px image
        params.adaptiveThreshWinSizeMin = 5
        params.adaptiveThreshWinSizeMax = 15
        params.adaptiveThreshWinSizeStep = 10
        self.dictionary = dictionary
        self.refine = refine
        self.denoise_above = denoise_above
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
        self.cells = int(d.markerSize) + 2
        self._detector = cv2.aruco.ArucoDetector(d, params)

    def detect(self, image: npt.NDArray[np.uint8]) -> list[MarkerObservation]:
        """Every marker of the dictionary in a BGR or grey image."""
        grey = to_grey(image)
        search = grey
        if self.denoise_above is not None and noise_sigma(grey) > self.denoise_above:
            # a grainy image floods the detector with candidate contours: search a smoothed
            # copy, but fit the corners on the original
            search = np.asarray(cv2.GaussianBlur(grey, (0, 0), 1.0), dtype=np.uint8)
        corners, ids, _ = self._detector.detectMarkers(search)
        if ids is None:
            return []
        quads = np.asarray(corners, dtype=np.float64).reshape(-1, 4, 2)
        if self.refine:
            quads = refine_corners(grey, quads, self.cells)
        return [MarkerObservation(int(i), quads[k]) for k, i in enumerate(ids.ravel())]

    def locate(self, image: npt.NDArray[np.uint8], scale: float = 0.5) -> list[MarkerObservation]:
        """Every marker found in a copy of the image scaled down by ``scale``, with ArUco's own
        corners scaled back up (unrefined: a first guess for ``tracking.track``)."""
        grey = to_grey(image)
        h, w = grey.shape
        size = (max(1, round(w * scale)), max(1, round(h * scale)))
        small = cv2.resize(grey, size, interpolation=cv2.INTER_AREA)
        corners, ids, _ = self._detector.detectMarkers(small)
        if ids is None:
            return []
        quads = (np.asarray(corners, dtype=np.float64).reshape(-1, 4, 2) + 0.5) / scale - 0.5
        return [MarkerObservation(int(i), quads[k]) for k, i in enumerate(ids.ravel())]


def to_grey(image: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    """A BGR image in grey levels; a grey one as it is."""
    return np.asarray(
        cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image, dtype=np.uint8
    )


def noise_sigma(grey: npt.NDArray[np.uint8]) -> float:
    """Sensor noise σ in grey levels, by Immerkær's Laplacian-difference estimate (on every 2nd row)."""
    kernel = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], dtype=np.float32)
    sub = grey[::2].astype(np.float32)
    response = cv2.filter2D(sub, cv2.CV_32F, kernel)[1:-1, 1:-1]
    return float(np.sqrt(np.pi / 2) * np.mean(np.abs(response)) / 6.0)


def calibrate_homography(
    observations: list[MarkerObservation], convention: MarkerConvention
) -> Homography | None:
    """The table-to-image homography from the 16 corners of the four table markers, if all are seen."""
    known = convention.table.corner_points()
    seen = {o.marker_id: o for o in observations if o.marker_id in known}
    if len(seen) < 4:
        return None
    table = np.vstack([known[m] for m in sorted(seen)])
    image = np.vstack([seen[m].corners for m in sorted(seen)])
    m, _ = cv2.findHomography(table, image, 0)
    if m is None:
        return None
    return Homography.of(m)
