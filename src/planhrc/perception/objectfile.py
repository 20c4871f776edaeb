"""The object file (YAML or JSON) that ``planhrc perceive --object`` reads.

It holds a scenario's ``object:`` section (``planhrc.model.objectspec``: links, length, width,
markers, orientations, circular, anchored, limits, max_fold, base), and optionally the
scenario's physical keys ``table``, ``obstacles`` and ``ignore_collisions``
(``planhrc.model.geometry_spec``)::

    links: 5
    orientations: 8           # |O|, or a list of angles
    length: 0.155
    width: 0.03
    table: [[-0.5, -0.4], [0.5, -0.4], [0.5, 0.4], [-0.5, 0.4]]   # optional outline, metres
    obstacles: [{name: box, points: [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2]]}]  # optional polygons
    ignore_collisions: false  # true: the paper's abstract model (no geometry)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from planhrc.errors import InvalidValueError, deprecations_held, shorten
from planhrc.files import read_input_text
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.geometry import Geometry
from planhrc.model.geometry_spec import GEOMETRY_KEYS, geometry_of
from planhrc.model.objectspec import OBJECT_KEYS, OBJECT_SCHEMA, base_of, object_of
from planhrc.yamlinput import YAMLInputError, check_numbers, load_yaml, schema_problem

KEYS = (*OBJECT_KEYS, *(k for k in GEOMETRY_KEYS if k not in OBJECT_KEYS))

#: The file's JSON schema: the object section's, and the physical keys (``geometry_of`` checks
#: those, with the same messages as for a scenario file).
SCHEMA: dict[str, Any] = {
    **OBJECT_SCHEMA,
    "properties": {**OBJECT_SCHEMA["properties"], **{k: {} for k in GEOMETRY_KEYS}},
}


def load_object(path: Path) -> ArticulatedObject:
    """Read an object description from a ``.yaml``/``.yml`` or ``.json`` file."""
    return load_object_geometry(path)[0]


def load_object_geometry(path: Path) -> tuple[ArticulatedObject, Geometry | None]:
    """An object file's object and its physical model (None with ``ignore_collisions: true``);
    deprecation warnings only for a file that is otherwise valid."""
    with deprecations_held():
        return _load(path)


def _load(path: Path) -> tuple[ArticulatedObject, Geometry | None]:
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
        raise InvalidValueError(f"{path}: the object file must be a mapping of {', '.join(KEYS)}")
    problem = schema_problem(SCHEMA, data)
    if problem is not None:
        raise InvalidValueError(f"{path}: {problem}")
    obj = _object(data, str(path))
    try:
        return obj, geometry_of(data, obj, base_of(data) or (0.0, 0.0))
    except InvalidValueError as exc:
        raise InvalidValueError(f"{path}: {exc}") from None


def object_from_dict(data: dict[str, Any]) -> ArticulatedObject:
    """Build the object a description mapping describes (see the module docstring)."""
    return _object(data, "")


def _object(data: dict[str, Any], src: str) -> ArticulatedObject:
    """The object of the file's object keys; the physical keys are left to ``geometry_of``."""
    unknown = sorted(str(k) for k in data if k not in KEYS)
    if unknown:
        where = f"{src}: " if src else ""
        raise InvalidValueError(f"{where}{unknown[0]}: unknown key; valid keys: {', '.join(KEYS)}")
    return object_of({k: v for k, v in data.items() if k in OBJECT_KEYS}, src)
