"""The pure-Python contact tests (model/scalar.py) give numpy's verdicts (model/geometry.py).

Random objects (any number of links, their own lengths and widths, anchored or not), geometries
(fold limits, tolerance, base, obstacles, a table), states on O's grid or anywhere, and motions by
any angle: the two implementations must report the same contact — none, or the same kind, links,
region and detail, the contact angle within ``ANGLE_TOL`` degrees. Against shapely, both run in
tests/test_feasibility.py (``IMPLEMENTATIONS``).
"""

from __future__ import annotations

import dataclasses
import math

from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from planhrc.model.articulated import ArticulatedObject, Link
from planhrc.model.contacts import SCALAR_WORK_WARM, contact_tests
from planhrc.model.geometry import Contact, Feasibility, Geometry, Region
from planhrc.model.orientations import OrientationSet
from planhrc.model.scalar import ScalarFeasibility, turned
from planhrc.planning.exact import plan_exact
from planhrc.planning.feasible import check_plan, plan_feasible
from planhrc.planning.feasible.walk import pose

from .strategies import configurations, objects, tasks

#: Degrees: numpy's arctan2 and the math module's differ in the last bits.
ANGLE_TOL = 1e-7


@st.composite
def sized(draw: st.DrawFn, max_links: int = 9) -> ArticulatedObject:
    """An object of ``objects()`` whose links have their own lengths and widths."""
    obj = draw(objects(min_links=1, max_links=max_links, max_orient=12))
    links = tuple(
        Link(draw(st.floats(0.04, 0.3)), draw(st.floats(0.005, 0.08)), marker_id=k)
        for k in range(obj.n)
    )
    return dataclasses.replace(obj, links=links)


def _polygon(draw: st.DrawFn, name: str, half: float) -> Region:
    """A rectangle or a triangle within ``half`` of the origin."""
    x0, y0 = draw(st.floats(-half, half)), draw(st.floats(-half, half))
    w, h = draw(st.floats(0.02, half)), draw(st.floats(0.02, half))
    if draw(st.booleans()):
        return Region.rectangle(name, x0, y0, x0 + w, y0 + h)
    return Region(name, ((x0, y0), (x0 + w, y0), (x0 + draw(st.floats(0, w)), y0 + h)))


@st.composite
def geometries(draw: st.DrawFn, obj: ArticulatedObject) -> Geometry:
    """Fold limits maybe, any tolerance and base, up to two obstacles, maybe a table."""
    folds: tuple[float | None, ...] = ()
    if draw(st.booleans()):
        first = 0 if obj.anchored else 1
        folds = tuple(
            None if k < first or draw(st.booleans()) else draw(st.floats(0, 179.9))
            for k in range(obj.n)
        )
    base = (draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3)))
    obstacles = tuple(_polygon(draw, f"ob{i}", 0.8) for i in range(draw(st.integers(0, 2))))
    table = None
    if draw(st.booleans()):
        half = draw(st.floats(0.3, 2.0))
        table = Region.rectangle("table", -half, -half, half, half)
    tolerance = draw(st.sampled_from([0.0, 0.001, 0.004]))
    return Geometry(base, folds, table, obstacles, tolerance)


@st.composite
def states(draw: st.DrawFn, obj: ArticulatedObject) -> list[float]:
    """Absolute angles: a configuration on O's grid, or any angles."""
    if draw(st.booleans()):
        return list(draw(configurations(obj)).absolute_degrees())
    return [draw(st.floats(0, 360, exclude_max=True)) for _ in range(obj.n)]


def _same(mine: Contact | None, theirs: Contact | None) -> bool:
    if mine is None or theirs is None:
        return mine is theirs
    key = ("kind", "first", "second", "region", "detail")
    if any(getattr(mine, k) != getattr(theirs, k) for k in key):
        return False
    if mine.at_deg is None or theirs.at_deg is None:
        return mine.at_deg is theirs.at_deg
    return abs(mine.at_deg - theirs.at_deg) <= ANGLE_TOL


