"""The object-description file (YAML or JSON) that ``planhrc perceive --object`` reads.

links: 5                  # a count, or a list of {length, width, marker}
length: 0.155             # metres, default for every link (the paper's wooden object)
width: 0.03
markers: [0, 1, 2, 3, 4]  # optional: marker id of l1..ln (default k−1)
orientations: 8           # |O| (uniform, resolution 360/|O|), or a list of angles
circular: true            # only for an explicit list (default: a full ring or not)
anchored: false
limits: {j2: "-90:90"}    # optional joint limits, LO:HI in degrees
max_fold: 120             # optional (SPEC §8): |θr_k| limit, or {j3: 90}; no joint folds flat
table: [[-0.5, -0.4], [0.5, -0.4], [0.5, 0.4], [-0.5, 0.4]]   # optional outline, metres
obstacles: [{name: box, points: [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2]]}]  # optional polygons
ignore_collisions: false  # true: the paper's abstract model (no geometry)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from planhrc.errors import InvalidValueError, shorten
from planhrc.files import read_input_text
from planhrc.model.articulated import DEFAULT_LENGTH, DEFAULT_WIDTH, ArticulatedObject, Link
from planhrc.model.geometry import Geometry
from planhrc.model.geometry_spec import GEOMETRY_KEYS, geometry_of
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.yamlinput import YAMLInputError, check_numbers, load_yaml

KEYS = {
    "links",
    "length",
    "width",
    "markers",
    "orientations",
    "circular",
    "anchored",
    "limits",
    *GEOMETRY_KEYS,
}


def load_object(path: Path) -> ArticulatedObject:
    """Read an object description from a ``.yaml``/``.yml`` or ``.json`` file."""
    return load_object_geometry(path)[0]


def load_object_geometry(path: Path) -> tuple[ArticulatedObject, Geometry | None]:
    """An object file's object and its physical model (None with ``ignore_collisions: true``)."""
    text = read_input_text(path, "object", limit=1 << 20)
    try:
        # YAML bounded (aliases, nesting); numbers finite and bounded in both
        data = json.loads(text) if path.suffix == ".json" else load_yaml(text, str(path))
        check_numbers(data, str(path))  # no NaN, no infinity, no huge numbers
    except (json.JSONDecodeError, RecursionError, ValueError) as exc:
        if isinstance(exc, YAMLInputError):
            raise InvalidValueError(str(exc)) from None
        raise InvalidValueError(f"{path}: not valid JSON: {shorten(str(exc), 200)}") from None
    if not isinstance(data, dict):
        raise InvalidValueError(f"{path}: the object file must be a mapping of {sorted(KEYS)}")
    try:
        obj = object_from_dict(data)
        return obj, geometry_of(data, obj)
    except InvalidValueError as exc:
        raise InvalidValueError(f"{path}: {exc}") from None


def object_from_dict(data: dict[str, Any]) -> ArticulatedObject:
    """Build the object a description mapping describes (see the module docstring)."""
    unknown = set(data) - KEYS
    if unknown:
        raise InvalidValueError(f"unknown keys {sorted(unknown)}; known: {sorted(KEYS)}")
    if "links" not in data or "orientations" not in data:
        raise InvalidValueError("an object needs 'links' and 'orientations'")
    length = float(data.get("length", DEFAULT_LENGTH))
    width = float(data.get("width", DEFAULT_WIDTH))
    spec = data["links"]
    if isinstance(spec, int) and not isinstance(spec, bool):
        markers = data.get("markers", list(range(spec)))
        if not isinstance(markers, list) or len(markers) != spec:
            raise InvalidValueError(f"'markers' must list {spec} marker ids, one per link")
        links = tuple(Link(length, width, int(m)) for m in markers)
    elif isinstance(spec, list) and spec:
        links = tuple(_link(item, k, length, width) for k, item in enumerate(spec))
    else:
        raise InvalidValueError("'links' must be a positive count or a list of links")
    orient = data["orientations"]
    if isinstance(orient, int) and not isinstance(orient, bool):
        o = OrientationSet.uniform(orient)
    elif isinstance(orient, list):
        circular = data.get("circular")
        o = OrientationSet.from_angles(orient, None if circular is None else bool(circular))
    else:
        raise InvalidValueError("'orientations' must be |O| or a list of angles")
    anchored = bool(data.get("anchored", False))
    return ArticulatedObject(links, o, anchored, _limits(data.get("limits") or {}, len(links)))


def _link(item: Any, k: int, length: float, width: float) -> Link:
    if not isinstance(item, dict) or set(item) - {"length", "width", "marker"}:
        raise InvalidValueError(f"link l{k + 1} must be a mapping of length, width, marker")
    return Link(
        float(item.get("length", length)),
        float(item.get("width", width)),
        int(item.get("marker", k)),
    )


def _limits(spec: Any, n: int) -> tuple[JointLimits | None, ...]:
    if not isinstance(spec, dict):
        raise InvalidValueError("'limits' must map joints to LO:HI, e.g. {j2: '-90:90'}")
    out: list[JointLimits | None] = [None] * n
    for joint, text in spec.items():
        try:
            k = int(str(joint).lstrip("jJ"))
        except ValueError:
            raise InvalidValueError(f"limits: {joint!r} is not a joint jK") from None
        if not 1 <= k <= n:
            raise InvalidValueError(f"limits: joint j{k} is not in j1..j{n}")
        out[k - 1] = JointLimits.parse(str(text))
    return tuple(out) if any(out) else ()
