"""The object description: one schema for a scenario's ``object:`` section and an object file.

Keys (metres and degrees)::

    links: 5                  # a count, or a list of {length, width, marker}
    length: 0.155             # default of every link (the paper's wooden object)
    width: 0.03
    markers: [0, 1, 2, 3, 4]  # optional, with a count: marker id of l1..ln (default k−1)
    orientations: 8           # |O| (uniform, resolution 360/|O|), or a list of angles [30, 45]
    circular: true            # only with a list (default: a full ring when the list is one)
    anchored: false           # a fixture holds l1's free end (docs/spec.md §1.1)
    limits: {j2: "-90:90"}    # optional joint limits, LO:HI in degrees
    max_fold: 120             # optional (docs/spec.md §8.2): |θr_k| limit, or {j3: 90}
    base: [-0.39, 0.0]        # optional: where j1 lies (default: the object centred on 0, 0)
    physics: {thickness: 0.02, density: 600, joint_friction: 0.1}   # optional: the physics
                              # world's make of the links (``planhrc.model.material``)

Old forms still read, each with a one-line :class:`DeprecatedInputWarning` naming the new one:
``angles: [...]`` (the scenario files' list of O) is ``orientations: [...]``; a joint named
``2`` or ``J2`` in ``limits`` is ``j2``.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from planhrc.errors import DeprecatedInputWarning, InvalidValueError
from planhrc.model.articulated import DEFAULT_LENGTH, DEFAULT_WIDTH, ArticulatedObject, Link
from planhrc.model.geometry_spec import MAX_FOLD_SCHEMA
from planhrc.model.material import PHYSICS_SCHEMA, ObjectPhysics, physics_of
from planhrc.model.orientations import JointLimits, OrientationSet

_BIG = 1e6
_POS: dict[str, Any] = {"type": "number", "exclusiveMinimum": 0, "maximum": _BIG}
_NUM: dict[str, Any] = {"type": "number", "minimum": -_BIG, "maximum": _BIG}
_MARKER: dict[str, Any] = {"type": "integer", "minimum": 0, "maximum": 100_000}
_ANGLES: dict[str, Any] = {
    "type": "array",
    "items": {"type": ["number", "string"], "maxLength": 64},
    "minItems": 1,
    "maxItems": 360,
}
_LINK: dict[str, Any] = {
    "type": "object",
    "additionalProperties": False,
    "properties": {"length": _POS, "width": _POS, "marker": _MARKER},
    "description": "a mapping of length, width, marker",
}

#: The JSON schema of the description (the ``object:`` section of a scenario file).
OBJECT_SCHEMA: dict[str, Any] = {
    "type": "object",
    "additionalProperties": False,
    "required": ["links"],
    "properties": {
        "links": {
            "type": ["integer", "array"],
            "minimum": 1,
            "maximum": 64,
            "items": _LINK,
            "minItems": 1,
            "maxItems": 64,
            "description": "a count of links 1..64, or a list of {length, width, marker}",
        },
        "length": _POS,
        "width": _POS,
        "markers": {"type": "array", "items": _MARKER, "minItems": 1, "maxItems": 64},
        "orientations": {
            **_ANGLES,
            "type": ["integer", "array"],
            "minimum": 3,
            "maximum": 360,
            "description": "|O|, an integer 3..360, or a list of angles such as [0, 45, 90]",
        },
        "angles": _ANGLES,  # the old form of a list of orientations
        "circular": {"type": "boolean"},
        "anchored": {"type": "boolean"},
        "limits": {
            "type": "object",
            "additionalProperties": {"type": "string", "maxLength": 64},
            "description": 'a mapping of joints to LO:HI degrees, e.g. {j2: "-90:90"}',
        },
        "max_fold": MAX_FOLD_SCHEMA,
        "base": {"type": "array", "items": _NUM, "minItems": 2, "maxItems": 2},
        "physics": PHYSICS_SCHEMA,
    },
}

#: The keys of the description.
OBJECT_KEYS = tuple(OBJECT_SCHEMA["properties"])

_JOINT = re.compile(r"^j([0-9]+)$")
_OLD_JOINT = re.compile(r"^[jJ]?([0-9]+)$")


def object_of(spec: Mapping[str, Any], src: str = "", section: str = "") -> ArticulatedObject:
    """The object a description describes (checked against :data:`OBJECT_SCHEMA` or not: every
    key is checked here too). Messages name ``src: section.key`` (``s.yaml: object.links``)."""
    where = _Where(src, section)
    unknown = sorted(str(k) for k in spec if k not in OBJECT_KEYS)
    if unknown:
        raise InvalidValueError(
            f"{where.at(unknown[0])}: unknown key; valid keys: {', '.join(OBJECT_KEYS)}"
        )
    length = _positive(spec, "length", DEFAULT_LENGTH, where)
    width = _positive(spec, "width", DEFAULT_WIDTH, where)
    links = _links(spec, length, width, where)
    orientations = _orientations(spec, where)
    anchored = spec.get("anchored", False)
    if not isinstance(anchored, bool):
        raise InvalidValueError(f"{where.at('anchored')}: true or false, got {anchored!r}")
    limits = _limits(spec.get("limits"), len(links), where)
    return ArticulatedObject(links, orientations, anchored, limits)


def base_of(
    spec: Mapping[str, Any], src: str = "", section: str = ""
) -> tuple[float, float] | None:
    """The description's ``base`` (where j1 lies), or None for the default."""
    where = _Where(src, section)
    base = spec.get("base")
    if base is None:
        return None
    ok = isinstance(base, list | tuple) and len(base) == 2
    if not ok or not all(_is_number(v) for v in base):
        raise InvalidValueError(f"{where.at('base')}: [x, y] in metres, got {base!r}")
    return (float(base[0]), float(base[1]))


