"""Temporal filtering: act only on what k consecutive frames agree on (docs/spec.md §6.3)."""

from __future__ import annotations

from collections import deque

from planhrc.errors import InvalidValueError
from planhrc.model.perception import LinkIssue, Perception


class TemporalFilter:
    """Agreement over the last ``agreement`` frames; anything less is reported as uncertain."""

    def __init__(self, agreement: int = 3) -> None:
        if agreement < 1:
            raise InvalidValueError(f"agreement must be at least 1 frame, got {agreement}")
        self.agreement = agreement
        self._window: deque[Perception] = deque(maxlen=agreement)

    def reset(self) -> None:
        """Forget the frames seen so far."""
        self._window.clear()

    def push(self, reading: Perception) -> Perception:
        """Add a frame's perception; the filtered perception at that frame's time."""
        self._window.append(reading)
        if not reading.certain:
            return reading
        k = self.agreement
        if len(self._window) < k:
            issue = LinkIssue(0, f"only {len(self._window)} of {k} frames seen so far")
            return Perception(reading.time, None, reading.measured, (issue,))
        issues: list[LinkIssue] = []
        unsure = sum(1 for p in self._window if not p.certain)
        if unsure:
            issues.append(LinkIssue(0, f"{unsure} of the last {k} frames were uncertain"))
        latest = reading.configuration
        assert latest is not None  # reading.certain
        changed: set[int] = set()
        for p in self._window:
            c = p.configuration
            if c is None:
                continue
            a, b = c.indices, latest.to(c.frame).indices
            changed.update(j for j, (x, y) in enumerate(zip(a, b, strict=True), start=1) if x != y)
        for link in sorted(changed):
            issues.append(LinkIssue(link, f"reading changed within the last {k} frames"))
        if issues:
            return Perception(reading.time, None, reading.measured, tuple(issues))
        return reading
