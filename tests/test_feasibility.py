"""Physical feasibility (docs/spec.md §8, issue 10): geometry, exact sweeps, the feasible planner.

Every verdict of the planner's own geometry is checked against the independent shapely checker in
``tests/physics.py``; optimality against a brute-force BFS over feasible configurations.
"""

from __future__ import annotations

import dataclasses
import json
import math
import random

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from planhrc.cli.main import main
from planhrc.errors import UnsupportedError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.geometry import ContactKind, Feasibility, Geometry, Region
from planhrc.model.orientations import OrientationSet
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import MotionModel, Rotation, replay
from planhrc.model.scalar import ScalarFeasibility
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.exact import plan_exact
from planhrc.planning.feasible import SearchStatus, check_plan, plan_feasible
from planhrc.planning.feasible.bound import Bound
from planhrc.planning.feasible.motion import MotionTest
from planhrc.planning.feasible.search import astar, prove, reverse_plan, reversed_task
from planhrc.planning.feasible.space import Space, rotations_of
from planhrc.planning.result import Status
from planhrc.planning.service import judge_physically, plan_and_validate

from . import physics
from .strategies import tasks

O8 = OrientationSet.uniform(8)
FIVE = ArticulatedObject.chain(5, O8)
DEMO_INIT = (0, 45, 315, 90, 0)
DEMO_GOAL = (0, 0, 90, 270, 45)


def _rel(obj: ArticulatedObject, angles: tuple[float, ...]) -> Configuration:
    return Configuration.from_angles(obj, Frame.RELATIVE, angles)


def _physical(task: PlanningTask, geometry: Geometry | None = None) -> PlanningTask:
    return dataclasses.replace(task, geometry=geometry or Geometry())


# --- states ------------------------------------------------------------------------------------
def test_the_issue_examples() -> None:
    feas = Feasibility(FIVE)
    crossed = feas.pose_contact(ObjectPose.of(_rel(FIVE, (0, 0, 90, 135, 0))))
    assert crossed is not None and crossed.kind is ContactKind.LINKS and 5 in crossed.links
    folded = feas.pose_contact(ObjectPose.of(_rel(FIVE, (0, 0, 90, 180, 0))))
    assert folded is not None and folded.kind is ContactKind.FOLD and folded.first == 4
    assert "flat back" in folded.describe()
    for ok in (DEMO_INIT, DEMO_GOAL, (0, 0, 0, 0, 0), (0, 90, 90, 0, 0)):
        assert feas.pose_contact(ObjectPose.of(_rel(FIVE, ok))) is None


def test_touching_within_the_tolerance_is_no_contact() -> None:
    # l1 and l3 of a U with l2 exactly one link width long lie side by side, edges touching.
    obj = ArticulatedObject(
        (
            dataclasses.replace(FIVE.links[0]),
            dataclasses.replace(FIVE.links[1], length=0.03),
            dataclasses.replace(FIVE.links[2]),
        ),
        OrientationSet.uniform(4),
    )
    u_turn = Configuration.from_angles(obj, Frame.RELATIVE, (0, 90, 90))
    assert Feasibility(obj).pose_contact(ObjectPose.of(u_turn)) is None
    tighter = dataclasses.replace(obj.links[1], length=0.028)  # 2 mm of overlap
    obj2 = ArticulatedObject((obj.links[0], tighter, obj.links[2]), obj.orientations)
    u2 = Configuration.from_angles(obj2, Frame.RELATIVE, (0, 90, 90))
    assert Feasibility(obj2).pose_contact(ObjectPose.of(u2)) is not None


def test_max_fold_and_obstacles_and_table() -> None:
    geo = Geometry(max_fold=(None, 90, 90, 90, 90))
    feas = Feasibility(FIVE, geo)
    c = feas.pose_contact(ObjectPose.of(_rel(FIVE, (0, 135, 0, 0, 0))))
    assert c is not None and c.kind is ContactKind.FOLD and "max_fold 90" in c.describe()
    box = Region.rectangle("box", 0.2, -0.05, 0.3, 0.05)
    hit = Feasibility(FIVE, Geometry(obstacles=(box,))).pose_contact(
        ObjectPose.of(_rel(FIVE, (0, 0, 0, 0, 0)))
    )
    assert hit is not None and hit.kind is ContactKind.OBSTACLE and hit.first == 2
    table = Region.rectangle("table", -0.1, -0.1, 0.5, 0.5)
    off = Feasibility(FIVE, Geometry(table=table)).pose_contact(
        ObjectPose.of(_rel(FIVE, (0, 0, 0, 0, 0)))
    )
    assert off is not None and off.kind is ContactKind.TABLE and off.first == 4


