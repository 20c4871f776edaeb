"""A fast perceiver: the simulated world's true pose through ``quantize`` (docs/spec.md §6.4)."""

from __future__ import annotations

import dataclasses
import math
import random
import statistics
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


#: The finest tolerance any reading can meet: the trace records measured angles to 1e-3°, and the
#: simulated world's angles carry float rounding.
MIN_TOLERANCE_DEG = 1e-3
#: A tolerance is refused when fewer readings than this share are certain (every link within it).
MIN_CERTAIN_SHARE = 0.01


def tolerance_problem(
    noise: PerceptionNoise, orientations: OrientationSet, links: int
) -> str | None:
    """Why the simulated perceiver could (almost) never be certain with this tolerance, or None:
    it is finer than any reading is recorded, or, with Gaussian noise σ, fewer than 1 reading in
    100 would have every link within it (a reading is certain when all n links are)."""
    tol = safe_tolerance(orientations, noise.tolerance_deg)
    kept = "" if tol == noise.tolerance_deg else f" (kept under half the gap of O: {tol:.3g})"
    if tol < MIN_TOLERANCE_DEG:
        return (
            f"tolerance_deg {noise.tolerance_deg:g}{kept} is finer than any reading "
            f"({MIN_TOLERANCE_DEG:g} deg): no reading would ever be certain"
        )
    if noise.sigma_deg == 0:
        return None
    one = math.erf(tol / (noise.sigma_deg * math.sqrt(2)))  # P(|N(0, σ)| < tol)
    if one**links >= MIN_CERTAIN_SHARE:
        return None
    per_link = MIN_CERTAIN_SHARE ** (1 / links)
    least = noise.sigma_deg * statistics.NormalDist().inv_cdf((1 + per_link) / 2)
    return (
        f"tolerance_deg {noise.tolerance_deg:g}{kept} with sigma_deg {noise.sigma_deg:g} over "
        f"{links} links: fewer than 1 reading in {round(1 / MIN_CERTAIN_SHARE)} would be certain; "
        f"give at least {math.ceil(least * 100) / 100:g} (or less noise)"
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
