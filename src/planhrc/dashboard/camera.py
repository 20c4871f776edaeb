"""The camera panel: the latest frame the perceiver read, its markers drawn over it, doubts flagged."""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from planhrc.model.perception import Perceiver, Perception


@dataclass(frozen=True)
class Snapshot:
    """One read frame: its number, image, the markers found (id, 4×2 corners) and the perception."""

    number: int
    image: npt.NDArray[np.uint8]
    markers: tuple[tuple[int, npt.NDArray[np.float64]], ...]
    perception: Perception


class CameraTap:
    """A perceiver that delegates to a camera perceiver and keeps the last frame it read.

    Without an inner perceiver it keeps the frames it is given (the ROS image topic).
    """

    # Duck-typed on ``planhrc.perception.camera.CameraPerceiver``: ``frames.last`` is the rendered
    # frame and ``last`` the reading of it. The PNG is encoded at most once per frame, on demand.

    def __init__(self, inner: Perceiver | None = None) -> None:
        self.inner = inner
        self.count = 0
        self._latest: Snapshot | None = None
        self._png: tuple[int, bytes] | None = None
        self._lock = threading.Lock()

    @staticmethod
    def fits(perceiver: Perceiver) -> bool:
        """True when the perceiver exposes the frames it reads (the camera pipeline)."""
        return hasattr(perceiver, "frames") and hasattr(perceiver, "last")

    def perceive(self, time: float) -> Perception:
        """The inner perceiver's reading; its frame is kept for the page."""
        if self.inner is None:
            raise TypeError("this camera tap keeps frames it is given; it has no perceiver")
        p = self.inner.perceive(time)
        frame: Any = getattr(getattr(self.inner, "frames", None), "last", None)
        image = getattr(frame, "image", None)
        if isinstance(image, np.ndarray):
            reading: Any = getattr(self.inner, "last", None)
            self.keep(image, getattr(reading, "markers", ()), p)
        return p

    def keep(self, image: npt.NDArray[np.uint8], markers: Any, perception: Perception) -> None:
        """Keep a frame, the markers found in it (``marker_id``, ``corners``) and its reading."""
        found = tuple((int(m.marker_id), np.asarray(m.corners, dtype=np.float64)) for m in markers)
        with self._lock:
            self.count += 1
            self._latest = Snapshot(self.count, image, found, perception)

    @property
    def latest(self) -> Snapshot | None:
        """The last frame kept."""
        with self._lock:
            return self._latest

    def png(self) -> tuple[int, bytes] | None:
        """The latest frame as PNG with its overlays, and its number; None before the first."""
        with self._lock:
            snap, cached = self._latest, self._png
        if snap is None:
            return None
        if cached is not None and cached[0] == snap.number:
            return cached
        encoded = (snap.number, draw_overlay(snap))
        with self._lock:
            self._png = encoded
        return encoded


def draw_overlay(snap: Snapshot) -> bytes:
    """Detected markers outlined with their ids; uncertain links listed in red (PNG bytes)."""
    import cv2  # the camera extra; only runs when a camera perceiver exists

    img = (
        snap.image.copy() if snap.image.ndim == 3 else cv2.cvtColor(snap.image, cv2.COLOR_GRAY2BGR)
    )
    doubtful = {i.link for i in snap.perception.issues}
    scale = max(1, img.shape[1] // 640)
    for marker_id, corners in snap.markers:
        pts = np.round(corners).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], True, (40, 200, 40), 2 * scale)
        x, y = (int(v) for v in corners[0])
        cv2.putText(
            img,
            str(marker_id),
            (x, y - 4),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.5 * scale,
            (40, 200, 40),
            scale,
        )
    for row, issue in enumerate(snap.perception.issues):
        cv2.putText(
            img,
            issue.describe()[:70],
            (8, 22 * scale * (row + 1)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.5 * scale,
            (30, 30, 220),
            scale,
        )
    if doubtful:
        cv2.rectangle(img, (1, 1), (img.shape[1] - 2, img.shape[0] - 2), (30, 30, 220), 3 * scale)
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise RuntimeError("OpenCV could not encode the camera frame as PNG")
    return bytes(buf.tobytes())