#: Both implementations of the contact tests: numpy's and the pure-Python one (model/scalar.py).
IMPLEMENTATIONS = st.sampled_from([Feasibility, ScalarFeasibility])


@given(
    n=st.integers(3, 7),
    m=st.integers(3, 12),
    seed=st.integers(0, 10**6),
    impl=IMPLEMENTATIONS,
)
@settings(max_examples=120, deadline=None)
def test_state_contacts_agree_with_shapely(
    n: int, m: int, seed: int, impl: type[Feasibility | ScalarFeasibility]
) -> None:
    rng = random.Random(seed)
    obj = ArticulatedObject.chain(n, OrientationSet.uniform(m))
    config = Configuration(obj, Frame.RELATIVE, (0, *(rng.randrange(m) for _ in range(n - 1))))
    mine = impl(obj).state_contact(config.absolute_degrees(), (0.0, 0.0))
    theirs = physics.state_ok(obj, physics.abs_degrees(config))
    assert (mine is None) == theirs, (config.describe(), mine)


# --- motions -----------------------------------------------------------------------------------
@given(
    n=st.integers(3, 6),
    m=st.sampled_from([4, 6, 8, 12]),
    seed=st.integers(0, 10**6),
    upstream=st.booleans(),
    impl=IMPLEMENTATIONS,
)
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_exact_sweep_never_misses_a_sampled_contact(
    n: int, m: int, seed: int, upstream: bool, impl: type[Feasibility | ScalarFeasibility]
) -> None:
    rng = random.Random(seed)
    obj = ArticulatedObject.chain(n, OrientationSet.uniform(m))
    config = Configuration(obj, Frame.RELATIVE, (0, *(rng.randrange(m) for _ in range(n - 1))))
    angles = physics.abs_degrees(config)
    assume(physics.state_ok(obj, angles))
    joint = rng.randrange(2, n + 1)
    steps = rng.randrange(1, 4)
    from planhrc.model.rotation import Direction, MovingSide

    rot = Rotation(
        joint,
        rng.choice(list(Direction)),
        MovingSide.UPSTREAM if upstream else MovingSide.DOWNSTREAM,
    )
    feas = impl(obj)
    degrees = rot.direction.sign * steps * 360.0 / m
    mine = feas.motion_contact(angles, (0.0, 0.0), joint, degrees, upstream)
    # The independent check, merged steps sampled every 0.25 degrees.
    cur, sampled_ok = config, True
    for _ in range(steps):
        sampled_ok = sampled_ok and physics.motion_ok(cur, rot, sample_deg=0.25)
        from planhrc.model.rotation import apply_rotation

        cur = apply_rotation(cur, rot)
    if not sampled_ok:
        assert mine is not None, f"{config.describe()} {rot.describe()} x{steps}"
    if mine is not None and mine.kind is ContactKind.LINKS and mine.at_deg is not None:
        # At the reported angle the two links touch (within numerical error).
        turned = ObjectPose(obj, (0.0, 0.0), tuple(angles)).rotated(
            joint, math.copysign(mine.at_deg, degrees), upstream=upstream
        )
        polys = physics.link_polygons(obj, turned.angles, turned.base)
        a, b = mine.links
        assert polys[a - 1].distance(polys[b - 1]) < 1e-6


