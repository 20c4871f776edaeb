"""Articulated objects α = (L, J): links, joints, anchoring, limits (docs/spec.md §1.1, §1.4)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from planhrc.errors import InvalidValueError
from planhrc.model.orientations import JointLimits, JointRange, OrientationSet

#: The paper's wooden object: 15.5 cm links, 3 cm wide (Section 3).
DEFAULT_LENGTH = 0.155
DEFAULT_WIDTH = 0.03


@dataclass(frozen=True)
class Link:
    """A rigid link: length and width in metres, and the id of its fiducial marker."""

    length: float = DEFAULT_LENGTH
    width: float = DEFAULT_WIDTH
    marker_id: int = 0

    def __post_init__(self) -> None:
        if not self.length > 0 or not self.width > 0:
            raise InvalidValueError(
                f"a link needs a positive length and width, got {self.length} x {self.width}"
            )
        if self.marker_id < 0:
            raise InvalidValueError(f"marker id must be >= 0, got {self.marker_id}")


@dataclass(frozen=True)
class ArticulatedObject:
    """n links l1..ln and joints j1..jn; j1 ties l1 to l0, virtual unless ``anchored``."""

    links: tuple[Link, ...]
    orientations: OrientationSet
    anchored: bool = False
    limits: tuple[JointLimits | None, ...] = ()
    ranges: tuple[JointRange, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = len(self.links)
        if n < 1:
            raise InvalidValueError("an articulated object needs at least one link")
        limits = self.limits or (None,) * n
        if len(limits) != n:
            raise InvalidValueError(f"{len(limits)} joint limits given for {n} joints j1..j{n}")
        if limits[0] is not None and not self.anchored:
            raise InvalidValueError(
                "j1 of a free object is not a physical joint: limits on j1 need an anchored object"
            )
        object.__setattr__(self, "limits", tuple(limits))
        ranges = tuple(JointRange.of(self.orientations, lim) for lim in limits)
        object.__setattr__(self, "ranges", ranges)

    @classmethod
    def chain(
        cls,
        n: int,
        orientations: OrientationSet,
        *,
        anchored: bool = False,
        limits: Sequence[JointLimits | None] | None = None,
        length: float = DEFAULT_LENGTH,
        width: float = DEFAULT_WIDTH,
    ) -> ArticulatedObject:
        """n equal links whose markers are 0..n−1 (marker k−1 on lk)."""
        if n < 1:
            raise InvalidValueError(f"--links must be at least 1, got {n}")
        links = tuple(Link(length, width, marker_id=k) for k in range(n))
        return cls(links, orientations, anchored, tuple(limits) if limits else ())

    @property
    def n(self) -> int:
        """Number of links (and joints)."""
        return len(self.links)

    @property
    def bounded(self) -> bool:
        """True when some joint has limits (or O itself is not a ring)."""
        return any(not r.circular for r in self.ranges)

    def range(self, joint: int) -> JointRange:
        """The range of joint jk (1-based)."""
        self.check_joint(joint)
        return self.ranges[joint - 1]

    def check_joint(self, joint: int) -> None:
        """Raise unless 1 <= joint <= n."""
        if not 1 <= joint <= self.n:
            raise InvalidValueError(
                f"joint j{joint} does not exist: valid joints are j1..j{self.n}"
            )
