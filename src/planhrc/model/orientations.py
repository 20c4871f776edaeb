"""The allowed orientations O and per-joint ranges, rings or chains (docs/spec.md §1.2, §1.4)."""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

from planhrc.errors import InvalidValueError, OrientationError

FULL_TURN = Fraction(360)
#: A typed angle this close (degrees) to a value of O is that value: 0.01°, twice the rounding of
#: the two decimals planhrc prints (never more than a quarter of the gap between two values).
MATCH_TOLERANCE = 0.01
MAX_DEGREES = 10**6  # an angle given as input: a few thousand turns at most
_EXPONENT = re.compile(r"[eE]\s*([+-]?\d+)")


def to_angle(value: float | int | str | Fraction) -> Fraction:
    """Exact angle in degrees from a number or a decimal string (``"22.5"``, ``"-90"``)."""
    if isinstance(value, Fraction):
        return value
    if isinstance(value, int) and abs(value) > MAX_DEGREES:
        raise InvalidValueError(f"angle of {value.bit_length()} bits is beyond ±{MAX_DEGREES}")
    text = str(value).strip()
    # bounded before Fraction sees it: "1e100000000" would build a gigantic integer
    exponent = _EXPONENT.search(text)
    if len(text) > 64 or (exponent is not None and abs(int(exponent.group(1))) > 30):
        raise InvalidValueError(f"angle {text[:24]!r}: write a plain number of degrees, e.g. -90")
    try:
        angle = Fraction(text)
    except (ValueError, ZeroDivisionError) as exc:
        raise InvalidValueError(f"angle {value!r} is not a number of degrees") from exc
    if abs(angle) > MAX_DEGREES:
        raise InvalidValueError(f"angle {text!r} is beyond ±{MAX_DEGREES} degrees")
    return angle


def normalize(angle: Fraction) -> Fraction:
    """The angle taken modulo 360, in [0, 360)."""
    return angle % FULL_TURN


def wrap180(degrees: float) -> float:
    """A (continuous) angle difference brought into [-180, 180)."""
    return (degrees + 180.0) % 360.0 - 180.0


def format_angle(angle: Fraction) -> str:
    """Human-readable degrees: ``90``, ``22.5``, ``51.43`` (rounded to 2 decimals)."""
    if angle.denominator == 1:
        return str(angle.numerator)
    text = f"{float(angle):.2f}".rstrip("0").rstrip(".")
    return text


@dataclass(frozen=True)
class OrientationSet:
    """An ordered set O of allowed angles (Section 3); ``circular`` makes its order a ring."""

    angles: tuple[Fraction, ...]
    circular: bool

    def __post_init__(self) -> None:
        if len(self.angles) < 2:
            raise InvalidValueError(f"an orientation set needs at least 2 angles, got {len(self)}")
        for a in self.angles:
            if not 0 <= a < FULL_TURN:
                raise OrientationError(f"angle {format_angle(a)} is outside [0, 360)")
        if any(b <= a for a, b in zip(self.angles, self.angles[1:], strict=False)):
            raise InvalidValueError(
                "orientation angles must be strictly increasing: "
                + ",".join(format_angle(a) for a in self.angles)
            )
        if self.circular and len(self.angles) < 3:
            raise InvalidValueError("a circular orientation set needs at least 3 angles")

    @classmethod
    def uniform(cls, count: int) -> OrientationSet:
        """The paper's |O| values of resolution 360/|O|, starting at 0, as a ring."""
        if count < 3:
            raise InvalidValueError(f"--orientations must be at least 3, got {count}")
        return cls(tuple(FULL_TURN * i / count for i in range(count)), circular=True)

    @classmethod
    def from_angles(
        cls, values: Iterable[float | int | str | Fraction], circular: bool | None = None
    ) -> OrientationSet:
        """An explicit list (Appendix eq. 11); circular by default only when it is a full ring."""
        angles = tuple(sorted(normalize(to_angle(v)) for v in values))
        if len(set(angles)) != len(angles):
            raise InvalidValueError("orientation angles must be distinct")
        if circular is None:
            circular = len(angles) >= 3 and _is_group(angles)
        return cls(angles, circular=circular)

    def __len__(self) -> int:
        return len(self.angles)

    @property
    def size(self) -> int:
        """|O|."""
        return len(self.angles)

    @property
    def is_uniform(self) -> bool:
        """True when successive angles are equally spaced (upstream rotations need it)."""
        steps = {b - a for a, b in zip(self.angles, self.angles[1:], strict=False)}
        if self.circular:
            steps.add(self.angles[0] + FULL_TURN - self.angles[-1])
        return len(steps) == 1

    @cached_property
    def is_group(self) -> bool:
        """True when O = {i·360/|O|}: sums and differences of angles stay in O (frame changes)."""
        return self.circular and _is_group(self.angles)

    @property
    def resolution(self) -> Fraction:
        """The angle of one step (uniform sets only)."""
        return self.angles[1] - self.angles[0]

    def describe(self) -> str:
        """The values, for error messages."""
        return "{" + ", ".join(format_angle(a) for a in self.angles) + "}"

    def index(self, value: float | int | str | Fraction) -> int:
        """Position of an angle in O, or of the one within :data:`MATCH_TOLERANCE`; else raises.

        Angles such as 360/7 print rounded (``51.43``), so a value typed back from planhrc's
        output must name the exact orientation it was printed from.
        """
        angle = normalize(to_angle(value))
        exact = self._exact.get(angle)
        if exact is not None:
            return exact
        i, d = self.nearest(float(angle))
        if d <= self.tolerance:
            return i
        raise OrientationError(
            f"angle {format_angle(to_angle(value))} is not in the orientation set O = "
            f"{self.describe()} (nor within {self.tolerance:g}° of a value of it)"
        )

    @cached_property
    def _exact(self) -> dict[Fraction, int]:
        return {a: i for i, a in enumerate(self.angles)}

    @property
    def tolerance(self) -> float:
        """How far (degrees) a typed angle may be from a value of O and still name it."""
        gaps = [float(b - a) for a, b in zip(self.angles, self.angles[1:], strict=False)]
        return min(MATCH_TOLERANCE, min(gaps) / 4)

    def nearest(self, value: float) -> tuple[int, float]:
        """The index of the value of O nearest to a (continuous) angle and the distance in degrees
        (the lowest such index on a tie)."""
        degrees = self._degrees
        candidates: Iterable[int] = range(len(degrees))
        if self._ring and math.isfinite(value):  # i·360/m: one of the two values around it
            m = len(degrees)
            k = math.floor((value % 360.0) * m / 360.0)
            candidates = sorted({k % m, (k + 1) % m})
        best, best_d = 0, 360.0
        for i in candidates:
            d = abs(wrap180(value - degrees[i]))
            if d < best_d:
                best, best_d = i, d
        return best, best_d

    @cached_property
    def _ring(self) -> bool:
        """True when the values are i·360/|O| (``nearest`` looks at two of them, not all)."""
        return _is_group(self.angles)

    @cached_property
    def _degrees(self) -> tuple[float, ...]:
        """The angles as floats (``nearest`` runs for every link of every camera frame)."""
        return tuple(float(a) for a in self.angles)

    def angle(self, index: int) -> Fraction:
        """The angle at a position of O."""
        return self.angles[index]


