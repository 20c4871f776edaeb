"""Perception values; measured angles quantized into O (docs/spec.md §6.2). No OpenCV here."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame
from planhrc.model.orientations import OrientationSet, format_angle


@dataclass(frozen=True)
class LinkIssue:
    """Why one link's reading cannot be trusted."""

    link: int
    reason: str

    def describe(self) -> str:
        """``l3: marker 2 not visible``."""
        return f"l{self.link}: {self.reason}"


@dataclass(frozen=True)
class Perception:
    """One reading of the object: the configuration, or None with the reasons it is uncertain."""

    time: float
    configuration: Configuration | None
    measured: tuple[float | None, ...]
    issues: tuple[LinkIssue, ...] = ()
    base: tuple[float, float] | None = None  # where j1 was seen (metres), when the source says

    @property
    def certain(self) -> bool:
        """True when every link was read within tolerance."""
        return self.configuration is not None and not self.issues

    def describe(self) -> str:
        """The configuration or the issues, in one line."""
        if self.configuration is not None and not self.issues:
            return self.configuration.describe()
        return "uncertain: " + "; ".join(i.describe() for i in self.issues)


class Perceiver(Protocol):
    """Anything that reads the object's state: a camera pipeline, a ROS topic, a simulator."""

    def perceive(self, time: float) -> Perception:
        """A fresh reading at the given time."""
        ...


def safe_tolerance(orientations: OrientationSet, tolerance_deg: float) -> float:
    """The tolerance, kept under half the smallest gap of O so that no reading snaps wrongly.

    With a tolerance of half a gap or more, a link stopped between two values of O would be
    read as one of them, with certainty: a silently wrong configuration (docs/spec.md §6.2).
    """
    angles = [float(a) for a in orientations.angles]
    gaps = [b - a for a, b in itertools.pairwise(angles)]
    gaps.append(angles[0] + 360.0 - angles[-1])
    return min(tolerance_deg, 0.45 * min(gaps))


def quantize(
    obj: ArticulatedObject,
    time: float,
    measured: Sequence[float | None],
    tolerance_deg: float = 10.0,
) -> Perception:
    """Map measured absolute link angles θa (degrees, None = unseen) to the nearest values of O.

    A missing link, or one further than ``tolerance_deg`` from every value of O, makes the
    reading uncertain (never a silently wrong configuration). The result is in the absolute
    frame when O allows it, else converted to the relative frame by signed differencing.
    """
    o = obj.orientations
    issues: list[LinkIssue] = []
    if o.is_group:
        indices: list[int] = []
        for k, a in enumerate(measured, start=1):
            if a is None:
                issues.append(LinkIssue(k, f"marker {obj.links[k - 1].marker_id} not visible"))
                continue
            i, d = o.nearest(a)
            if d > tolerance_deg:
                issues.append(LinkIssue(k, _off(a, d, tolerance_deg)))
            indices.append(i)
        if issues:
            return Perception(time, None, tuple(measured), tuple(issues))
        try:
            config = Configuration(obj, Frame.ABSOLUTE, tuple(indices))
        except ValueError as exc:
            return Perception(time, None, tuple(measured), (LinkIssue(0, str(exc)),))
        return Perception(time, config, tuple(measured))
    rel: list[int] = []
    prev: float | None = 0.0
    for k, a in enumerate(measured, start=1):
        if a is None or prev is None:
            issues.append(
                LinkIssue(k, "marker not visible" if a is None else "previous link unseen")
            )
            prev = a
            continue
        r = (a - prev) % 360.0
        i, d = o.nearest(r)
        if d > tolerance_deg:
            issues.append(LinkIssue(k, _off(r, d, tolerance_deg)))
        rel.append(i)
        prev = a
    if issues:
        return Perception(time, None, tuple(measured), tuple(issues))
    try:
        config = Configuration(obj, Frame.RELATIVE, tuple(rel))
    except ValueError as exc:
        return Perception(time, None, tuple(measured), (LinkIssue(0, str(exc)),))
    return Perception(time, config, tuple(measured))


def _off(angle: float, distance: float, tolerance: float) -> str:
    return (
        f"angle {angle:.1f} deg is {distance:.1f} deg from the nearest orientation "
        f"(tolerance {format_angle_float(tolerance)} deg)"
    )


def format_angle_float(value: float) -> str:
    """``10`` or ``7.5``."""
    from fractions import Fraction

    return format_angle(Fraction(value).limit_denominator(1000))
