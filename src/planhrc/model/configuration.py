"""Absolute and relative configurations (eq. 2–3), exact conversions, and partial goals."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from fractions import Fraction

from planhrc.errors import InvalidValueError, OrientationError, UnsupportedError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.orientations import format_angle, to_angle

MAX_VALUES = 1000  # items in one comma-separated list of angles
MAX_ITEM = 64  # characters of one item


def split_values(text: str) -> list[str]:
    """``0,90,*`` → ["0", "90", "*"]; an empty item, an overlong item or too many items is an
    InvalidValueError naming it (the command line and the dashboard read goals through this)."""
    if text.count(",") >= MAX_VALUES:
        raise InvalidValueError(f"more than {MAX_VALUES} comma-separated values")
    items = [t.strip() for t in text.split(",")]
    if any(not t for t in items):
        raise InvalidValueError(f"{text!r} has an empty value; write A1,A2,...,An")
    long = next((t for t in items if len(t) > MAX_ITEM), None)
    if long is not None:
        raise InvalidValueError(f"value {long[:20]!r}... is longer than {MAX_ITEM} characters")
    return items


class Frame(StrEnum):
    """Which angles a configuration lists: θa (table frame) or θr (joint angles)."""

    ABSOLUTE = "absolute"
    RELATIVE = "relative"


def require_group(obj: ArticulatedObject, what: str) -> None:
    """Raise unless O = {i·360/|O|}, which frame changes and the absolute frame need."""
    if not obj.orientations.is_group:
        raise UnsupportedError(
            f"{what} needs the uniform orientation set {{i·360/|O|}} so that sums and "
            f"differences of angles stay in O; O = {obj.orientations.describe()}"
        )


@dataclass(frozen=True)
class Configuration:
    """A configuration of an object: one orientation index per link/joint, in a frame."""

    object: ArticulatedObject
    frame: Frame
    indices: tuple[int, ...]

    def __post_init__(self) -> None:
        n, m = self.object.n, self.object.orientations.size
        if len(self.indices) != n:
            raise InvalidValueError(
                f"a configuration of {n} joints needs {n} values (j1..j{n}), got {len(self.indices)}"
            )
        for k, i in enumerate(self.indices, start=1):
            if not 0 <= i < m:
                raise OrientationError(f"j{k}: orientation index {i} is outside 0..{m - 1}")
        if self.frame is Frame.ABSOLUTE:
            require_group(self.object, "an absolute configuration")
        rel = self.relative_indices()
        for k, i in enumerate(rel, start=1):
            rng = self.object.ranges[k - 1]
            if not rng.contains(i):
                lim = self.object.limits[k - 1]
                bound = lim.describe() if lim is not None else self.object.orientations.describe()
                raise OrientationError(
                    f"j{k}: relative angle {format_angle(self.object.orientations.angle(i))} "
                    f"is outside the joint's range {bound}"
                )

    @classmethod
    def from_angles(
        cls, obj: ArticulatedObject, frame: Frame, angles: Sequence[float | int | str | Fraction]
    ) -> Configuration:
        """From degrees, one value per joint j1..jn, each of which must be in O."""
        if len(angles) != obj.n:
            raise InvalidValueError(
                f"expected {obj.n} angles (j1..j{obj.n}) for {obj.n} links, got {len(angles)}"
            )
        indices = []
        for k, a in enumerate(angles, start=1):
            try:
                indices.append(obj.orientations.index(a))
            except OrientationError as exc:
                raise OrientationError(f"j{k}: {exc}") from None
        return cls(obj, frame, tuple(indices))

    @property
    def angles(self) -> tuple[Fraction, ...]:
        """The angles in degrees."""
        o = self.object.orientations
        return tuple(o.angle(i) for i in self.indices)

    def relative_indices(self) -> tuple[int, ...]:
        """θr as indices: θr_1 = θa_1, θr_k = θa_k − θa_(k−1) mod 360 (docs/spec.md §1.3)."""
        if self.frame is Frame.RELATIVE:
            return self.indices
        m = self.object.orientations.size
        prev = 0
        out = []
        for a in self.indices:
            out.append((a - prev) % m)
            prev = a
        return tuple(out)

    def absolute_indices(self) -> tuple[int, ...]:
        """θa as indices: prefix sums of θr modulo 360."""
        if self.frame is Frame.ABSOLUTE:
            return self.indices
        require_group(self.object, "converting to absolute angles")
        m = self.object.orientations.size
        total = 0
        out = []
        for r in self.indices:
            total = (total + r) % m
            out.append(total)
        return tuple(out)

    def to(self, frame: Frame) -> Configuration:
        """The same configuration expressed in another frame (exact)."""
        if frame is self.frame:
            return self
        if frame is Frame.RELATIVE:
            return Configuration(self.object, frame, self.relative_indices())
        return Configuration(self.object, frame, self.absolute_indices())

    def absolute_degrees(self) -> tuple[float, ...]:
        """θa in degrees for forward kinematics; works for any O by summing exact angles."""
        if self.frame is Frame.ABSOLUTE:
            return tuple(float(a) for a in self.angles)
        total = Fraction(0)
        out = []
        for a in self.angles:
            total = (total + a) % 360
            out.append(float(total))
        return tuple(out)

    def describe(self) -> str:
        """``relative(0,90,270)``."""
        return f"{self.frame.value}(" + ",".join(format_angle(a) for a in self.angles) + ")"


@dataclass(frozen=True)
class Goal:
    """A full or partial goal configuration: None marks a joint/link we don't care about."""

    object: ArticulatedObject
    frame: Frame
    targets: tuple[int | None, ...]

    def __post_init__(self) -> None:
        n, m = self.object.n, self.object.orientations.size
        if len(self.targets) != n:
            raise InvalidValueError(
                f"a goal for {n} joints needs {n} values (j1..j{n}, '*' for don't care), "
                f"got {len(self.targets)}"
            )
        if all(t is None for t in self.targets):
            raise InvalidValueError("a goal must fix at least one joint (all values are '*')")
        for k, t in enumerate(self.targets, start=1):
            if t is not None and not 0 <= t < m:
                raise OrientationError(f"j{k}: orientation index {t} is outside 0..{m - 1}")
        if self.frame is Frame.ABSOLUTE:
            require_group(self.object, "an absolute goal")
        elif not self.is_full:
            for k, t in enumerate(self.targets, start=1):
                if t is not None and not self.object.ranges[k - 1].contains(t):
                    raise OrientationError(
                        f"j{k}: goal angle {format_angle(self.object.orientations.angle(t))} "
                        "is outside the joint's range"
                    )
        if self.is_full:
            Configuration(self.object, self.frame, self.full_indices())  # validates ranges

    @classmethod
    def from_angles(
        cls,
        obj: ArticulatedObject,
        frame: Frame,
        values: Sequence[float | int | str | Fraction | None],
    ) -> Goal:
        """From degrees with None (or ``"*"``) for don't care."""
        if len(values) != obj.n:
            raise InvalidValueError(
                f"expected {obj.n} goal values (j1..j{obj.n}, '*' for don't care), got {len(values)}"
            )
        targets: list[int | None] = []
        for k, v in enumerate(values, start=1):
            if v is None or (isinstance(v, str) and v.strip() == "*"):
                targets.append(None)
                continue
            try:
                targets.append(obj.orientations.index(to_angle(v)))
            except OrientationError as exc:
                raise OrientationError(f"j{k}: {exc}") from None
        return cls(obj, frame, tuple(targets))

    @classmethod
    def of(cls, config: Configuration) -> Goal:
        """The full goal equal to a configuration."""
        return cls(config.object, config.frame, tuple(config.indices))

    @property
    def is_full(self) -> bool:
        """True when every value is given."""
        return all(t is not None for t in self.targets)

    def full_indices(self) -> tuple[int, ...]:
        """The targets of a full goal."""
        if not self.is_full:
            raise InvalidValueError("the goal is partial")
        return tuple(t for t in self.targets if t is not None)

    def to(self, frame: Frame) -> Goal:
        """A full goal in another frame (partial goals keep their frame)."""
        if frame is self.frame:
            return self
        if not self.is_full:
            raise UnsupportedError(
                f"a partial goal in the {self.frame.value} frame cannot be stated in the "
                f"{frame.value} frame as a conjunction of joint orientations; plan with "
                f"--formulation {self.frame.value}"
            )
        return Goal.of(Configuration(self.object, self.frame, self.full_indices()).to(frame))

    def satisfied_by(self, config: Configuration) -> bool:
        """True when the configuration meets every target (D(s) ⊑ D(goal))."""
        values = config.to(self.frame).indices
        return all(t is None or t == v for t, v in zip(self.targets, values, strict=True))

    def describe(self) -> str:
        """``absolute(0,*,90)``."""
        o = self.object.orientations
        vals = ["*" if t is None else format_angle(o.angle(t)) for t in self.targets]
        return f"{self.frame.value}(" + ",".join(vals) + ")"