def _is_group(angles: Sequence[Fraction]) -> bool:
    m = len(angles)
    return all(a == FULL_TURN * i / m for i, a in enumerate(angles))


@dataclass(frozen=True)
class JointLimits:
    """Bounds of a joint's relative angle: the arc from ``lower`` to ``upper`` going clockwise."""

    lower: Fraction
    upper: Fraction

    @classmethod
    def parse(cls, text: str) -> JointLimits:
        """From ``LO:HI`` in degrees, e.g. ``-90:90``."""
        parts = text.split(":")
        if len(parts) != 2:
            raise InvalidValueError(f"joint limits {text!r} must be LO:HI in degrees, e.g. -90:90")
        return cls(to_angle(parts[0]), to_angle(parts[1]))

    def describe(self) -> str:
        """``-90:90``."""
        return f"{format_angle(self.lower)}:{format_angle(self.upper)}"


@dataclass(frozen=True)
class JointRange:
    """The orientation indices one joint may take, in order: a ring, or a bounded chain."""

    positions: tuple[int, ...]
    circular: bool

    @classmethod
    def of(cls, orientations: OrientationSet, limits: JointLimits | None) -> JointRange:
        """The range of a joint with the given limits (None: the whole of O in O's own order)."""
        m = orientations.size
        if limits is None:
            return cls(tuple(range(m)), circular=orientations.circular)
        lo = orientations.index(limits.lower)
        hi = orientations.index(limits.upper)
        if not orientations.circular:
            if hi < lo:
                raise InvalidValueError(
                    f"joint limits {limits.describe()} run backwards in O = {orientations.describe()}"
                )
            positions = tuple(range(lo, hi + 1))
        else:
            length = (hi - lo) % m + 1
            if length >= m:
                raise InvalidValueError(
                    f"joint limits {limits.describe()} cover all of O; give no limits for a free joint"
                )
            positions = tuple((lo + i) % m for i in range(length))
        if len(positions) < 2:
            raise InvalidValueError(f"joint limits {limits.describe()} leave a joint no motion")
        return cls(positions, circular=False)

    @property
    def size(self) -> int:
        """Number of values the joint can take."""
        return len(self.positions)

    @cached_property
    def places(self) -> dict[int, int]:
        """Place along the range of each orientation index in it (O(1) look-ups)."""
        return {i: p for p, i in enumerate(self.positions)}

    def contains(self, index: int) -> bool:
        """True when the orientation index is within the range."""
        return index in self.places

    def position(self, index: int) -> int:
        """Place of an orientation index along the range."""
        try:
            return self.places[index]
        except KeyError:
            raise ValueError(f"orientation index {index} is not in the range") from None

    def step(self, index: int, sign: int) -> int | None:
        """The index one step clockwise (+1) or anticlockwise (−1), or None past a bound."""
        p = self.position(index) + sign
        if self.circular:
            return self.positions[p % len(self.positions)]
        if 0 <= p < len(self.positions):
            return self.positions[p]
        return None
