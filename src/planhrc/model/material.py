"""What the links are made of, for the physics world: thickness, density, joint and table friction.

The object description's optional ``physics:`` section (metres, kg/m³, N·m, N·m·s/rad)::

    physics:
      thickness: 0.02        # link height on the table
      density: 600           # wood (pine to beech: 500-700)
      joint_friction: 0.25   # dry friction torque of every joint jk, k >= 2 (and j1 if anchored)
      joint_damping: 0.01    # viscous torque per rad/s of every joint
      table_friction: 0.4    # sliding friction coefficient of a link on the table (wood on laminate)

The kinematic world ignores it; the physics world (``planhrc.sim.physics``) builds the links from
it. The defaults are the paper's wooden object: 15.5 x 3 x 2 cm links of about 56 g whose joints
turn stiffly enough to carry the links beyond them across the table (docs/physics.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from planhrc.errors import InvalidValueError

_BIG = 1e6

#: The JSON schema of the section (each number's range is checked again by ``physics_of``).
PHYSICS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        k: {"type": "number", "minimum": -_BIG, "maximum": _BIG}
        for k in ("thickness", "density", "joint_friction", "joint_damping", "table_friction")
    },
    "description": "a mapping of thickness, density, joint_friction, joint_damping, table_friction",
}


@dataclass(frozen=True)
class ObjectPhysics:
    """The links' make: thickness (m), density (kg/m³), joint friction (N·m) and damping
    (N·m·s/rad), and the links' sliding friction coefficient on the table."""

    thickness: float = 0.02
    density: float = 600.0
    joint_friction: float = 0.25
    joint_damping: float = 0.01
    table_friction: float = 0.4

    def __post_init__(self) -> None:
        for name, low, strict, unit in (
            ("thickness", 0.002, False, "metres, at least 0.002 (2 mm)"),
            ("density", 0.0, True, "kg/m³, above 0"),
            ("joint_friction", 0.0, False, "N·m, 0 or more"),
            ("joint_damping", 0.0, False, "N·m·s/rad, 0 or more"),
            ("table_friction", 0.0, False, "a coefficient, 0 or more"),
        ):
            v = getattr(self, name)
            bad = v <= low if strict else v < low
            if bad or v > _BIG or v != v:
                raise InvalidValueError(f"physics.{name}: {unit}, got {v!r}")
        if self.thickness > 0.1:
            raise InvalidValueError(
                f"physics.thickness: at most 0.1 m (a gripper closes on the link's sides), "
                f"got {self.thickness!r}"
            )

    def link_mass(self, length: float, width: float) -> float:
        """The mass of a link of this make (kg)."""
        return self.density * length * width * self.thickness

    def as_dict(self) -> dict[str, float]:
        """JSON-able, every field."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}


#: The paper's wooden object.
WOOD = ObjectPhysics()


def physics_of(spec: Any, where: str = "physics") -> ObjectPhysics:
    """The ``physics:`` section as a value; an unknown key or a bad number names the field."""
    if spec is None:
        return WOOD
    if not isinstance(spec, Mapping):
        raise InvalidValueError(
            f"{where}: a mapping of {', '.join(f.name for f in fields(ObjectPhysics))}, got {spec!r}"
        )
    names = [f.name for f in fields(ObjectPhysics)]
    for k, v in spec.items():
        if k not in names:
            raise InvalidValueError(f"{where}.{k}: unknown key; valid keys: {', '.join(names)}")
        if not isinstance(v, int | float) or isinstance(v, bool):
            raise InvalidValueError(f"{where}.{k}: a number, got {v!r}")
    try:
        return ObjectPhysics(**{k: float(v) for k, v in spec.items()})
    except InvalidValueError as exc:  # "physics.thickness: ..." named where it was read
        raise InvalidValueError(str(exc).replace("physics", where, 1)) from None
