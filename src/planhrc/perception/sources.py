"""Where frames come from: the simulated camera, image files, a video device."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from planhrc.errors import ExternalToolError, InvalidValueError
from planhrc.files import read_input_bytes
from planhrc.model.pose import ObjectPose
from planhrc.perception.convention import DEFAULT_CONVENTION, Homography, MarkerConvention
from planhrc.perception.render import (
    NO_DEGRADATION,
    Camera,
    Image,
    Imaging,
    RenderedFrame,
    Scene,
    render,
)

IMAGE_LIMIT = 64 * 1024 * 1024  # bytes of one image file


@contextlib.contextmanager
def opencv_silent() -> Iterator[None]:
    """OpenCV's own log lines (``[ WARN:0@…] …``) held back while a call runs whose failure
    planhrc reports itself, in one line (a truncated PNG, a camera that cannot be opened)."""
    logging = cv2.utils.logging
    previous = logging.getLogLevel()
    logging.setLogLevel(logging.LOG_LEVEL_SILENT)
    try:
        yield
    finally:
        logging.setLogLevel(previous)


@dataclass(frozen=True)
class Frame:
    """One image and, when the source knows it (the simulator), its table-to-image homography."""

    image: Image
    homography: Homography | None = None


class FrameSource(Protocol):
    """Anything that yields the camera's next frame."""

    def grab(self) -> Frame:
        """The next frame."""
        ...


SceneFn = Callable[[], ObjectPose | Scene]


class SimulatedFrames:
    """Renders whatever the scene callable returns now (the simulator's ground truth pose)."""

    def __init__(
        self,
        scene: SceneFn,
        camera: Camera | None = None,
        convention: MarkerConvention = DEFAULT_CONVENTION,
        imaging: Imaging = NO_DEGRADATION,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.scene = scene
        self.camera = camera
        self.convention = convention
        self.imaging = imaging
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.last: RenderedFrame | None = None
        #: wall seconds spent rendering, in total: the simulator's work, which the loop's clock
        #: leaves out (a real camera delivers its frames)
        self.render_s = 0.0

    def grab(self) -> Frame:
        """Render the current scene; ``camera=None`` frames the object wherever it lies."""
        t0 = time.perf_counter()
        try:
            s = self.scene()
            scene = s if isinstance(s, Scene) else Scene(s)
            camera = self.camera or Camera.framing(scene.pose, margin=max(0.1, _longest(scene)))
            self.last = render(scene, camera, self.convention, self.imaging, self.rng)
            return Frame(self.last.image, self.last.homography)
        finally:
            self.render_s += time.perf_counter() - t0


def _longest(scene: Scene) -> float:
    return max(link.length for link in scene.pose.object.links) * 0.5


class ImageFiles:
    """Still images read from files, one per grab, cycling (a single file is a still camera)."""

    def __init__(self, paths: Sequence[Path], homography: Homography | None = None) -> None:
        if not paths:
            raise InvalidValueError("no image files given")
        self.paths = list(paths)
        self.homography = homography
        self._next = 0

    def grab(self) -> Frame:
        """Read the next file."""
        path = self.paths[self._next % len(self.paths)]
        self._next += 1
        data = np.frombuffer(read_input_bytes(path, "image", limit=IMAGE_LIMIT), dtype=np.uint8)
        try:
            with opencv_silent():  # the error below says it in one line
                image = cv2.imdecode(data, cv2.IMREAD_COLOR)
        except cv2.error:  # e.g. a header claiming more pixels than OpenCV allows
            image = None
        if image is None:
            raise InvalidValueError(f"{path}: not a readable image file")
        return Frame(np.asarray(image, dtype=np.uint8), self.homography)


class StillImage:
    """One frame already read, returned by every grab (a still camera)."""

    def __init__(self, frame: Frame) -> None:
        self.frame = frame

    def grab(self) -> Frame:
        """The frame."""
        return self.frame


class VideoDevice:
    """A camera through OpenCV's VideoCapture (``/dev/videoN`` or any index OpenCV accepts)."""

    def __init__(self, index: int, homography: Homography | None = None) -> None:
        self.index = index
        self.homography = homography
        with opencv_silent():  # the error below says it in one line
            self._capture = cv2.VideoCapture(index)
        if not self._capture.isOpened():
            raise ExternalToolError(f"cannot open video device {index}")

    def grab(self) -> Frame:
        """The device's next frame."""
        ok, image = self._capture.read()
        if not ok or image is None:
            raise ExternalToolError(f"video device {self.index} returned no frame")
        return Frame(np.asarray(image, dtype=np.uint8), self.homography)

    def close(self) -> None:
        """Release the device."""
        self._capture.release()
