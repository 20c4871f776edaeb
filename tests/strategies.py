"""Hypothesis strategies: random objects, configurations and tasks over every option."""

from __future__ import annotations

from hypothesis import strategies as st

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.model.task import Formulation, PlanningTask


@st.composite
def objects(
    draw: st.DrawFn, min_links: int = 3, max_links: int = 20, max_orient: int = 12
) -> ArticulatedObject:
    """A chain with uniform O, maybe anchored, maybe with joint limits."""
    n = draw(st.integers(min_links, max_links))
    m = draw(st.integers(3, max_orient))
    o = OrientationSet.uniform(m)
    anchored = draw(st.booleans())
    limits: list[JointLimits | None] = [None] * n
    if draw(st.booleans()):
        for k in range(0 if anchored else 1, n):
            if draw(st.integers(0, 2)) == 0:
                lo = draw(st.integers(0, m - 1))
                length = draw(st.integers(2, m - 1))
                limits[k] = JointLimits(o.angle(lo), o.angle((lo + length - 1) % m))
    return ArticulatedObject.chain(n, o, anchored=anchored, limits=limits)


@st.composite
def configurations(draw: st.DrawFn, obj: ArticulatedObject) -> Configuration:
    """A relative configuration within every joint's range."""
    return Configuration(
        obj, Frame.RELATIVE, tuple(draw(st.sampled_from(r.positions)) for r in obj.ranges)
    )


@st.composite
def tasks(
    draw: st.DrawFn, min_links: int = 3, max_links: int = 20, max_orient: int = 12
) -> PlanningTask:
    """A task over every option: formulation, upstream, anchoring, limits, partial goals."""
    obj = draw(objects(min_links, max_links, max_orient))
    formulation = draw(st.sampled_from(list(Formulation)))
    upstream = draw(st.booleans())
    init = draw(configurations(obj))
    target = draw(configurations(obj))
    frame = formulation.frame
    goal_values = list(target.to(frame).indices)
    partial = draw(st.booleans())
    if partial:
        keep = draw(st.lists(st.booleans(), min_size=obj.n, max_size=obj.n))
        if not any(keep):
            keep[-1] = True
        goal_values = [v if k else None for v, k in zip(goal_values, keep, strict=True)]
    if draw(st.booleans()):
        init = init.to(Frame.ABSOLUTE)
    return PlanningTask(
        obj,
        init,
        Goal(obj, frame, tuple(goal_values)),
        formulation,
        MotionModel.for_object(obj, upstream=upstream),
    )
