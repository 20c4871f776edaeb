"""The ontology knowledge base: TBox structure, ABox updates, PDDL from the ontology, eq. 6–7."""

from __future__ import annotations

import itertools

import pytest

pytest.importorskip(
    "owlready2", reason="the ontology extra is not installed: pip install '.[ontology]'"
)

from hypothesis import given, settings
from hypothesis import strategies as st
from pddl.logic.base import And, Not
from pddl.logic.effects import Forall, When
from pddl.logic.predicates import EqualTo, Predicate
from pddl.parser.domain import DomainParser
from pddl.parser.problem import ProblemParser

from planhrc.errors import InvalidValueError
from planhrc.knowledge.state import expected_states, goal_facts, precondition_facts, state_of
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import Direction, MotionModel, MovingSide, Rotation, can_apply, replay
from planhrc.model.task import Formulation, PlanningTask
from planhrc.ontology.expected import GroundStep, successor
from planhrc.ontology.kb import OntologyKnowledgeBase
from planhrc.ontology.store import open_world
from planhrc.ontology.tbox import IRI, NAMESPACE, VERSION, VERSION_IRI, define_tbox
from planhrc.ontology.translate import domain_pddl
from planhrc.pddl.native import DomainOptions, generate_domain, generate_problem
from planhrc.planning.exact import plan_exact
from tests.corpus import EXAMPLES, make_task


def _canon(f: object) -> object:
    """A formula with conjunctions as sets, so that the order of literals does not matter."""
    if isinstance(f, And):
        return ("and", frozenset(_canon(o) for o in f.operands))
    if isinstance(f, Not):
        return ("not", _canon(f.argument))
    if isinstance(f, Forall):
        return (
            "forall",
            tuple((v.name, tuple(sorted(v.type_tags))) for v in f.variables),
            _canon(f.effect),
        )
    if isinstance(f, When):
        return ("when", _canon(f.condition), _canon(f.effect))
    if isinstance(f, EqualTo):
        return ("=", str(f.left), str(f.right))
    if isinstance(f, Predicate):
        return (str(f.name).lower(), tuple(str(t) for t in f.terms))
    raise TypeError(type(f))


def _domain(text: str) -> tuple[object, ...]:
    """Name, requirements, types, predicates (name and argument types) and actions of a domain."""
    d = DomainParser()(text)
    preds = frozenset(
        (str(p.name), tuple(tuple(sorted(t.type_tags)) for t in p.terms)) for p in d.predicates
    )
    actions = {
        str(a.name): (
            tuple((v.name, tuple(sorted(v.type_tags))) for v in a.parameters),
            _canon(a.precondition),
            _canon(a.effect),
        )
        for a in d.actions
    }
    return str(d.name), frozenset(map(str, d.requirements)), frozenset(d.types), preds, actions


def _problem(text: str) -> tuple[object, ...]:
    """Name, domain, typed objects, init facts and goal of a problem."""
    p = ProblemParser()(text)
    objects = frozenset((str(o.name), tuple(sorted(o.type_tags))) for o in p.objects)
    return str(p.name), str(p.domain_name), objects, frozenset(map(_canon, p.init)), _canon(p.goal)


def _kb(task: PlanningTask) -> OntologyKnowledgeBase:
    kb = OntologyKnowledgeBase(
        task.object, formulation=task.formulation, motion=task.moves, ignore_collisions=True
    )  # the grid's anchored objects with upstream rotations: the paper's abstract model
    kb.set_goal(task.goal, task.formulation)
    return kb