def material_of(spec: Mapping[str, Any], src: str = "", section: str = "") -> ObjectPhysics:
    """The description's ``physics`` section (the links' make), or the wooden default."""
    return physics_of(spec.get("physics"), _Where(src, section).at("physics"))


@dataclass(frozen=True)
class _Where:
    """Where a description was read: the file and the section, for messages."""

    src: str
    section: str

    def at(self, key: str) -> str:
        """``s.yaml: object.links``, ``obj.yaml: links`` or ``links``."""
        path = f"{self.section}.{key}" if self.section else key
        return f"{self.src}: {path}" if self.src else path


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _positive(spec: Mapping[str, Any], key: str, default: float, where: _Where) -> float:
    v = spec.get(key, default)
    if not _is_number(v) or not 0 < v <= _BIG:
        raise InvalidValueError(f"{where.at(key)}: a positive number of metres, got {v!r}")
    return float(v)


def _links(spec: Mapping[str, Any], length: float, width: float, where: _Where) -> tuple[Link, ...]:
    if "links" not in spec:
        raise InvalidValueError(
            f"{where.at('links')}: missing; give a count or a list of {{length, width, marker}}"
        )
    n = spec["links"]
    markers = spec.get("markers")
    if isinstance(n, list) and n:
        if markers is not None:
            raise InvalidValueError(
                f"{where.at('markers')}: only with a count of links; give each link's marker "
                "in its entry of the list"
            )
        return tuple(_link(item, k, length, width, where) for k, item in enumerate(n))
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= 64:
        raise InvalidValueError(
            f"{where.at('links')}: a count 1..64 or a list of {{length, width, marker}}, got {n!r}"
        )
    ids = list(range(n)) if markers is None else markers
    if not isinstance(ids, list) or len(ids) != n or not all(_is_id(i) for i in ids):
        raise InvalidValueError(
            f"{where.at('markers')}: a list of {n} marker ids (integers >= 0), one per link"
        )
    return tuple(Link(length, width, int(i)) for i in ids)


def _is_id(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def _link(item: Any, k: int, length: float, width: float, where: _Where) -> Link:
    key = where.at(f"links[{k}]")
    inner = _Where("", key)
    if not isinstance(item, Mapping) or set(item) - {"length", "width", "marker"}:
        raise InvalidValueError(f"{key}: a mapping of length, width, marker, got {item!r}")
    marker = item.get("marker", k)
    if not _is_id(marker):
        raise InvalidValueError(f"{key}.marker: a marker id (an integer >= 0), got {marker!r}")
    return Link(
        _positive(item, "length", length, inner), _positive(item, "width", width, inner), marker
    )


def _orientations(spec: Mapping[str, Any], where: _Where) -> OrientationSet:
    if "angles" in spec:
        if "orientations" in spec:
            raise InvalidValueError(
                f"{where.at('angles')}: give only 'orientations' (a count or a list of angles)"
            )
        _deprecated(where, "angles", "angles: [...]", "orientations: [...] (the same list)")
        value = spec["angles"]
    elif "orientations" in spec:
        value = spec["orientations"]
    else:
        raise InvalidValueError(
            f"{where.at('orientations')}: missing; give |O| (3..360) or a list of angles"
        )
    circular = spec.get("circular")
    if circular is not None and not isinstance(circular, bool):
        raise InvalidValueError(f"{where.at('circular')}: true or false, got {circular!r}")
    if isinstance(value, int) and not isinstance(value, bool):
        if circular is not None:
            raise InvalidValueError(
                f"{where.at('circular')}: only with a list of orientations (|O| values of "
                "resolution 360/|O| always make a ring)"
            )
        if not 3 <= value <= 360:
            raise InvalidValueError(f"{where.at('orientations')}: |O| must be 3..360, got {value}")
        return OrientationSet.uniform(value)
    if isinstance(value, list) and value:
        try:
            return OrientationSet.from_angles(value, circular)
        except InvalidValueError as exc:
            raise InvalidValueError(f"{where.at('orientations')}: {exc}") from None
    raise InvalidValueError(
        f"{where.at('orientations')}: |O| (an integer 3..360) or a list of angles, got {value!r}"
    )


def _limits(spec: Any, n: int, where: _Where) -> tuple[JointLimits | None, ...]:
    if spec is None:
        return ()
    key = where.at("limits")
    if not isinstance(spec, Mapping):
        raise InvalidValueError(f"{key}: a mapping of joints to LO:HI, e.g. {{j2: '-90:90'}}")
    out: list[JointLimits | None] = [None] * n
    for joint, text in spec.items():
        name = str(joint)
        new, old = _JOINT.match(name), _OLD_JOINT.match(name)
        if old is None:
            raise InvalidValueError(f"{key}: {name!r} is not a joint jK, K in 1..{n}")
        k = int(old.group(1))
        if new is None:
            _deprecated(where, "limits", f"{name}: ...", f"j{k}: ...")
        if not 1 <= k <= n:
            raise InvalidValueError(f"{key}: joint j{k} is not in j1..j{n}")
        if not isinstance(text, str):
            raise InvalidValueError(f"{key}.j{k}: LO:HI in degrees as text, got {text!r}")
        try:
            out[k - 1] = JointLimits.parse(text)
        except InvalidValueError as exc:
            raise InvalidValueError(f"{key}.j{k}: {exc}") from None
    return tuple(out) if any(out) else ()


def _deprecated(where: _Where, key: str, old: str, new: str) -> None:
    """One line: the old form was read, and what to write instead."""
    warnings.warn(
        f"{where.at(key)}: the old form '{old}' is deprecated; write '{new}'",
        DeprecatedInputWarning,
        stacklevel=4,
    )
