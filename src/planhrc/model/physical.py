"""The physical model's values (docs/spec.md §8): regions, a task's geometry, contacts, fold limits.

Plain values with no array library behind them, so that a command line that only builds a task
(or prints a contact) loads no numpy; the contact tests that use them are
:class:`planhrc.model.geometry.Feasibility` (numpy) and
:class:`planhrc.model.scalar.ScalarFeasibility` (pure Python), chosen by
:func:`planhrc.model.contacts.contact_tests`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING

from planhrc.errors import InvalidValueError, UnsupportedError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.rotation import MotionModel

if TYPE_CHECKING:
    from planhrc.model.sweep import Array

#: Overlap below this depth (metres) is touching, not contact (docs/spec.md §8.1).
DEFAULT_TOLERANCE = 0.001
#: Two contacts of one motion less than this far apart (radians along the arc) are simultaneous:
#: the one found first in the tests' fixed order is reported.
TIE = 1e-12
#: How far short of 180° a joint without ``max_fold`` may fold (flat back is a contact).
FOLD_EPS = 1e-6


@dataclass(frozen=True)
class Region:
    """A named simple polygon on the table (metres): an obstacle, or the table's bounds."""

    name: str
    points: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if len(self.points) < 3:
            raise InvalidValueError(f"region {self.name!r} needs at least 3 points")
        for p in self.points:
            if len(p) != 2 or not all(math.isfinite(c) for c in p):
                raise InvalidValueError(f"region {self.name!r}: point {p} is not a finite (x, y)")
        pts = self.points
        area = 0.5 * sum(
            x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(pts, (*pts[1:], pts[0]), strict=True)
        )
        if abs(area) < 1e-12:
            raise InvalidValueError(f"region {self.name!r} has no area")

    @classmethod
    def rectangle(cls, name: str, x0: float, y0: float, x1: float, y1: float) -> Region:
        """An axis-aligned rectangle between two corners."""
        lo_x, hi_x, lo_y, hi_y = min(x0, x1), max(x0, x1), min(y0, y1), max(y0, y1)
        return cls(name, ((lo_x, lo_y), (hi_x, lo_y), (hi_x, hi_y), (lo_x, hi_y)))

    def array(self) -> Array:
        """The points as an ``(V, 2)`` array."""
        import numpy as np

        return np.array(self.points, dtype=float)


@dataclass(frozen=True)
class Geometry:
    """The physical side of a task: where j1 is, fold limits per joint, table and obstacles."""

    base: tuple[float, float] = (0.0, 0.0)
    max_fold: tuple[float | None, ...] = ()
    table: Region | None = None
    obstacles: tuple[Region, ...] = ()
    tolerance: float = DEFAULT_TOLERANCE

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tolerance) and 0 <= self.tolerance < 0.05):
            raise InvalidValueError(
                f"contact tolerance must be in [0, 0.05) m, got {self.tolerance}"
            )
        for k, f in enumerate(self.max_fold, start=1):
            if f is not None and not (math.isfinite(f) and 0 <= f < 180):
                raise InvalidValueError(f"j{k}: max_fold must be in [0, 180) degrees, got {f}")
        if not all(math.isfinite(c) for c in self.base):
            raise InvalidValueError(f"base position {self.base} is not finite")

    @property
    def has_workspace(self) -> bool:
        """True when a table boundary or obstacles constrain where the object may be."""
        return self.table is not None or bool(self.obstacles)

    def with_base(self, base: tuple[float, float]) -> Geometry:
        """The same geometry with j1 elsewhere."""
        return Geometry(base, self.max_fold, self.table, self.obstacles, self.tolerance)

    def fold_limits(self, obj: ArticulatedObject) -> tuple[float, ...]:
        """Per joint j1..jn of ``obj``, the largest |θr_k| (degrees) a state may have (inf: no
        fold, a free object's j1, whose θr_1 is the heading)."""
        n = obj.n
        if self.max_fold and len(self.max_fold) != n:
            raise InvalidValueError(
                f"{len(self.max_fold)} max_fold values given for {n} joints j1..j{n}"
            )
        folds = list(self.max_fold) or [None] * n
        limit = [180.0 - FOLD_EPS if f is None else float(f) for f in folds]
        if not obj.anchored:
            limit[0] = math.inf  # l0 is virtual: θr_1 is the heading, not a fold
        return tuple(limit)


ANCHORED_UPSTREAM = (
    "an anchored object has no upstream rotations: turning the side of a joint towards the "
    "fixture would drag the fixture (docs/spec.md §8.5); drop --upstream, or plan in the "
    "paper's abstract model with --ignore-collisions"
)


def require_physical(obj: ArticulatedObject, motion: MotionModel) -> None:
    """Raise unless the motion model is physically possible for the object (docs/spec.md §8.5)."""
    if obj.anchored and motion.has_upstream:
        raise UnsupportedError(ANCHORED_UPSTREAM)


class ContactKind(StrEnum):
    """What makes a state or motion infeasible."""

    LINKS = "links"
    FOLD = "fold"
    OBSTACLE = "obstacle"
    TABLE = "table"


@dataclass(frozen=True)
class Contact:
    """One reason a state or motion is infeasible; ``at_deg`` is how far into a motion it occurs."""

    kind: ContactKind
    first: int
    second: int | None = None
    region: str = ""
    at_deg: float | None = None
    detail: str = ""

    @property
    def links(self) -> tuple[int, ...]:
        """The links (1-based) involved (the joint's two links for a fold)."""
        if self.kind is ContactKind.FOLD:
            return (self.first - 1, self.first) if self.first > 1 else (self.first,)
        return (self.first,) if self.second is None else (self.first, self.second)

    def describe(self) -> str:
        """``l5 overlaps l1``, ``j4 folds flat back``, ``l2 meets obstacle 'box'``…"""
        where = f" {self.at_deg:.1f} deg into the motion" if self.at_deg else ""
        if self.kind is ContactKind.LINKS:
            return f"l{self.first} overlaps l{self.second}{where}"
        if self.kind is ContactKind.FOLD:
            return f"j{self.first} {self.detail}{where}"
        if self.kind is ContactKind.OBSTACLE:
            return f"l{self.first} meets obstacle {self.region!r}{where}"
        return f"l{self.first} leaves the table{where}"

    def as_dict(self) -> dict[str, object]:
        """A JSON-ready form."""
        return {
            "kind": self.kind.value,
            "links": list(self.links),
            "region": self.region or None,
            "at_deg": self.at_deg,
            "text": self.describe(),
        }


def fold_contact(limit: float, joint: int, folded: float, at: float | None = None) -> Contact:
    """The contact of joint ``joint`` folding to ``folded`` degrees past its ``limit``."""
    what = (
        "folds flat back (|θr| = 180 deg)"
        if limit >= 180 - 2 * FOLD_EPS
        else f"folds to {abs(folded):.1f} deg, beyond its max_fold {limit:g} deg"
    )
    return Contact(ContactKind.FOLD, joint, at_deg=at, detail=what)


def earliest(
    links: tuple[float, Contact] | None, workspace: tuple[float, Contact] | None
) -> Contact | None:
    """The first contact of a motion from its link-link candidate and its workspace candidate
    (each with the arc in radians at which it happens; the workspace one wins only when it is
    earlier by more than ``TIE``), with that arc in degrees; None when there is neither."""
    if workspace is not None and (links is None or workspace[0] < links[0] - TIE):
        links = workspace
    if links is None:
        return None
    at, c = links
    return Contact(c.kind, c.first, c.second, c.region, math.degrees(at), c.detail)
