"""Scenario and object files' physical keys (docs/spec.md §8.2, §8.3): folds, table, obstacles.

Keys (metres and degrees; all optional)::

    ignore_collisions: false      # true: the paper's abstract model, no geometry at all
    max_fold: 120                 # |θr_k| limit of every joint that folds, or {j3: 90, j4: 120}
    table: [[-0.5, -0.4], [0.5, -0.4], [0.5, 0.4], [-0.5, 0.4]]       # the table's outline
    obstacles: [{name: box, points: [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2]]}]
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.geometry import Geometry, Region

#: The keys this module reads.
GEOMETRY_KEYS = ("ignore_collisions", "max_fold", "table", "obstacles")

#: JSON-schema fragments for files validated by a schema (scenario files).
POLYGON_SCHEMA: dict[str, Any] = {
    "type": "array",
    "items": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
    "minItems": 3,
}
FOLD_SCHEMA: dict[str, Any] = {"type": "number", "minimum": 0, "exclusiveMaximum": 180}
MAX_FOLD_SCHEMA: dict[str, Any] = {
    "oneOf": [
        FOLD_SCHEMA,
        {
            "type": "object",
            "patternProperties": {"^j[0-9]+$": FOLD_SCHEMA},
            "additionalProperties": False,
        },
    ]
}
OBSTACLES_SCHEMA: dict[str, Any] = {
    "type": "array",
    "items": {
        "type": "object",
        "additionalProperties": False,
        "properties": {"name": {"type": "string"}, "points": POLYGON_SCHEMA},
        "required": ["points"],
    },
}

#: Why an anchored object has no upstream rotations (docs/spec.md §8.5).
ANCHORED_NO_UPSTREAM = (
    "an anchored object has no upstream rotations: turning the side of a joint towards "
    "the fixture would drag the fixture (docs/spec.md §8.5)"
)
#: The same, for a file that asks for them.
ANCHORED_UPSTREAM = (
    f"{ANCHORED_NO_UPSTREAM}; remove 'upstream: true', or set 'ignore_collisions: true' for the "
    "paper's abstract model"
)


def centred_base(obj: ArticulatedObject) -> tuple[float, float]:
    """Where j1 lies by default: the straight object centred on the table's origin."""
    return (-sum(link.length for link in obj.links) / 2, 0.0)


def geometry_of(
    spec: Mapping[str, Any], obj: ArticulatedObject, base: tuple[float, float] = (0.0, 0.0)
) -> Geometry | None:
    """The geometry a description mapping asks for; None with ``ignore_collisions: true``."""
    ignore = spec.get("ignore_collisions", False)
    if not isinstance(ignore, bool):
        raise InvalidValueError(f"ignore_collisions must be true or false, got {ignore!r}")
    if ignore:
        extra = [k for k in ("max_fold", "table", "obstacles") if k in spec]
        if extra:
            raise InvalidValueError(
                f"ignore_collisions: true is the paper's abstract model, which has no "
                f"{', '.join(extra)}; remove them or the switch"
            )
        return None
    obstacles = spec.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise InvalidValueError("obstacles must be a list of {name, points}")
    regions = []
    for i, ob in enumerate(obstacles):
        if not isinstance(ob, Mapping) or "points" not in ob or set(ob) - {"name", "points"}:
            raise InvalidValueError(f"obstacles[{i}] must be a mapping of name and points")
        name = str(ob.get("name", f"obstacle {i + 1}"))
        regions.append(Region(name, _points(ob["points"], f"obstacles[{i}].points")))
    table = Region("table", _points(spec["table"], "table")) if "table" in spec else None
    return Geometry(base, max_fold(spec.get("max_fold"), obj), table, tuple(regions))


def max_fold(value: Any, obj: ArticulatedObject) -> tuple[float | None, ...]:
    """Per-joint fold limits: one number for every joint that folds, or ``{jK: degrees}``."""
    n = obj.n
    if value is None:
        return ()
    if not isinstance(value, Mapping):
        first = 0 if obj.anchored else 1  # a free object's j1 is its heading, not a fold
        fold = _fold(value, "max_fold")
        return tuple(None if k < first else fold for k in range(n))
    out: list[float | None] = [None] * n
    for name, v in value.items():
        try:
            k = int(str(name).lstrip("jJ"))
        except ValueError:
            raise InvalidValueError(f"max_fold: {name!r} is not a joint jK") from None
        if not 1 <= k <= n:
            raise InvalidValueError(f"max_fold: joint j{k} is not in j1..j{n}")
        if k == 1 and not obj.anchored:
            raise InvalidValueError("max_fold: j1 of a free object is its heading, not a fold")
        out[k - 1] = _fold(v, f"max_fold.j{k}")
    return tuple(out)


def _fold(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidValueError(f"{where} must be a number of degrees, got {value!r}")
    if not (math.isfinite(value) and 0 <= value < 180):
        raise InvalidValueError(f"{where} must be in [0, 180) degrees, got {value}")
    return float(value)


def _points(value: Any, where: str) -> tuple[tuple[float, float], ...]:
    ok = isinstance(value, list) and len(value) >= 3
    ok = ok and all(
        isinstance(p, list | tuple)
        and len(p) == 2
        and all(isinstance(c, int | float) and not isinstance(c, bool) for c in p)
        for p in value
    )
    if not ok:
        raise InvalidValueError(f"{where} must be a list of at least 3 [x, y] points (metres)")
    return tuple((float(x), float(y)) for x, y in value)