@given(st.data())
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_states_and_motions_agree_with_numpy(data: st.DataObject) -> None:
    obj = data.draw(sized())
    geo = data.draw(geometries(obj))
    angles = data.draw(states(obj))
    mine, theirs = ScalarFeasibility(obj, geo), Feasibility(obj, geo)
    assert mine.fold_limits == theirs.fold_limits
    s, t = mine.state_contact(angles, geo.base), theirs.state_contact(angles, geo.base)
    assert s == t, (s, t)
    event(f"state: {'clear' if t is None else t.kind.value}")
    joint = data.draw(st.integers(1, obj.n))
    upstream = joint >= 2 and not obj.anchored and data.draw(st.booleans())
    if data.draw(st.booleans()):  # a whole number of O's steps, as plans turn
        step = 360.0 / obj.orientations.size
        degrees = data.draw(st.sampled_from([-3, -2, -1, 1, 2, 3])) * step
    else:
        degrees = data.draw(st.floats(1e-3, 359)) * data.draw(st.sampled_from([-1, 1]))
    for check_start in (True, False):
        s = mine.motion_contact(angles, geo.base, joint, degrees, upstream, check_start)
        t = theirs.motion_contact(angles, geo.base, joint, degrees, upstream, check_start)
        assert _same(s, t), (joint, degrees, upstream, check_start, s, t)
        event(f"motion: {'clear' if t is None else t.kind.value}")
    a, b = turned(obj, angles, geo.base, joint, degrees, upstream)
    na, nb = theirs.rotated(angles, geo.base, joint, degrees, upstream)
    assert all(math.isclose(x, float(y), abs_tol=1e-9) for x, y in zip(a, na, strict=True))
    assert all(math.isclose(x, float(y), abs_tol=1e-12) for x, y in zip(b, nb, strict=True))


@given(st.data())
@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
def test_plan_checks_agree_with_numpy(data: st.DataObject) -> None:
    """The walk of a plan (the collision-ignoring optimum of a random task) gives the same first
    infeasible step and contact with either tests, in any geometry."""
    task = data.draw(tasks(min_links=2, max_links=10, max_orient=12))
    assume(not (task.object.anchored and task.moves.has_upstream))
    geo = data.draw(geometries(task.object))
    plan = plan_exact(task).plan
    assume(plan is not None)
    assert plan is not None
    mine = check_plan(ScalarFeasibility(task.object, geo), task.initial, plan)
    theirs = check_plan(Feasibility(task.object, geo), task.initial, plan)
    if mine is None or theirs is None:
        assert mine is theirs, (mine, theirs)
    else:
        assert mine.index == theirs.index and _same(mine.contact, theirs.contact), (mine, theirs)


@given(st.data())
@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
def test_the_planner_answers_alike_whichever_tests_check_the_optimum(data: st.DataObject) -> None:
    """plan_feasible with the tests contact_tests chooses (pure Python here) and with numpy's
    ends the same way: the status, the plan, the contact and the bounds."""
    task = data.draw(tasks(min_links=2, max_links=5, max_orient=6))
    assume(not (task.object.anchored and task.moves.has_upstream))
    task = dataclasses.replace(task, geometry=data.draw(geometries(task.object)))
    chosen = plan_feasible(task, None, timeout_s=30)
    numpy = plan_feasible(task, Feasibility(task.object, task.geometry), timeout_s=30)
    assert (chosen.status, chosen.plan, chosen.lower_bound) == (
        numpy.status,
        numpy.plan,
        numpy.lower_bound,
    )
    assert (chosen.relaxed_length, chosen.relaxed_feasible) == (
        numpy.relaxed_length,
        numpy.relaxed_feasible,
    )
    assert _same(chosen.contact, numpy.contact)


def test_the_choice_follows_the_size_of_the_check() -> None:
    """Numpy is loaded in this process, so only the per-call cost counts (SCALAR_WORK_WARM)."""
    o = OrientationSet.uniform(12)
    small = ArticulatedObject.chain(20, o)
    assert isinstance(contact_tests(small, Geometry(), 19), ScalarFeasibility)
    n = 60
    large = ArticulatedObject.chain(n, o)
    motions = SCALAR_WORK_WARM // n  # links × (motions + 1) just over the limit
    assert isinstance(contact_tests(large, None, motions), Feasibility)
    assert isinstance(contact_tests(large, None, motions - 1), ScalarFeasibility)


def test_a_zigzag_of_twenty_links_is_feasible_in_both() -> None:
    """The task of benchmarks/cli_process.py: every motion of its optimum is clear."""
    obj = ArticulatedObject.chain(20, OrientationSet.uniform(12))
    rel = tuple([0] + [1 if k % 2 else 11 for k in range(1, 20)])
    angles = pose([float(a) for a in obj.orientations.angles], rel)
    for tests in (ScalarFeasibility(obj), Feasibility(obj)):
        assert tests.state_contact(angles, (0.0, 0.0)) is None
