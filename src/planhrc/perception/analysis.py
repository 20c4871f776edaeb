"""Scene analysis: detected markers → θa per link → the nearest values of O, or why not (§6)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.perception import LinkIssue, Perception, quantize, safe_tolerance
from planhrc.perception.convention import (
    DEFAULT_CONVENTION,
    Homography,
    MarkerConvention,
    marker_axis,
    marker_size,
)
from planhrc.perception.detect import MarkerDetector, MarkerObservation, calibrate_homography


@dataclass(frozen=True)
class Reading:
    """One analysed frame: the perception, the markers seen and the homography used."""

    perception: Perception
    markers: tuple[MarkerObservation, ...]
    homography: Homography | None


class SceneReader:
    """Reads one object's configuration from single images (SPEC §6, Section 3 assumption A4)."""

    def __init__(
        self,
        obj: ArticulatedObject,
        convention: MarkerConvention = DEFAULT_CONVENTION,
        *,
        homography: Homography | None = None,
        tolerance_deg: float = 10.0,
        max_spread_deg: float = 6.0,
        detector: MarkerDetector | None = None,
    ) -> None:
        ids = [link.marker_id for link in obj.links]
        if len(set(ids)) != len(ids):
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise InvalidValueError(f"marker ids {dup} are used by more than one link: {ids}")
        corners = set(convention.table.corner_ids)
        if corners & set(ids):
            raise InvalidValueError(
                f"link markers {sorted(corners & set(ids))} clash with the table corner markers "
                f"{sorted(corners)}"
            )
        self.object = obj
        self.convention = convention
        self.homography = homography
        self.tolerance_deg = safe_tolerance(obj.orientations, tolerance_deg)
        self.max_spread_deg = max_spread_deg
        self.detector = detector or MarkerDetector(convention.dictionary)

    def read(
        self, image: npt.NDArray[np.uint8], time: float = 0.0, homography: Homography | None = None
    ) -> Reading:
        """Detect, measure and quantize; ``homography`` overrides the reader's for this frame."""
        markers = self.detector.detect(image)
        hom = homography or self.homography or calibrate_homography(markers, self.convention)
        return Reading(self.interpret(markers, hom, time), tuple(markers), hom)

    def interpret(
        self, markers: list[MarkerObservation], hom: Homography | None, time: float
    ) -> Perception:
        """The perception that a set of detected markers supports."""
        obj = self.object
        if hom is None:
            ids = ", ".join(str(i) for i in self.convention.table.corner_ids)
            reason = f"no table-to-image homography (corner markers {ids} not all seen)"
            issues = tuple(LinkIssue(k, reason) for k in range(1, obj.n + 1))
            return Perception(time, None, (None,) * obj.n, issues)
        by_id: dict[int, list[MarkerObservation]] = {}
        for m in markers:
            by_id.setdefault(m.marker_id, []).append(m)
        measured: list[float | None] = []
        own: list[LinkIssue] = []
        for k, link in enumerate(obj.links, start=1):
            seen = by_id.get(link.marker_id, [])
            if len(seen) > 1:
                own.append(LinkIssue(k, f"marker {link.marker_id} seen {len(seen)} times"))
                measured.append(None)
                continue
            if not seen:
                measured.append(None)
                continue
            corners = hom.to_table(seen[0].corners)
            angle, spread = marker_axis(corners)
            measured.append(angle)
            if spread > self.max_spread_deg:
                own.append(
                    LinkIssue(
                        k,
                        f"marker {link.marker_id} is distorted (edges disagree by {spread:.1f} deg)",
                    )
                )
            if hom.metric:
                side, expected = marker_size(corners), self.convention.marker_side(link.width)
                if not 0.75 <= side / expected <= 1.33:
                    own.append(
                        LinkIssue(
                            k,
                            f"marker {link.marker_id} measures {side * 100:.1f} cm, expected "
                            f"{expected * 100:.1f} cm (wrong homography or not on this link)",
                        )
                    )
        q = quantize(obj, time, measured, self.tolerance_deg)
        if not own:
            return dataclasses.replace(q, base=_base(obj, by_id, hom, measured[0]))
        flagged = {i.link for i in own}
        merged = sorted(own + [i for i in q.issues if i.link not in flagged], key=lambda i: i.link)
        return Perception(time, None, tuple(measured), tuple(merged))


def _base(
    obj: ArticulatedObject,
    by_id: dict[int, list[MarkerObservation]],
    hom: Homography,
    angle: float | None,
) -> tuple[float, float] | None:
    """Where j1 is: l1's marker sits at the middle of l1 (SPEC §6), so half a length behind it."""
    seen = by_id.get(obj.links[0].marker_id, [])
    if angle is None or len(seen) != 1 or not hom.metric:
        return None
    cx, cy = hom.to_table(seen[0].corners).mean(axis=0)
    t, half = math.radians(angle), obj.links[0].length / 2
    return (float(cx - half * math.cos(t)), float(cy - half * math.sin(t)))
