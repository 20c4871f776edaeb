"""A fast perceiver: the simulated world's true pose through ``quantize`` (docs/spec.md §6.4)."""

from __future__ import annotations

import dataclasses
import random
from dataclasses import dataclass, field

from planhrc.errors import InvalidValueError
from planhrc.model.orientations import OrientationSet
from planhrc.model.perception import Perception, quantize, safe_tolerance
from planhrc.sim.world import World


@dataclass(frozen=True)
class PerceptionNoise:
    """Gaussian angle noise (degrees, σ), the chance a marker is hidden, and the tolerance."""

    sigma_deg: float = 0.0
    occlusion: float = 0.0
    tolerance_deg: float = 10.0

    def __post_init__(self) -> None:
        if self.sigma_deg < 0 or not 0 <= self.occlusion <= 1 or not self.tolerance_deg > 0:
            raise InvalidValueError(
                "perception noise needs sigma_deg >= 0, occlusion in [0, 1], tolerance_deg > 0"
            )


@dataclass
class SimulatedPerceiver:
    """Marker angles = true θa + seeded noise; a hidden marker or a far reading is uncertain."""

    world: World
    noise: PerceptionNoise = field(default_factory=PerceptionNoise)
    rng: random.Random = field(default_factory=lambda: random.Random(0))

    def perceive(self, time: float) -> Perception:
        """A reading of the world as it is at ``time`` (the world's present)."""
        pose = self.world.pose
        measured: list[float | None] = []
        for a in pose.angles:
            if self.noise.occlusion and self.rng.random() < self.noise.occlusion:
                measured.append(None)
            elif self.noise.sigma_deg:
                measured.append((a + self.rng.gauss(0.0, self.noise.sigma_deg)) % 360.0)
            else:
                measured.append(a)
        p = quantize(pose.object, time, measured, self.tolerance(pose.object.orientations))
        return dataclasses.replace(p, base=pose.base)

    def tolerance(self, orientations: OrientationSet) -> float:
        """The tolerance, kept under half the smallest gap of O so no reading snaps wrongly."""
        return safe_tolerance(orientations, self.noise.tolerance_deg)
