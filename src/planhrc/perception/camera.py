"""``CameraPerceiver``: the Perceiver the cooperation loop reads the object through (§6)."""

from __future__ import annotations

import numpy as np

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.perception import Perception
from planhrc.perception.analysis import Reading, SceneReader
from planhrc.perception.convention import DEFAULT_CONVENTION, Homography, MarkerConvention
from planhrc.perception.filtering import TemporalFilter
from planhrc.perception.render import Camera, Imaging
from planhrc.perception.sources import FrameSource, SceneFn, SimulatedFrames

#: The simulated camera's default degradations: mild sensor noise, slight blur, uneven light.
CAMERA_LIKE = Imaging(noise=3.0, blur=0.6, light=0.2)


class CameraPerceiver:
    """Grabs ``burst`` frames per call, reads each, and reports what ``agreement`` frames agree on."""

    def __init__(
        self,
        obj: ArticulatedObject,
        frames: FrameSource,
        *,
        convention: MarkerConvention = DEFAULT_CONVENTION,
        homography: Homography | None = None,
        tolerance_deg: float = 10.0,
        agreement: int = 3,
        burst: int | None = None,
    ) -> None:
        self.reader = SceneReader(
            obj, convention, homography=homography, tolerance_deg=tolerance_deg
        )
        self.frames = frames
        self.filter = TemporalFilter(agreement)
        self.burst = agreement if burst is None else burst
        if self.burst < 1:
            raise InvalidValueError(f"burst must be at least 1 frame, got {self.burst}")
        self.last: Reading | None = None

    @classmethod
    def simulated(
        cls,
        obj: ArticulatedObject,
        scene: SceneFn,
        *,
        camera: Camera | None = None,
        imaging: Imaging = CAMERA_LIKE,
        seed: int = 0,
        convention: MarkerConvention = DEFAULT_CONVENTION,
        tolerance_deg: float = 10.0,
        agreement: int = 3,
        burst: int | None = None,
    ) -> CameraPerceiver:
        """A perceiver over the simulated camera; ``scene()`` returns the true pose (and hand) now."""
        frames = SimulatedFrames(scene, camera, convention, imaging, np.random.default_rng(seed))
        return cls(
            obj,
            frames,
            convention=convention,
            tolerance_deg=tolerance_deg,
            agreement=agreement,
            burst=burst,
        )

    def perceive(self, time: float) -> Perception:
        """A fresh reading at ``time``: certain only if the frames agree within tolerance."""
        result: Perception | None = None
        for _ in range(self.burst):
            frame = self.frames.grab()
            self.last = self.reader.read(frame.image, time, frame.homography)
            result = self.filter.push(self.last.perception)
        assert result is not None  # burst >= 1
        return result
