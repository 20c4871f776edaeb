"""``CameraPerceiver``: the Perceiver through which the loop reads the object (docs/spec.md §6)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.perception import Perception
from planhrc.perception.analysis import SceneReader
from planhrc.perception.convention import DEFAULT_CONVENTION, Homography, MarkerConvention
from planhrc.perception.detect import Reading
from planhrc.perception.filtering import TemporalFilter
from planhrc.perception.render import Camera, Imaging
from planhrc.perception.sources import FrameSource, SceneFn, SimulatedFrames

#: The simulated camera's default degradations: mild sensor noise, slight blur, uneven light.
CAMERA_LIKE = Imaging(noise=3.0, blur=0.6, light=0.2)


class CameraPerceiver:
    """Grabs ``burst`` frames per call, reads each, and reports what ``agreement`` frames agree on.

    Each frame follows the markers of the frame before it (``SceneReader.read(near=...)``); it
    is read whole when a marker cannot be found that way, when the frame before it missed one,
    and at least every ``full_every`` frames (so that a marker id shown twice is noticed);
    ``track=False`` reads every frame whole. The agreement rule is the same either way.
    """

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
        track: bool = True,
        full_every: int = 30,
        compiled: bool = True,
        on_frame: Callable[[Reading], None] | None = None,
    ) -> None:
        self.reader = SceneReader(
            obj, convention, homography=homography, tolerance_deg=tolerance_deg, compiled=compiled
        )
        self.frames = frames
        self.filter = TemporalFilter(agreement)
        self.burst = agreement if burst is None else burst
        if self.burst < 1:
            raise InvalidValueError(f"burst must be at least 1 frame, got {self.burst}")
        if full_every < 1:
            raise InvalidValueError(f"full_every must be at least 1 frame, got {full_every}")
        self.track = track
        self.full_every = full_every
        self.last: Reading | None = None
        self.on_frame = on_frame  # sees every frame's own reading (a simulation's audit)
        self._tracked = 0  # frames read around the markers since the last whole frame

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
        """A fresh reading at ``time``: certain only if the frames agree within tolerance.

        The burst's first frame is read around the last reading (``SceneReader.read``); the
        frames after it, around the first, are read together in one pass when every marker is
        found again in them (``SceneReader.follow``), else one by one as the first.
        """
        frames = [self.frames.grab() for _ in range(self.burst)]
        result: Perception | None = None
        k = 0
        while k < len(frames):
            room = self.full_every - 1 - self._tracked  # frames that may still be followed
            if k > 0 and self.track and self.last is not None and room > 0:
                rest = frames[k : k + room]
                for reading in self.reader.follow(
                    [f.image for f in rest], time, [f.homography for f in rest], self.last
                ):
                    result = self._push(reading)
                    k += 1
                if k == len(frames):
                    break
            frame = frames[k]
            near = self.last if self.track and self._tracked < self.full_every - 1 else None
            result = self._push(self.reader.read(frame.image, time, frame.homography, near))
            k += 1
        assert result is not None  # burst >= 1
        return result

    def _push(self, reading: Reading) -> Perception:
        """Keep a frame's reading as the last one and filter it."""
        self.last = reading
        if self.on_frame is not None:
            self.on_frame(reading)
        self._tracked = self._tracked + 1 if reading.tracked else 0
        return self.filter.push(reading.perception)
