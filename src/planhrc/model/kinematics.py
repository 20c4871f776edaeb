"""Forward kinematics: joint and link-corner positions on the table (SPEC §1)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from planhrc.model.configuration import Configuration


@dataclass(frozen=True)
class LinkPose:
    """A link on the table: its joint end, far end, angle (degrees) and four corners."""

    start: tuple[float, float]
    end: tuple[float, float]
    angle: float
    corners: tuple[tuple[float, float], ...]


def forward_kinematics(
    config: Configuration, base: tuple[float, float] = (0.0, 0.0)
) -> list[LinkPose]:
    """Poses of l1..ln from the position of j1 and the absolute angles θa."""
    poses = []
    x, y = base
    for link, theta in zip(config.object.links, config.absolute_degrees(), strict=True):
        t = math.radians(theta)
        ux, uy = math.cos(t), math.sin(t)
        ex, ey = x + link.length * ux, y + link.length * uy
        hx, hy = -uy * link.width / 2, ux * link.width / 2
        corners = ((x + hx, y + hy), (ex + hx, ey + hy), (ex - hx, ey - hy), (x - hx, y - hy))
        poses.append(LinkPose((x, y), (ex, ey), theta, corners))
        x, y = ex, ey
    return poses


def joint_positions(
    config: Configuration, base: tuple[float, float] = (0.0, 0.0)
) -> list[tuple[float, float]]:
    """Positions of j1..jn and of the far end of ln (n+1 points)."""
    poses = forward_kinematics(config, base)
    return [p.start for p in poses] + [poses[-1].end]
