"""A video of a physics run: one camera's renders at a fixed rate of simulated time, each frame
stamped with its simulated time, written as MP4 (imageio-ffmpeg's bundled ffmpeg) or as an
animated WebP or GIF (Pillow).

Frames are taken as the world steps (an observer of ``PhysicsWorld``), so the video's clock is
the simulation's: a frame every ``1 / fps`` simulated seconds, played back at ``fps``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw

from planhrc.errors import InvalidValueError, UnsupportedError
from planhrc.sim.physics.camera import Renderer
from planhrc.sim.physics.cell import CameraMount
from planhrc.sim.physics.world import PhysicsWorld

#: The containers ``--video`` writes, by suffix.
FORMATS = (".mp4", ".webp", ".gif")
#: Frames per simulated second.
FPS = 5.0


def check_video_path(path: Path) -> None:
    """Raise one line unless ``path`` names a format we write, in a directory that exists."""
    if path.suffix.lower() not in FORMATS:
        raise InvalidValueError(
            f"--video {path}: unknown format {path.suffix or '(none)'}; use one of "
            + ", ".join(FORMATS)
        )
    if not path.parent.resolve().is_dir():
        raise InvalidValueError(f"--video {path}: no directory {path.parent}")


class VideoRecorder:
    """Renders ``mount`` every ``1 / fps`` simulated seconds; ``close`` writes the file."""

    def __init__(
        self,
        world: PhysicsWorld,
        renderer: Renderer,
        mount: CameraMount,
        path: Path,
        fps: float = FPS,
        label: str = "",
    ) -> None:
        check_video_path(path)
        self.world = world
        self.renderer = renderer
        self.mount = mount
        self.path = path
        self.fps = fps
        self.label = label
        self.frames: list[npt.NDArray[np.uint8]] = []
        self._next = world.now()
        self._writer: Any = None
        self.frames_written = 0

    def __call__(self, world: PhysicsWorld) -> None:
        """Take a frame when its time has come (an observer: called every control period)."""
        now = world.now()
        if now + 1e-9 < self._next:
            return
        self._next += 1.0 / self.fps
        frame = self._stamp(self.renderer.render(self.mount), now)
        if self.path.suffix.lower() == ".mp4":
            self._mp4(frame)
        else:
            self.frames.append(frame)

    def _stamp(self, rgb: npt.NDArray[np.uint8], now: float) -> npt.NDArray[np.uint8]:
        image = Image.fromarray(rgb)
        draw = ImageDraw.Draw(image)
        text = f"t = {now:6.1f} s (simulated)" + (f"   {self.label}" if self.label else "")
        draw.rectangle((0, 0, 12 + 7 * len(text), 22), fill=(0, 0, 0))
        draw.text((6, 5), text, fill=(255, 255, 255))
        return np.asarray(image)

    def _mp4(self, frame: npt.NDArray[np.uint8]) -> None:
        if self._writer is None:
            try:
                import imageio_ffmpeg
            except ImportError:
                raise UnsupportedError(
                    "--video FILE.mp4 needs imageio-ffmpeg (pip install 'planhrc[physics]'); "
                    "or write .webp or .gif"
                ) from None
            h, w = frame.shape[:2]
            self._writer = imageio_ffmpeg.write_frames(
                str(self.path),
                (w, h),
                fps=self.fps,
                codec="libx264",
                pix_fmt_out="yuv420p",
                macro_block_size=8,
                quality=7,
                ffmpeg_log_level="error",
            )
            self._writer.send(None)
        self._writer.send(np.ascontiguousarray(frame))
        self.frames_written += 1

    @property
    def count(self) -> int:
        """Frames taken so far."""
        return len(self.frames) + self.frames_written

    def close(self) -> Path | None:
        """Write the file (None when no frame was taken)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            return self.path
        if not self.frames:
            return None
        images = [Image.fromarray(f) for f in self.frames]
        duration = round(1000 / self.fps)
        if self.path.suffix.lower() == ".gif":
            small = [im.convert("P", palette=Image.Palette.ADAPTIVE) for im in images]
            small[0].save(
                self.path, save_all=True, append_images=small[1:], duration=duration, loop=0
            )
        else:
            images[0].save(
                self.path,
                save_all=True,
                append_images=images[1:],
                duration=duration,
                loop=0,
                quality=70,
            )
        return self.path
