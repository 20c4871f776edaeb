"""The valid range of every number the command line takes, checked before any work starts."""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

from planhrc.errors import InvalidValueError
from planhrc.perception import CAMERA_MIN_TOLERANCE_DEG


@dataclass(frozen=True)
class Range:
    """Inclusive bounds (``low_open``: the low bound itself excluded) of one option's value."""

    low: float
    high: float
    low_open: bool = False
    integer: bool = False

    def check(self, option: str, value: object) -> None:
        """Raise naming the option and the valid range when ``value`` is outside it."""
        if isinstance(value, list):
            if not value:
                raise InvalidValueError(f"{option}: give at least one value")
            for v in value:
                self.check(option, v)
            return
        if not isinstance(value, int | float) or isinstance(value, bool):
            return
        ok = math.isfinite(value) and value <= self.high
        ok = ok and (value > self.low if self.low_open else value >= self.low)
        if not ok:
            raise InvalidValueError(f"{option} {_show(value)}: {self.describe()}")

    def describe(self) -> str:
        """``must be a whole number in 1..1000`` / ``must be a finite number > 0 and ≤ 1e+06``."""
        if self.integer:
            return f"must be a whole number in {_show(self.low)}..{_show(self.high)}"
        low = f"> {_show(self.low)}" if self.low_open else f"≥ {_show(self.low)}"
        return f"must be a finite number {low} and ≤ {_show(self.high)}"


def _show(v: float) -> str:
    if isinstance(v, int) and abs(v) >= 10**12:
        text = str(v)
        return f"{text[:6]}...({len(text)} digits)"
    return f"{v:g}" if isinstance(v, float) else str(v)


def _int(low: int, high: int) -> Range:
    return Range(low, high, integer=True)


SECONDS = Range(0, 1e6, low_open=True)  # a timeout of up to 11½ days; 0, negative, NaN refused
SEED = _int(0, 2**32 - 1)  # numpy's generators take a non-negative 32-bit seed
# dest → range, for every subcommand; (command, dest) overrides a dest's default.
RANGES: dict[str, Range] = {
    "links": _int(1, 1000),
    "orientations": _int(3, 360),
    "timeout": SECONDS,
    "seed": SEED,
    "runs": _int(1, 1000),
    "episodes": _int(1, 1_000_000),
    "frames": _int(1, 10_000),
    "steps": _int(1, 10_000),
    "iterations": _int(1, 10_000_000),
    "tolerance": Range(CAMERA_MIN_TOLERANCE_DEG, 180),  # finer: the camera is never certain
    "noise": Range(0, 255),
    "blur": Range(0, 50),
    "light": Range(0, 1),
    "camera": _int(0, 63),
    "speed": Range(0, 1e4, low_open=True),
    "time_limit": SECONDS,
    "ack_timeout": SECONDS,
    "connect_timeout": SECONDS,
    "camera_hz": Range(0, 1000, low_open=True),
    "joint_states_hz": Range(0, 50, low_open=True),  # one per 20 ms control period at most
    "domain_id": _int(0, 232),  # the ROS 2 domain ids DDS can map to ports
    "link_length": Range(0, 10, low_open=True),  # metres: a link on a table
    "link_width": Range(0, 1, low_open=True),
    "max_fold": Range(0, 180, low_open=True),  # degrees of |θr|
}
OVERRIDES: dict[tuple[str, str], Range] = {
    # markers 0..n-1 come from a 50-marker ArUco dictionary
    ("perceive", "links"): _int(1, 50),
    ("perceive-render", "links"): _int(1, 50),
    ("bench", "links"): _int(1, 200),
    ("bench", "orientations"): _int(3, 360),
    ("bench", "workers"): _int(1, 1024),
    ("ontology", "links"): _int(1, 200),
    ("ontology", "steps"): _int(1, 1000),
}


def check_ranges(args: argparse.Namespace) -> None:
    """Every numeric option of the parsed command line within its range, or one clear error."""
    command = getattr(args, "command", "")
    for dest, value in vars(args).items():
        rng = OVERRIDES.get((command, dest)) or RANGES.get(dest)
        if rng is not None and value is not None:
            rng.check("--" + dest.replace("_", "-"), value)
