"""The object's true continuous pose on the table: base position and absolute link angles."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration


@dataclass(frozen=True)
class ObjectPose:
    """Where the object lies: j1's position (metres, table frame) and θa of l1..ln in degrees."""

    object: ArticulatedObject
    base: tuple[float, float]
    angles: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.angles) != self.object.n:
            raise InvalidValueError(f"a pose of {self.object.n} links needs {self.object.n} angles")

    @classmethod
    def of(cls, config: Configuration, base: tuple[float, float] = (0.0, 0.0)) -> ObjectPose:
        """The exact pose of a discrete configuration."""
        return cls(config.object, base, config.absolute_degrees())

    def joints(self) -> list[tuple[float, float]]:
        """Positions of j1..jn and of ln's far end (n+1 points)."""
        pts = [self.base]
        x, y = self.base
        for link, a in zip(self.object.links, self.angles, strict=True):
            t = math.radians(a)
            x, y = x + link.length * math.cos(t), y + link.length * math.sin(t)
            pts.append((x, y))
        return pts

    def link_centres(self) -> list[tuple[float, float]]:
        """Middle of each link, where its marker sits."""
        pts = self.joints()
        return [((a[0] + b[0]) / 2, (a[1] + b[1]) / 2) for a, b in itertools.pairwise(pts)]

    def rotated(self, joint: int, degrees: float, upstream: bool = False) -> ObjectPose:
        """The pose after turning about jk: downstream links (default) or upstream ones."""
        self.object.check_joint(joint)
        pts = self.joints()
        px, py = pts[joint - 1]
        angles = list(self.angles)
        base = self.base
        if upstream:
            for m in range(joint - 1):
                angles[m] += degrees
            t = math.radians(degrees)
            dx, dy = base[0] - px, base[1] - py
            base = (
                px + dx * math.cos(t) - dy * math.sin(t),
                py + dx * math.sin(t) + dy * math.cos(t),
            )
        else:
            for m in range(joint - 1, self.object.n):
                angles[m] += degrees
        return ObjectPose(self.object, base, tuple(a % 360.0 for a in angles))

    def relative_angles(self) -> tuple[float, ...]:
        """θr in degrees, signed differences wrapped into [0, 360)."""
        out, prev = [], 0.0
        for a in self.angles:
            out.append((a - prev) % 360.0)
            prev = a
        return tuple(out)