# -- TBox ------------------------------------------------------------------------------------
def test_tbox_has_the_classes_and_restrictions_of_appendix_1() -> None:
    tbox = define_tbox(open_world())
    assert tbox.base_iri == NAMESPACE and list(tbox.metadata.versionInfo) == [VERSION]
    for name in ("Link", "Joint", "Orientation"):
        assert tbox.Type in getattr(tbox, name).is_a
    for name in ("Connected", "HasOrientation", "OrientationOrd", "Affected", "CondPredicate"):
        assert tbox.Predicate in getattr(tbox, name).ancestors()
    assert {tbox.RotateClockwise, tbox.RotateAntiClockwise} <= set(tbox.Action.subclasses())
    text = {str(r) for r in tbox.HasOrientation.is_a}  # eq. 9
    assert {"tbox.arg1.some(tbox.Joint)", "tbox.arg1.exactly(1, owl.Thing)"} <= text
    assert {"tbox.arg2.some(tbox.Orientation)", "tbox.arg2.exactly(1, owl.Thing)"} <= text
    assert "tbox.arg3.some(tbox.Joint)" in {str(r) for r in tbox.Affected.is_a}  # eq. 14
    cond = {str(r) for r in tbox.CondPredicate.is_a}  # eq. 12
    assert {"tbox.forall.min(1, owl.Thing)", "tbox.when.min(1, owl.Thing)"} <= cond
    assert {"tbox.effNegA.min(1, owl.Thing)", "tbox.effPosA.min(1, owl.Thing)"} <= cond
    action = {str(r) for r in tbox.Action.is_a}  # eq. 13
    assert {"tbox.params.min(1, owl.Thing)", "tbox.pre.min(1, owl.Thing)"} <= action
    assert "tbox.condEff.only(tbox.CondPredicate)" in action
    assert "tbox.madeof.min(1, owl.Thing)" in {str(r) for r in tbox.State.is_a}  # eq. 15
    problem = {str(r) for r in tbox.Problem.is_a}  # eq. 16
    assert {"tbox.init.exactly(1, owl.Thing)", "tbox.goal.exactly(1, owl.Thing)"} <= problem
    assert "tbox.madeof.some(tbox.Action)" in {str(r) for r in tbox.Plan.is_a}  # eq. 17
    assert VERSION_IRI.startswith(IRI)


def test_worlds_are_isolated() -> None:
    a, b = open_world(), open_world()
    define_tbox(a)
    assert b.get_ontology(NAMESPACE).Action is None


# -- translation: PDDL from the ontology equals the core generator's ------------------------
@pytest.mark.parametrize(
    ("formulation", "upstream", "bounded"),
    list(itertools.product(Formulation, (False, True), (False, True))),
)
def test_domain_from_tbox_equals_native(
    formulation: Formulation, upstream: bool, bounded: bool
) -> None:
    tbox = define_tbox(open_world())
    mine = _domain(domain_pddl(tbox, formulation.value, upstream, bounded))
    assert mine == _domain(generate_domain(DomainOptions(formulation, upstream, bounded)))


GRID = [
    make_task(4, 4, [0, 90, 0, 270], goal, fr, f, upstream=up, anchored=an, limits=lim, name="grid")
    for f in Formulation
    for up in (False, True)
    for an in (False, True)
    for lim in (
        None,
        [JointLimits.parse("0:180") if an else None] + [JointLimits.parse("-90:90")] * 3,
    )
    for fr, goal in (
        (Frame.RELATIVE, [90 if an else 0, 0, 270, 90]),
        (f.frame, ["*", 0, "*", 90]),  # partial goals, in the formulation's frame
    )
]


@pytest.mark.parametrize("task", [e.task for e in EXAMPLES] + GRID)
def test_problem_from_abox_equals_native(task: PlanningTask) -> None:
    kb = _kb(task)
    assert _problem(kb.problem_pddl(task.initial, task.name)) == _problem(generate_problem(task))
    name = generate_domain(DomainOptions.of(task)).split("\n")[0]
    assert kb.domain_pddl().split("\n")[0] == name  # the domains themselves: test above


# -- expected states (eq. 6–7) against the kinematic simulator -----------------------------
@pytest.mark.parametrize("example", [e for e in EXAMPLES if e.optimal], ids=lambda e: e.name)
def test_expected_states_of_plans_match_replay(example) -> None:
    task = example.task
    plan = plan_exact(task).plan
    assert plan is not None
    kb = _kb(task)
    kb.store_plan(task.initial, plan)
    assert kb.expected() == expected_states(task.initial, plan, task.formulation)
    assert kb.expected()[-1] >= goal_facts(task.goal, task.formulation)
    assert kb.plan() == plan
    assert kb.verify() == []


