"""Names of PDDL objects (links l0..ln, joints j0..jn, orientation constants named by angle) and of
the formulations' four actions."""

from __future__ import annotations

from fractions import Fraction

from planhrc.model.orientations import format_angle

#: The action schemas' names by (clockwise, upstream): the formulations' declarative description
#: (:mod:`planhrc.pddl.formulations`) names its schemas with them.
ACTIONS = {
    (True, False): "RotateClockwise",
    (False, False): "RotateAntiClockwise",
    (True, True): "RotateUpstreamClockwise",
    (False, True): "RotateUpstreamAntiClockwise",
}


def link_name(k: int) -> str:
    """``l3`` (l0 is the anchor link)."""
    return f"l{k}"


def joint_name(k: int) -> str:
    """``j3`` (j0 is the reference of bounded absolute problems)."""
    return f"j{k}"


def orientation_name(angle: Fraction) -> str:
    """``angle90``; fractional angles as ``angle22_5`` (PDDL names allow no dots)."""
    return "angle" + format_angle(angle).replace(".", "_")
