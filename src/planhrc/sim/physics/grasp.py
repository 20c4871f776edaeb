"""Where the grippers take the links: a point along each grasped link whose fingers, open on the
way down and closed during the turn, meet no other link and keep the two grippers apart.

Plain geometry on the perceived pose (the robot grasps where it saw the links), with the
separating-axis test of ``planhrc.model.scalar``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from planhrc.model.pose import ObjectPose
from planhrc.model.scalar import Point, Polygon, ScalarFeasibility, convex_overlap

#: Where along a grasped link the fingers may close: the distance from the turned joint, as a
#: fraction of the link's length, in the order tried (far enough to leave the joint free).
FRACTIONS = (0.6, 0.7, 0.5, 0.8, 0.4, 0.3)
#: Half sizes of the fingers' footprint on the table (m): across the link when open (60 mm
#: between the pads plus the fingers) and closed on it, along the link.
OPEN_HALF, CLOSED_HALF, ALONG_HALF = 0.046, 0.031, 0.008
#: The grippers keep at least this far apart (m).
GRIPPER_GAP = 0.03
#: Links are tested shrunk by this much per side (touching is not contact).
_SHRINK = 0.001


@dataclass(frozen=True)
class GraspSite:
    """A grasp on link ``link`` at ``point`` (table m); the fingers close along ``closing``
    (degrees, across the link); ``fraction`` is the distance from the joint in link lengths."""

    link: int
    point: Point
    closing: float
    fraction: float


def footprint(site: GraspSite, half_across: float, margin: float = 0.0) -> Polygon:
    """The rectangle the fingers cover on the table."""
    t = math.radians(site.closing)
    ux, uy = math.cos(t), math.sin(t)  # across the link
    vx, vy = -uy, ux  # along it
    a, b = half_across + margin, ALONG_HALF + margin
    x, y = site.point
    return [
        (x + ux * a + vx * b, y + uy * a + vy * b),
        (x - ux * a + vx * b, y - uy * a + vy * b),
        (x - ux * a - vx * b, y - uy * a - vy * b),
        (x + ux * a - vx * b, y + uy * a - vy * b),
    ]


def site_on(pose: ObjectPose, link: int, joint: int, fraction: float) -> GraspSite:
    """The grasp on ``link`` at ``fraction`` of its length from joint ``joint`` (one of its ends)."""
    joints = pose.joints()
    start, end = joints[link - 1], joints[link]
    near, far = (start, end) if link == joint else (end, start)
    x = near[0] + (far[0] - near[0]) * fraction
    y = near[1] + (far[1] - near[1]) * fraction
    return GraspSite(link, (x, y), (pose.angles[link - 1] + 90.0) % 360.0, fraction)


@dataclass(frozen=True)
class GraspChoice:
    """The two grasps of a motion (``hold`` None when l0, the fixture, is held) and what is
    still in the way (empty when the fingers meet nothing)."""

    hold: GraspSite | None
    move: GraspSite
    problems: tuple[str, ...]


def grasp_choices(
    pose: ObjectPose, held: int, moving: int, joint: int, turn_deg: float
) -> list[GraspChoice]:
    """Every pair of grasp points, those whose fingers clear the other links on the way down and
    during the turn first (in the order of ``FRACTIONS``), then by fewest problems."""
    obj = pose.object
    rects = ScalarFeasibility(obj).corners(pose.angles, pose.base, _SHRINK)
    upstream = moving < held
    moving_side = set(range(1, joint)) if upstream else set(range(joint, obj.n + 1))
    static = [k for k in range(1, obj.n + 1) if k not in moving_side]
    out = []
    holds = FRACTIONS if held >= 1 else (None,)
    for hf, mf in itertools.product(holds, FRACTIONS):
        hold = site_on(pose, held, joint, hf) if hf is not None else None
        move = site_on(pose, moving, joint, mf)
        problems = _problems(pose, rects, hold, move, joint, turn_deg, static)
        out.append(GraspChoice(hold, move, tuple(problems)))
    return sorted(out, key=lambda c: len(c.problems))


def to_try(choices: list[GraspChoice], n: int) -> list[GraspChoice]:
    """The ``n`` choices a plan tries: the first half in ``grasp_choices``' order, then those
    whose grippers lie farthest apart (the arms' wrists meet over adjacent links when both
    grasps sit near the joint between them: soak episodes refused three times over "the arms
    would come within 1.5 cm of each other" never tried the far ends)."""
    first = choices[: n // 2]
    rest = sorted(choices[n // 2 :], key=lambda c: (len(c.problems), -_apart(c)))
    return first + rest[: n - len(first)]


def _apart(choice: GraspChoice) -> float:
    if choice.hold is None:
        return 0.0
    return math.dist(choice.hold.point, choice.move.point)


def _problems(
    pose: ObjectPose,
    rects: list[tuple[Point, Point, Point, Point]],
    hold: GraspSite | None,
    move: GraspSite,
    joint: int,
    turn_deg: float,
    static: list[int],
) -> list[str]:
    out = []
    for site in (s for s in (hold, move) if s is not None):
        wide = footprint(site, OPEN_HALF)
        for k, rect in enumerate(rects, start=1):
            if k != site.link and convex_overlap(wide, rect):
                out.append(f"the open fingers on l{site.link} would land on l{k}")
    hold_zone = footprint(hold, CLOSED_HALF, GRIPPER_GAP / 2) if hold is not None else None
    pivot = pose.joints()[joint - 1]
    steps = max(1, math.ceil(abs(turn_deg) / 10.0))
    for i in range(steps + 1):
        site = _turned(move, pivot, turn_deg * i / steps)
        fingers = footprint(site, CLOSED_HALF, GRIPPER_GAP / 2 if i == 0 else 0.0)
        for k in static:
            if k != move.link and convex_overlap(fingers, rects[k - 1]):
                out.append(f"the fingers on l{move.link} would sweep into l{k}")
                break
        if hold_zone is not None and convex_overlap(
            footprint(site, CLOSED_HALF, GRIPPER_GAP / 2), hold_zone
        ):
            out.append("the two grippers would meet")
    return out


def _turned(site: GraspSite, pivot: Point, degrees: float) -> GraspSite:
    t = math.radians(degrees)
    dx, dy = site.point[0] - pivot[0], site.point[1] - pivot[1]
    c, s = math.cos(t), math.sin(t)
    point = (pivot[0] + dx * c - dy * s, pivot[1] + dx * s + dy * c)
    return GraspSite(site.link, point, site.closing + degrees, site.fraction)