@st.composite
def _walks(draw):
    """A random object, options, start and a random applicable rotation sequence."""
    n, m = draw(st.integers(2, 5)), draw(st.integers(3, 8))
    formulation = draw(st.sampled_from(Formulation))
    anchored, upstream = draw(st.booleans()), draw(st.booleans())
    limits = None
    steps = (m - 2) // 2
    if draw(st.booleans()) and 360 % m == 0 and steps > 0 and 2 * steps + 1 < m:
        half = steps * 360 // m
        limits = [None] + [JointLimits.parse(f"-{half}:{half}")] * (n - 1)
    obj = ArticulatedObject.chain(n, OrientationSet.uniform(m), anchored=anchored, limits=limits)
    motion = MotionModel.for_object(obj, upstream=upstream)
    start = tuple(draw(st.sampled_from(obj.ranges[k].positions)) for k in range(n))
    config = Configuration(obj, Frame.RELATIVE, start)
    moves = [Rotation(k, d) for k in sorted(motion.downstream) for d in Direction]
    moves += [
        Rotation(k, d, MovingSide.UPSTREAM) for k in sorted(motion.upstream) for d in Direction
    ]
    plan, state = [], config
    for _ in range(draw(st.integers(1, 8))):
        options = [r for r in moves if can_apply(state, r)]
        if not options:
            break
        r = draw(st.sampled_from(options))
        plan.append(r)
        state = replay(state, [r])[-1]
    return obj, motion, formulation, config, tuple(plan)


@settings(max_examples=30, deadline=None)
@given(_walks())
def test_expected_states_by_eq_6_7_match_replay(walk) -> None:
    obj, motion, formulation, initial, plan = walk
    final = replay(initial, plan)[-1]
    kb = OntologyKnowledgeBase(obj, formulation=formulation, motion=motion, ignore_collisions=True)
    kb.set_goal(Goal.of(final), formulation)
    kb.store_plan(initial, plan)
    assert kb.expected() == expected_states(initial, plan, formulation)
    for j, before in enumerate(replay(initial, plan)[:-1]):
        core = precondition_facts(plan[j], before, formulation)
        assert kb.preconditions(j) >= core
        kb.perceive(before, float(j))
        assert kb.compatible(kb.preconditions(j))
        first = kb.first_compatible()
        assert first is not None and first <= j and kb.expected()[first] == kb.current()
        assert kb.preconditions(j) == core


def test_plan_step_individuals_carry_params_pre_and_effects() -> None:
    task = EXAMPLES[1].task  # paper-3-4-absolute
    kb = _kb(task)
    plan = plan_exact(task).plan
    kb.store_plan(task.initial, plan)
    plan_ind = kb.abox.index.find("plan_c")
    acts = sorted(plan_ind.madeof, key=lambda a: a.stepIndex)
    assert len(acts) == len(plan) and plan_ind.solves.name == "problem_c"
    first = acts[0]
    assert first.is_a[0].name in ("RotateClockwise", "RotateAntiClockwise")
    assert {p.name for p in first.params} <= {"l1", "l2", "l3", "j2", "j3"} | {
        f"angle{a}" for a in (0, 90, 180, 270)
    }
    assert first.pre and first.effNeg and first.effPos and first.condEff
    assert first.condEff[0].forall and first.condEff[0].when and first.condEff[0].effPosA


def test_a_new_plan_replaces_the_old_one() -> None:
    task = EXAMPLES[2].task
    kb = _kb(task)
    kb.store_plan(task.initial, plan_exact(task).plan)
    later = replay(task.initial, kb.plan()[:3])[-1]
    kb.store_plan(later, kb.plan()[3:])
    assert kb.expected() == expected_states(later, kb.plan(), task.formulation)
    assert kb.abox.index.find("plan_c_a7") is None
    assert kb.verify() == []


