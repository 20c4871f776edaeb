"""Each camera frame's reading held against the truth of a simulated world (docs/spec.md §6.2).

The loop never sees the truth; a simulation does, and this is where the two meet: a frame read
with certainty into a configuration other than the one nearest the true angles is a silently
wrong reading (the rule is that there are none), and every link a frame measured has an angle
error against the true one. Pure: no OpenCV, no engine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from planhrc.model.configuration import Configuration, Frame
from planhrc.model.orientations import wrap180
from planhrc.model.perception import Perception
from planhrc.model.pose import ObjectPose

#: The accuracy a measured link must have (degrees): the issue's "visible links within 1°".
WITHIN_DEG = 1.0


@dataclass
class PerceptionAudit:
    """Counts over the frames scored: how many, how many read with certainty, how many of those
    were wrong, and each measured link's angle error (degrees) against the truth."""

    frames: int = 0
    certain: int = 0
    wrong_certain: int = 0
    links_measured: int = 0
    links_within: int = 0
    links_hidden: int = 0  # links a frame did not measure (an arm or a hand over the marker)
    max_error_deg: float = 0.0
    first_wrong: str | None = None  # the first wrong reading, for whoever must find out why
    _errors: list[float] = field(default_factory=list, repr=False)

    def score(self, perception: Perception, truth: ObjectPose) -> None:
        """Count one frame's reading against the true pose at the frame's time."""
        obj = truth.object
        self.frames += 1
        for seen, true in zip(perception.measured, truth.angles, strict=True):
            if seen is None:
                self.links_hidden += 1
                continue
            err = abs(wrap180(seen - true))
            self.links_measured += 1
            self.links_within += err <= WITHIN_DEG
            self.max_error_deg = max(self.max_error_deg, err)
            self._errors.append(err)
        if perception.configuration is None or perception.issues:
            return
        self.certain += 1
        nearest = tuple(obj.orientations.nearest(a)[0] for a in truth.angles)
        truth_config = Configuration(obj, Frame.ABSOLUTE, nearest)
        if perception.configuration.to(Frame.ABSOLUTE) != truth_config:
            self.wrong_certain += 1
            if self.first_wrong is None:
                self.first_wrong = (
                    f"t={perception.time:.2f}s read {perception.configuration.describe()}, "
                    f"true angles {', '.join(f'{a:.1f}' for a in truth.angles)}"
                )

    def as_dict(self) -> dict[str, Any]:
        """JSON-able: the counts, the within-1° rate and the median and largest error."""
        errs = sorted(self._errors)
        return {
            "frames": self.frames,
            "certain": self.certain,
            "wrong_certain": self.wrong_certain,
            "links_measured": self.links_measured,
            "links_within_1deg": self.links_within,
            "links_hidden": self.links_hidden,
            "within_1deg_rate": round(self.links_within / self.links_measured, 4)
            if self.links_measured
            else None,
            "median_error_deg": round(errs[len(errs) // 2], 3) if errs else None,
            "max_error_deg": round(self.max_error_deg, 3),
            "first_wrong": self.first_wrong,
        }