def test_demo_plan_of_the_paper_model_passes_through_contacts() -> None:
    task = PlanningTask(FIVE, _rel(FIVE, DEMO_INIT), Goal.of(_rel(FIVE, DEMO_GOAL)))
    relaxed = plan_exact(task).plan
    assert relaxed is not None
    bad = check_plan(Feasibility(FIVE), task.initial, relaxed)
    assert bad is not None and bad.contact.kind is ContactKind.LINKS
    ok, why = physics.plan_ok(task.initial, relaxed)
    assert not ok, "the independent checker must see the same contact"
    found = plan_feasible(_physical(task), Feasibility(FIVE))
    assert found.status is SearchStatus.OPTIMAL and found.plan is not None
    assert len(found.plan) == len(relaxed) == 9
    ok, why = physics.plan_ok(task.initial, found.plan)
    assert ok, why


# --- the planner -------------------------------------------------------------------------------
@st.composite
def physical_tasks(draw: st.DrawFn, max_links: int, max_orient: int) -> PlanningTask:
    """Random tasks over every option whose start (and full goal) are feasible."""
    task = draw(tasks(min_links=2, max_links=max_links, max_orient=max_orient))
    assume(not (task.object.anchored and task.moves.has_upstream))
    start = task.initial.to(Frame.RELATIVE)
    assume(physics.state_ok(task.object, physics.abs_degrees(start)))
    if task.goal.is_full:
        g = Configuration(task.object, task.goal.frame, task.goal.full_indices())
        assume(physics.state_ok(task.object, physics.abs_degrees(g)))
    return _physical(task)


@given(physical_tasks(max_links=4, max_orient=6))
@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
def test_feasible_optimum_equals_breadth_first_search(task: PlanningTask) -> None:
    found = plan_feasible(task, Feasibility(task.object), timeout_s=30)
    best = physics.bfs_feasible_length(task)
    if found.plan is None:
        assert found.status is SearchStatus.UNSOLVABLE, found.reason
        assert best is None
        return
    assert found.status is SearchStatus.OPTIMAL
    ok, why = physics.plan_ok(task.initial, found.plan)
    assert ok, why
    assert best is not None and len(found.plan) == best
    # The fold-cut lower bound is admissible: never above the brute-force optimum.
    assert found.lower_bound is not None and found.lower_bound <= best


@given(physical_tasks(max_links=8, max_orient=12))
@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
def test_feasible_plans_are_valid_feasible_and_reach_the_goal(task: PlanningTask) -> None:
    result = plan_and_validate(Encoding.native(task), BuiltinPlanner(), timeout_s=2.0)
    if not result.has_plan:
        assert result.status in (Status.UNSOLVABLE, Status.TIMEOUT) and result.reason
        return
    assert result.valid is True, result.validation.log[-2000:]
    assert result.feasible is True
    assert task.goal.satisfied_by(replay(task.initial, result.plan)[-1])
    ok, why = physics.plan_ok(task.initial, result.plan)
    assert ok, why
    if result.status is Status.SOLVED_OPTIMALLY:
        relaxed = plan_exact(task).plan
        assert relaxed is not None and len(result.plan) >= len(relaxed)


def test_infeasible_start_and_goal_are_unsolvable_naming_links() -> None:
    task = PlanningTask(FIVE, _rel(FIVE, (0, 0, 90, 135, 0)), Goal.of(_rel(FIVE, DEMO_GOAL)))
    out = BuiltinPlanner().solve(Encoding.native(_physical(task)), 10)
    assert out.status is Status.UNSOLVABLE and "initial configuration" in out.reason
    assert out.physical is not None and out.physical.contact is not None
    assert "l5 overlaps" in out.reason
    task = PlanningTask(FIVE, _rel(FIVE, DEMO_INIT), Goal.of(_rel(FIVE, (0, 0, 90, 180, 0))))
    out = BuiltinPlanner().solve(Encoding.native(_physical(task)), 10)
    assert out.status is Status.UNSOLVABLE and "goal configuration" in out.reason
    assert "j4 folds flat back" in out.reason