def test_store_plan_rejects_a_plan_that_does_not_apply() -> None:
    task = EXAMPLES[7].task  # bounded-long-way: j2 in [-90, 90] starting at 90
    kb = _kb(task)
    with pytest.raises(InvalidValueError, match="past its limit"):
        kb.store_plan(task.initial, (Rotation(2, Direction.CLOCKWISE),))
    with pytest.raises(InvalidValueError, match="not a rotation the object admits"):
        kb.store_plan(task.initial, (Rotation(2, Direction.CLOCKWISE, MovingSide.UPSTREAM),))


def test_eq_6_rejects_a_step_whose_preconditions_do_not_hold() -> None:
    step = GroundStep(
        "rotateclockwise",
        ("l2", "l1", "j2", "angle0", "angle90"),
        frozenset({("hasorientation", "angle0", "j2")}),
        frozenset({("=", "l2", "l1")}),
        frozenset({("hasorientation", "angle0", "j2")}),
        frozenset({("hasorientation", "angle90", "j2")}),
    )
    state = frozenset({("hasorientation", "angle0", "j2")})
    assert successor(state, frozenset(), step) == {("hasorientation", "angle90", "j2")}
    with pytest.raises(InvalidValueError, match="not applicable: hasorientation angle0 j2"):
        successor(frozenset({("hasorientation", "angle90", "j2")}), frozenset(), step)


# -- ABox updates and compatibility ------------------------------------------------------------
def test_perception_changes_only_what_changed() -> None:
    obj = ArticulatedObject.chain(20, OrientationSet.uniform(12))
    kb = OntologyKnowledgeBase(obj)
    a = Configuration(obj, Frame.RELATIVE, (0,) * 20)
    b = Configuration(obj, Frame.RELATIVE, (0,) * 19 + (5,))
    kb.perceive(a, 0.0)
    db = kb.world.graph.db
    before = db.total_changes
    assert kb.perceive(b, 1.0) == state_of(b, Formulation.RELATIVE)
    assert db.total_changes - before <= 6  # one arg2, the time stamp: not the other 19 joints
    assert kb.abox.read_state("state_c") == kb.current() and kb.verify() == []
    assert kb.abox.index.find("state_c").perceivedAt == 1.0


def test_compatibility_from_the_abox_agrees_with_the_mirror() -> None:
    task = EXAMPLES[2].task
    kb = _kb(task)
    plan = plan_exact(task).plan
    kb.store_plan(task.initial, plan)
    for j, config in enumerate(replay(task.initial, plan)):
        kb.perceive(config, float(j))
        assert kb.first_compatible() == j
        for i in range(len(plan) + 1):
            assert (
                kb.compatible(kb.expected()[i])
                is kb.compatible_in_abox(f"state_e{i + 1}")
                is (i == j)
            )
    assert kb.compatible(kb.goal_state()) and kb.compatible_in_abox("state_g")


def test_a_new_formulation_re_expresses_the_perceived_state() -> None:
    task = EXAMPLES[0].task
    kb = _kb(task)
    kb.perceive(task.initial, 0.0)
    kb.set_goal(task.goal, Formulation.ABSOLUTE)
    assert kb.current() == state_of(task.initial, Formulation.ABSOLUTE)
    assert kb.abox.read_state("state_c") == kb.current()
    assert kb.goal_state() == goal_facts(task.goal, Formulation.ABSOLUTE)


def test_misuse_is_reported() -> None:
    task = EXAMPLES[0].task
    kb = OntologyKnowledgeBase(task.object)
    with pytest.raises(InvalidValueError, match="set_goal"):
        kb.store_plan(task.initial, ())
    other = ArticulatedObject.chain(2, OrientationSet.uniform(4))
    with pytest.raises(InvalidValueError, match="another object"):
        kb.perceive(Configuration(other, Frame.RELATIVE, (0, 0)), 0.0)
    with pytest.raises(InvalidValueError, match="hasorientation"):
        kb.perceive_facts([("connected", "j1", "l1")], 0.0)


def test_the_live_loop_benchmark_runs_the_stated_workload() -> None:
    """The benchmark's numbers live in `planhrc ontology bench`; here only its workload is checked."""
    from planhrc.ontology.bench import time_loop

    timing = time_loop(links=20, orientations=12, steps=40, iterations=5)
    assert timing.checks == 42 and timing.median_ms > 0, timing.describe()
