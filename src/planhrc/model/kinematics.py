"""Forward kinematics: joint and link-corner positions on the table (docs/spec.md §1.6)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from planhrc.model.configuration import Configuration
from planhrc.model.pose import ObjectPose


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
    pose = ObjectPose.of(config, base)
    pts = pose.joints()
    out = []
    for k, (link, theta) in enumerate(zip(config.object.links, pose.angles, strict=True)):
        (x, y), (ex, ey) = pts[k], pts[k + 1]
        t = math.radians(theta)
        hx, hy = -math.sin(t) * link.width / 2, math.cos(t) * link.width / 2
        corners = ((x + hx, y + hy), (ex + hx, ey + hy), (ex - hx, ey - hy), (x - hx, y - hy))
        out.append(LinkPose((x, y), (ex, ey), theta, corners))
    return out


def joint_positions(
    config: Configuration, base: tuple[float, float] = (0.0, 0.0)
) -> list[tuple[float, float]]:
    """Positions of j1..jn and of the far end of ln (n+1 points)."""
    poses = forward_kinematics(config, base)
    return [p.start for p in poses] + [poses[-1].end]
