"""Named example problems with known optimal plan lengths, shared by the test modules."""

from __future__ import annotations

from dataclasses import dataclass

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.model.task import Formulation, PlanningTask


@dataclass(frozen=True)
class Example:
    """A task and its optimal number of steps."""

    name: str
    task: PlanningTask
    optimal: int | None  # None: unsolvable


def make_task(
    n,
    m,
    init,
    goal,
    frame=Frame.RELATIVE,
    formulation=Formulation.RELATIVE,
    upstream=False,
    anchored=False,
    limits=None,
    name="example",
):
    """A task on a uniform chain from degrees (``*`` for don't care in the goal)."""
    obj = ArticulatedObject.chain(n, OrientationSet.uniform(m), anchored=anchored, limits=limits)
    return PlanningTask(
        obj,
        Configuration.from_angles(obj, frame, init),
        Goal.from_angles(obj, frame, goal),
        formulation,
        MotionModel.for_object(obj, upstream=upstream),
        name=name,
    )


EXAMPLES = [
    # The paper's 3-4 problem (Figure 14 style): two joints, one step each.
    Example("paper-3-4", make_task(3, 4, [0, 270, 180], [0, 0, 90]), 2),
    Example(
        "paper-3-4-absolute",
        make_task(3, 4, [0, 270, 180], [0, 0, 90], formulation=Formulation.ABSOLUTE),
        2,
    ),
    # The wooden object of the demo: five links, eight orientations.
    Example("wooden-5-8", make_task(5, 8, [0, 45, 315, 90, 0], [0, 0, 90, 270, 45]), 1 + 3 + 4 + 1),
    # The base must turn: impossible downstream-only for a free object, 2 steps upstream.
    Example("base-turn-free", make_task(3, 4, [0, 0, 0], [90, 0, 0]), None),
    Example("base-turn-upstream", make_task(3, 4, [0, 0, 0], [90, 0, 0], upstream=True), 2),
    Example("base-turn-anchored", make_task(3, 4, [0, 0, 0], [90, 0, 0], anchored=True), 1),
    # One upstream step does what two downstream steps do (anchored: θr_1 +1, θr_3 −1).
    Example(
        "upstream-saves", make_task(3, 4, [0, 0, 90], [90, 0, 0], upstream=True, anchored=True), 1
    ),
    # Bounded joint: j2 in [-90, 90] goes 90 → 0 → 270 (the short way, 90 → 180 → 270, is out of range).
    Example(
        "bounded-long-way",
        make_task(2, 4, [0, 90], [0, 270], limits=[None, JointLimits.parse("-90:90")]),
        2,
    ),
    # Partial absolute goal: only the tip's absolute angle matters.
    Example(
        "absolute-partial",
        make_task(
            3, 4, [0, 0, 0], ["*", "*", 180], frame=Frame.ABSOLUTE, formulation=Formulation.ABSOLUTE
        ),
        2,
    ),
]