def test_an_exhausted_budget_is_a_timeout_never_a_claim_of_optimality() -> None:
    rng = random.Random(3)
    obj = ArticulatedObject.chain(14, OrientationSet.uniform(12))
    feas = Feasibility(obj)

    def draw() -> Configuration:
        while True:
            c = Configuration(obj, Frame.RELATIVE, (0, *(rng.randrange(12) for _ in range(13))))
            if feas.pose_contact(ObjectPose.of(c)) is None:
                return c

    seen_timeout = False
    for _ in range(40):
        task = _physical(PlanningTask(obj, draw(), Goal.of(draw())))
        out = plan_feasible(task, feas, timeout_s=30, node_limit=3)
        if out.status is SearchStatus.OPTIMAL:
            assert out.plan is not None and physics.plan_ok(task.initial, out.plan)[0]
            continue
        assert out.status in (SearchStatus.FOUND, SearchStatus.TIMEOUT), out.reason
        assert "budget" in out.reason
        if out.plan is not None:
            assert physics.plan_ok(task.initial, out.plan)[0]
        seen_timeout = True
        break
    assert seen_timeout, "some 14-link task needs A* to take more than 3 configurations"


def test_obstacles_are_avoided() -> None:
    # A box next to l3 blocks the short way round for j3: the plan turns the other way.
    init, goal = (0, 0, 0, 0, 0), (0, 0, 90, 0, 0)
    box = Region.rectangle("box", 0.40, -0.20, 0.60, -0.05)
    geo = Geometry(obstacles=(box,))
    task = PlanningTask(FIVE, _rel(FIVE, init), Goal.of(_rel(FIVE, goal)), geometry=geo)
    feas = Feasibility(FIVE, geo)
    free = plan_feasible(dataclasses.replace(task, geometry=Geometry()), Feasibility(FIVE))
    assert free.plan is not None and len(free.plan) == 2
    found = plan_feasible(task, feas)
    assert found.plan is not None and check_plan(feas, task.initial, found.plan) is None
    box_poly = shapely.Polygon(box.points)
    for c in replay(task.initial, found.plan):
        polys = physics.link_polygons(FIVE, physics.abs_degrees(c), (0.0, 0.0))
        assert not any(p.intersects(box_poly.buffer(-physics.TOL)) for p in polys)


def test_anchored_upstream_is_refused_in_the_physical_model() -> None:
    obj = ArticulatedObject.chain(3, OrientationSet.uniform(4), anchored=True)
    c = Configuration.from_angles(obj, Frame.RELATIVE, (0, 0, 0))
    motion = MotionModel.for_object(obj, upstream=True)
    with pytest.raises(UnsupportedError, match="drag the fixture"):
        PlanningTask(obj, c, Goal.of(c), motion=motion, geometry=Geometry())
    PlanningTask(obj, c, Goal.of(c), motion=motion)  # the paper's abstract model keeps them


def test_other_planners_plans_are_judged() -> None:
    task = _physical(PlanningTask(FIVE, _rel(FIVE, DEMO_INIT), Goal.of(_rel(FIVE, DEMO_GOAL))))
    relaxed = plan_exact(task)
    assert relaxed.plan is not None
    abstract = BuiltinPlanner().solve(Encoding.native(dataclasses.replace(task, geometry=None)), 5)
    judged = judge_physically(Encoding.native(task), abstract)
    assert judged.physical is not None and judged.feasible is False
    assert judged.physical.step is not None and judged.physical.contact is not None
    assert "l5" in judged.physical.describe()


