"""The storyboard's panels from the physics cell's own renders: a still of the overhead camera
each time the object comes to rest in a configuration it was not in before.

An observer of ``PhysicsWorld`` (called every control period): while no motion is in progress
and the hands are idle, it reads the true configuration from MuJoCo's bodies (within the world's
truth tolerance) and renders once per new one. The storyboard then shows, for each
configuration the monitor saw, the still of that configuration taken last before it saw it.
Every still is cropped to the same window, the object's reach about its first joint, so the
panels line up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planhrc.model.configuration import Configuration
from planhrc.sim.physics.camera import Renderer, homography
from planhrc.sim.physics.cell import CameraMount
from planhrc.sim.physics.world import PhysicsWorld

Image = npt.NDArray[np.uint8]
#: The window's margin beyond the object's reach (m).
MARGIN = 0.05
#: How often a resting object is looked at (simulated seconds).
LOOK_S = 0.1
#: At most this many stills are kept (a long soak-like run keeps its first ones).
MAX_STILLS = 200


@dataclass(frozen=True)
class Still:
    """One render: when, of which configuration (relative indices), the cropped image."""

    time: float
    indices: tuple[int, ...]
    image: Image


class RestStills:
    """Renders ``mount`` each time the object rests in a new configuration."""

    def __init__(self, world: PhysicsWorld, renderer: Renderer, mount: CameraMount) -> None:
        self.renderer = renderer
        self.mount = mount
        self.stills: list[Still] = []
        self._last: tuple[int, ...] | None = None
        self._next_look = -math.inf
        self._window = self._crop_window(world)
        self(world)  # the start

    def _crop_window(self, world: PhysicsWorld) -> tuple[int, int, int, int]:
        """Pixel box (x0, y0, x1, y1) of the disc the object can reach about j1, on the table."""
        e = world.engine
        pose = world.pose
        reach = sum(link.length for link in pose.object.links) + MARGIN
        top = e.cell.table_height + e.physics.thickness
        h = homography(e, self.mount, top)
        bx, by = pose.base
        corners = [(bx + dx * reach, by + dy * reach) for dx in (-1, 1) for dy in (-1, 1)]
        px = h.to_image(np.array(corners))
        w, hgt = self.mount.size
        x0, y0 = np.floor(px.min(axis=0)).astype(int)
        x1, y1 = np.ceil(px.max(axis=0)).astype(int)
        return max(0, x0), max(0, y0), min(w, x1), min(hgt, y1)

    def __call__(self, world: PhysicsWorld) -> None:
        """A still when the object has come to rest somewhere new."""
        if world.activity is not None or world.hands.busy or len(self.stills) >= MAX_STILLS:
            return
        if world.now() < self._next_look - 1e-9:  # the world steps at 50 Hz; look at 10 Hz
            return
        self._next_look = world.now() + LOOK_S
        config = world.true_configuration()
        if config is None:
            return
        key = config.relative_indices()
        if key == self._last:
            return
        self._last = key
        x0, y0, x1, y1 = self._window
        image = self.renderer.render(self.mount)[y0:y1, x0:x1]
        self.stills.append(Still(world.now(), key, np.ascontiguousarray(image)))

    def image_for(self, config: Configuration, time: float) -> Image | None:
        """The still of ``config`` taken last at or before ``time``, else the first after it
        (the monitor looks the moment a motion ends, the still comes at the next control
        period), else None."""
        key = config.relative_indices()
        same = [s for s in self.stills if s.indices == key]
        before = [s for s in same if s.time <= time + 1e-9]
        if before:
            return before[-1].image
        return same[0].image if same else None
