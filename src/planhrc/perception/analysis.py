"""Scene analysis: markers → θa per link → values of O, or why not (docs/spec.md §6.2, §6.3)."""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.perception import LinkIssue, Perception, quantize, safe_tolerance
from planhrc.perception import kernels
from planhrc.perception.convention import (
    DEFAULT_CONVENTION,
    Homography,
    MarkerConvention,
    marker_axes,
)
from planhrc.perception.detect import (
    MarkerDetector,
    MarkerObservation,
    Reading,
    calibrate_homography,
)
from planhrc.perception.tracking import (
    held,
    predict,
    track,
    track_frames,
    turn_guess,
    turned,
)


class SceneReader:
    """Reads one object's configuration from single images (docs/spec.md §6; Section 3 assumption A4).

    ``compiled=False`` leaves the marker kernels as they are (Python until something warms them,
    ``kernels.warm``): for a process that reads a frame or two, which would spend more on
    loading them than they save.
    """

    def __init__(
        self,
        obj: ArticulatedObject,
        convention: MarkerConvention = DEFAULT_CONVENTION,
        *,
        homography: Homography | None = None,
        tolerance_deg: float = 10.0,
        max_spread_deg: float = 6.0,
        detector: MarkerDetector | None = None,
        compiled: bool = True,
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
        self._links = tuple(ids)
        if compiled:  # compiled (or loaded from the disk cache) before any frame is read
            kernels.warm()

    def read(
        self,
        image: npt.NDArray[np.uint8],
        time: float = 0.0,
        homography: Homography | None = None,
        near: Reading | None = None,
    ) -> Reading:
        """Detect, measure and quantize; ``homography`` overrides the reader's for this frame.

        ``near``: an earlier reading. When it found every marker this frame needs, they are
        followed from there (``tracking.track``); when the links on one side of a joint are
        not found again, they are looked for where a turn of that joint by whole steps of O
        puts them (``tracking.turned``); what is still missing is looked for in a half-size
        copy of the frame and fitted at full size; when any is still missing (or the half-size
        copy shows one twice), the whole frame is read, as without ``near``.
        """
        given = homography or self.homography
        calibrate = given is None
        if near is not None and self._complete(near.markers, calibrate):
            wanted = self._wanted(calibrate)
            guess = predict(
                [m for m in near.markers if m.marker_id in wanted], near.homography, given
            )
            dictionary = self.convention.dictionary
            stayed = held(image, guess, dictionary)
            if not stayed.all():  # some moved: look where a turn put them before fitting
                moved = self._turned_first(image, near, guess, stayed, given, time)
                if moved is not None:
                    return moved
            markers = track(image, guess, dictionary)
            hom_now = given or calibrate_homography(markers, self.convention)
            if not self._complete(markers, calibrate) and hom_now is not None:
                # the links on one side of a joint turned together: try the turns of O
                found = {m.marker_id for m in markers}
                gone = {k for k, i in enumerate(self._links, start=1) if i not in found}
                markers += turned(
                    image, self.object, near, hom_now, gone, self.convention.dictionary
                )
            if not self._complete(markers, calibrate):
                # some moved otherwise: find them in a half-size copy, fit them at full size
                found = {m.marker_id for m in markers}
                located = self.detector.locate(image)
                seen = [m.marker_id for m in located]
                if all(seen.count(i) <= 1 for i in wanted):  # a second copy: read it all
                    lost = [m for m in located if m.marker_id in wanted - found]
                    markers += track(image, lost, self.convention.dictionary)
            if self._complete(markers, calibrate):
                hom = given or calibrate_homography(markers, self.convention)
                if hom is not None:
                    return Reading(self.interpret(markers, hom, time), tuple(markers), hom, True)
        markers = self.detector.detect(image)
        hom = given or calibrate_homography(markers, self.convention)
        return Reading(self.interpret(markers, hom, time), tuple(markers), hom)

    def _turned_first(
        self,
        image: npt.NDArray[np.uint8],
        near: Reading,
        guess: list[MarkerObservation],
        stayed: npt.NDArray[np.bool_],
        given: Homography | None,
        time: float,
    ) -> Reading | None:
        """The reading when the markers whose code did not read where they were (``stayed``
        false) are those of the links on one side of a joint, turned by whole steps of O: the
        ones that stayed and the turned ones fitted in one pass (``tracking.turn_guess``).
        None when any needed marker is not then found and confirmed (the caller looks further)."""
        kept = [m for m, ok in zip(guess, stayed, strict=True) if ok]
        hom_guess = given or calibrate_homography(kept, self.convention)
        if hom_guess is None:
            return None
        found = {m.marker_id for m in kept}
        gone = {k for k, i in enumerate(self._links, start=1) if i not in found}
        dictionary = self.convention.dictionary
        turn = turn_guess(image, self.object, near, hom_guess, gone, dictionary)
        if not turn:
            return None
        markers = track(image, kept + turn, dictionary)
        calibrate = given is None
        if not self._complete(markers, calibrate):
            return None
        hom = given or calibrate_homography(markers, self.convention)
        if hom is None:
            return None
        return Reading(self.interpret(markers, hom, time), tuple(markers), hom, True)

    def follow(
        self,
        images: Sequence[npt.NDArray[np.uint8]],
        time: float,
        homographies: Sequence[Homography | None],
        near: Reading,
    ) -> list[Reading]:
        """Several frames (a burst) read around one earlier reading in one pass: the readings of
        the leading frames in which every needed marker was found again where ``near`` saw it,
        up to the first frame in which one was not (that frame and the ones after it are left
        to ``read``, which looks further). Each is the reading ``read(image, near=near)`` gives
        when that first step finds every marker."""
        if len(images) != len(homographies):
            raise InvalidValueError(f"{len(images)} frames but {len(homographies)} homographies")
        givens = [h or self.homography for h in homographies]
        if not images or not self._complete(near.markers, any(g is None for g in givens)):
            return []
        guesses = []
        for given in givens:
            wanted = self._wanted(given is None)
            mine = [m for m in near.markers if m.marker_id in wanted]
            guesses.append(predict(mine, near.homography, given))
        out = []
        # every frame in one pass (a frame after one that lost a marker is fitted for nothing,
        # which is rare)
        found = track_frames(images, guesses, self.convention.dictionary)
        for markers, given in zip(found, givens, strict=True):
            if not self._complete(markers, given is None):
                break
            hom = given or calibrate_homography(markers, self.convention)
            if hom is None:
                break
            out.append(Reading(self.interpret(markers, hom, time), tuple(markers), hom, True))
        return out

    def _wanted(self, calibrate: bool) -> set[int]:
        """The marker ids a frame needs: every link's, and the table's corners to calibrate."""
        return set(self._links) | (set(self.convention.table.corner_ids) if calibrate else set())

    def _complete(self, markers: Sequence[MarkerObservation], calibrate: bool) -> bool:
        """True when every needed marker is among ``markers`` exactly once."""
        seen = Counter(m.marker_id for m in markers)
        return all(seen[i] == 1 for i in self._wanted(calibrate))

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
        once = [
            by_id[link.marker_id][0].corners
            for link in obj.links
            if len(by_id.get(link.marker_id, [])) == 1
        ]  # every marker seen once, measured in one batch
        axes = (
            [v.tolist() for v in marker_axes(hom.to_table(np.concatenate(once)).reshape(-1, 4, 2))]
            if once
            else None
        )
        row = 0
        for k, link in enumerate(obj.links, start=1):
            seen = by_id.get(link.marker_id, [])
            if len(seen) > 1:
                own.append(LinkIssue(k, f"marker {link.marker_id} seen {len(seen)} times"))
                measured.append(None)
                continue
            if not seen:
                measured.append(None)
                continue
            assert axes is not None  # this link's marker is one of ``once``
            angle, spread, side = axes[0][row], axes[1][row], axes[2][row]
            row += 1
            measured.append(angle)
            if spread > self.max_spread_deg:
                own.append(
                    LinkIssue(
                        k,
                        f"marker {link.marker_id} is distorted (edges disagree by {spread:.1f} deg)",
                    )
                )
            if hom.metric:
                expected = self.convention.marker_side(link.width)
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
    """Where j1 is: half l1's length behind l1's marker, at the middle of l1 (docs/spec.md §6.1)."""
    seen = by_id.get(obj.links[0].marker_id, [])
    if angle is None or len(seen) != 1 or not hom.metric:
        return None
    cx, cy = hom.to_table(seen[0].corners).mean(axis=0)
    t, half = math.radians(angle), obj.links[0].length / 2
    return (float(cx - half * math.cos(t)), float(cy - half * math.sin(t)))
