"""Holding a simulated world's clock to the wall clock, as a per-tick hook (a ``Human``).

Shared by the dashboard and the ROS nodes' physics cell: both run a world whose time passes by
stepping it, and want it no faster than ``speed`` simulated seconds per wall second; when the
world steps slower than that (physics under load), it simply runs as fast as it can.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from planhrc.sim.world import World


class WallClockPacer:
    """A per-tick hook on the simulated world that holds simulated time to wall time × speed."""

    def __init__(
        self,
        speed: float,
        wall: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], object] = time.sleep,
        max_lag_s: float = 0.5,
    ) -> None:
        self.speed = speed
        self.wall = wall
        self.sleep = sleep
        self.max_lag_s = max_lag_s
        self._anchor: tuple[float, float] | None = None

    def act(self, world: World) -> None:
        """Sleep until the wall clock catches up; after a long computation, start afresh."""
        if math.isinf(self.speed):
            return
        now, sim = self.wall(), world.now()
        if self._anchor is None:
            self._anchor = (now, sim)
            return
        ahead = self._anchor[0] + (sim - self._anchor[1]) / self.speed - now
        if ahead > 0:
            self.sleep(ahead)
        elif -ahead > self.max_lag_s:  # planning took long: do not rush to make up for it
            self._anchor = (now, sim)

    def pending(self, world: World) -> bool:
        """The pacer never keeps an episode open."""
        return False