# --- the command line --------------------------------------------------------------------------
def _plan(capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    argv = ["plan", "--links", "5", "--orientations", "8", "--json", "--no-validate"]
    code = main([*argv, "--init", ",".join(map(str, DEMO_INIT)), *extra])
    return code, json.loads(capsys.readouterr().out)


def test_cli_plan_reports_feasibility(capsys: pytest.CaptureFixture[str]) -> None:
    goal = ["--goal", ",".join(map(str, DEMO_GOAL))]
    code, data = _plan(capsys, *goal)
    assert code == 0 and data["feasible"] is True and data["length"] == 9
    assert data["collision_ignoring_length"] == 9
    code, data = _plan(capsys, *goal, "--ignore-collisions")
    assert code == 0 and data["feasible"] is None and data["length"] == 9
    code, data = _plan(capsys, "--goal", "0,0,90,135,0")
    assert code == 1 and data["status"] == "unsolvable" and data["feasible"] is False
    assert data["infeasible"]["contact"]["kind"] == "links"


def test_cli_link_dimensions_change_the_verdict(capsys: pytest.CaptureFixture[str]) -> None:
    # relative(0,90,90,0,0) turns back on itself: 3 cm links clear, 20 cm wide links collide.
    code, data = _plan(capsys, "--goal", "0,90,90,0,0")
    assert code == 0 and data["feasible"] is True
    code, data = _plan(capsys, "--goal", "0,90,90,0,0", "--link-width", "0.2")
    assert code == 1 and data["status"] == "unsolvable"


def test_cli_anchored_upstream_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", "--links", "3", "--orientations", "4", "--init", "0,0,0", "--goal", "0,0,90"]
    assert main([*argv, "--anchored", "--upstream"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "drag the fixture" in err[0]
    assert main([*argv, "--anchored", "--upstream", "--ignore-collisions", "--json"]) == 0


def test_formulations_agree_on_feasible_lengths() -> None:
    obj = ArticulatedObject.chain(5, O8)
    init, goal = _rel(obj, DEMO_INIT), Goal.of(_rel(obj, DEMO_GOAL))
    lengths = set()
    for f in Formulation:
        task = PlanningTask(obj, init, goal, f, geometry=Geometry())
        result = plan_and_validate(Encoding.native(task), BuiltinPlanner())
        assert result.status is Status.SOLVED_OPTIMALLY and result.valid is True
        lengths.add(len(result.plan))
    assert lengths == {9}


@given(
    n=st.integers(3, 12),
    m=st.sampled_from([3, 4, 5, 6, 8, 9, 12]),
    seed=st.integers(0, 10**6),
    upstream=st.booleans(),
)
@settings(max_examples=60, deadline=None)
def test_the_search_motion_test_agrees_with_motion_contact(
    n: int, m: int, seed: int, upstream: bool
) -> None:
    """The planner's filtered, cached test gives motion_contact's verdict on every motion out of
    a walk of feasible states (the cache is shared along the walk, as in a search)."""
    rng = random.Random(seed)
    obj = ArticulatedObject.chain(n, OrientationSet.uniform(m))
    feas = Feasibility(obj)
    test = MotionTest(feas)
    rel = [0] * n
    step = 360.0 / m
    for _ in range(6):
        angles = np.mod(np.cumsum([r * step for r in rel]), 360.0)
        if feas.state_contact(angles, (0.0, 0.0)) is None:
            shape = test.shape(angles, (0.0, 0.0), tuple(rel))
            for k in range(2, n + 1):
                for sign in (1, -1):
                    for up in (False, True) if upstream else (False,):
                        mine = test.clear(shape, angles, (0.0, 0.0), k, sign * step, up)
                        theirs = feas.motion_contact(
                            angles, (0.0, 0.0), k, sign * step, up, check_start=False
                        )
                        assert mine == (theirs is None), (rel, k, sign, up, theirs)
        rel[rng.randrange(1, n)] = rng.randrange(m)


@given(physical_tasks(max_links=4, max_orient=6))
@settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
def test_the_search_from_the_goal_back_is_a_shortest_plan(task: PlanningTask) -> None:
    """A* from the goal to the start, its plan reversed, is a feasible shortest plan; and the
    searches from both ends, taking turns one configuration at a time, agree with BFS."""
    assume(task.goal.is_full)
    feas = Feasibility(task.object)
    best = physics.bfs_feasible_length(task)
    back = reversed_task(task)
    assert back is not None
    space = Space(feas, back.initial)
    bound = Bound(back, feas.fold_limits)
    space.prepare(rotations_of(back), bound.lines)
    lower = bound(back.initial_relative.indices)
    out = astar(back, space, bound, math.inf, 50_000, lower)
    if best is None:
        assert out.status is SearchStatus.UNSOLVABLE
        return
    assert out.status is SearchStatus.OPTIMAL and out.plan is not None
    plan = reverse_plan(out.plan)
    assert task.goal.satisfied_by(replay(task.initial, plan)[-1])
    assert physics.plan_ok(task.initial, plan)[0] and len(plan) == best
    forward = Bound(task, feas.fold_limits)
    both = prove(task, space, forward, math.inf, 50_000, lower, chunk=1)
    assert both.status is SearchStatus.OPTIMAL and both.plan is not None
    assert len(both.plan) == best and physics.plan_ok(task.initial, both.plan)[0]
    assert task.goal.satisfied_by(replay(task.initial, both.plan)[-1])


def test_a_joint_never_turns_through_flat_back() -> None:
    """j2 from 135 to 225 deg: the short way (2 steps) passes 180 deg, so the plan goes the long
    way round (6 steps), and the lower bound knows it before any search."""
    obj = ArticulatedObject.chain(3, O8)
    task = _physical(PlanningTask(obj, _rel(obj, (0, 135, 0)), Goal.of(_rel(obj, (0, 225, 0)))))
    out = plan_feasible(task, Feasibility(obj))
    assert out.status is SearchStatus.OPTIMAL and out.plan is not None
    assert out.relaxed_length == 2 and out.lower_bound == 6 and len(out.plan) == 6
    assert physics.plan_ok(task.initial, out.plan)[0]


def _bfs_exact(task: PlanningTask, feas: Feasibility) -> int | None:
    """Breadth-first search over feasible configurations with the exact motion test
    (``motion_contact``, not the search's own filtered and cached predicate)."""
    from collections import deque

    from planhrc.model.rotation import apply_rotation, can_apply

    from .bfs import all_rotations

    start = task.initial.to(Frame.RELATIVE)
    seen, queue = {start.indices}, deque([(start, 0)])
    moves = all_rotations(task)
    while queue:
        c, d = queue.popleft()
        if task.goal.satisfied_by(c):
            return d
        angles = physics.abs_degrees(c)
        cands = []
        for r in moves:
            if can_apply(c, r) and (nxt := apply_rotation(c, r)).indices not in seen:
                turn = nxt.absolute_degrees()[r.joint - 1] - angles[r.joint - 1]
                cands.append((r, nxt, (turn + 180) % 360 - 180))
        clear = [
            feas.motion_contact(angles, (0.0, 0.0), r.joint, t, False, check_start=False) is None
            for r, _, t in cands
        ]
        for (_, nxt, _), ok in zip(cands, clear, strict=True):
            if ok and nxt.indices not in seen:
                seen.add(nxt.indices)
                queue.append((nxt, d + 1))
    return None


def test_the_issue_sample_of_five_link_tasks() -> None:
    """Random 5-link x 8 tasks with feasible start and goal (as the issue's sample): the search's
    length equals BFS over feasible configurations, whichever stage of the search answers."""
    rng = random.Random(10)
    feas = Feasibility(FIVE)
    relaxed_infeasible = longer = 0
    for _ in range(20):
        ends = []
        while len(ends) < 2:
            c = Configuration(FIVE, Frame.RELATIVE, (0, *(rng.randrange(8) for _ in range(4))))
            if physics.state_ok(FIVE, physics.abs_degrees(c)):
                ends.append(c)
        task = _physical(PlanningTask(FIVE, ends[0], Goal.of(ends[1])))
        out = plan_feasible(task, feas, timeout_s=30)
        assert out.status is SearchStatus.OPTIMAL and out.plan is not None, out.reason
        assert task.goal.satisfied_by(replay(task.initial, out.plan)[-1])
        assert physics.plan_ok(task.initial, out.plan)[0]
        assert len(out.plan) == _bfs_exact(task, feas)
        relaxed_infeasible += out.relaxed_feasible is False
        longer += len(out.plan) > (out.relaxed_length or 0)
    assert relaxed_infeasible > 5 and longer > 0  # the sample does exercise the search


def test_the_builtin_planner_honours_its_timeout() -> None:
    obj = ArticulatedObject.chain(200, OrientationSet.uniform(72))
    rng = random.Random(0)
    init = Configuration(obj, Frame.RELATIVE, tuple(rng.randrange(72) for _ in range(200)))
    goal = Goal(obj, Frame.ABSOLUTE, (*([None] * 199), 5))
    motion = MotionModel.for_object(obj, upstream=True)
    task = PlanningTask(obj, init.to(Frame.ABSOLUTE), goal, Formulation.ABSOLUTE, motion)
    out = BuiltinPlanner().solve(Encoding.native(task), 0.0)
    assert out.status is Status.TIMEOUT and "time limit" in out.reason
