"""PDDL generation (Figures 6–7 and options) and IPC plan parsing."""

from __future__ import annotations

import pytest
from pddl.parser.domain import DomainParser
from pddl.parser.problem import ProblemParser

from planhrc.errors import PDDLError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import OrientationSet
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.actions import GroundAction
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.native import DomainOptions, generate_domain, generate_problem
from planhrc.pddl.plans import format_plan, parse_plan

from .corpus import EXAMPLES


def _domain(formulation: Formulation, upstream: bool = False, bounded: bool = False):  # type: ignore[no-untyped-def]
    return DomainParser()(generate_domain(DomainOptions(formulation, upstream, bounded)))


def test_relative_domain_is_figure_6() -> None:
    d = _domain(Formulation.RELATIVE)
    assert {str(a.name) for a in d.actions} == {"RotateClockwise", "RotateAntiClockwise"}
    assert {str(p.name) for p in d.predicates} == {"Connected", "HasOrientation", "OrientationOrd"}
    text = generate_domain(DomainOptions(Formulation.RELATIVE))
    assert ":strips :typing :equality :negative-preconditions" in text
    assert "conditional" not in text


def test_absolute_domain_is_figure_7_fixed() -> None:
    text = generate_domain(DomainOptions(Formulation.ABSOLUTE))
    assert ":conditional-effects" in text and "(forall (?j2 - Joint ?o3 ?o4 - Orientation)" in text
    # The misprint fixed: the second effect sets the new orientation of ?j1.
    assert "(HasOrientation ?o2 ?j1)" in text and "(OrientationOrd ?o2 ?j1)" not in text
    # Only physical rotations: the moving link is named by a static predicate.
    assert "(Moves ?l1 ?j1)" in text


@pytest.mark.parametrize("formulation", list(Formulation))
@pytest.mark.parametrize("upstream", [False, True])
@pytest.mark.parametrize("bounded", [False, True])
def test_every_option_parses(formulation: Formulation, upstream: bool, bounded: bool) -> None:
    d = _domain(formulation, upstream, bounded)
    names = {str(a.name) for a in d.actions}
    assert ("RotateUpstreamClockwise" in names) == upstream


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
def test_problems_parse_and_name_orientations_by_angle(example) -> None:  # type: ignore[no-untyped-def]
    text = generate_problem(example.task)
    p = ProblemParser()(text)
    names = {str(o.name) for o in p.objects}
    assert "angle0" in names and "angle90" in names
    ring = example.task.object.orientations.circular
    assert ("(OrientationOrd angle270 angle0)" in text) == (
        ring and example.task.object.orientations.size == 4
    )


def test_partial_goal_lists_only_given_joints() -> None:
    ex = next(e for e in EXAMPLES if e.name == "absolute-partial")
    goal = generate_problem(ex.task).split("(:goal")[1]
    assert goal.count("HasOrientation") == 1 and "j3" in goal


@pytest.mark.parametrize(
    "text",
    [
        "(rotateclockwise l2 l1 j2 angle0 angle90)\n",
        "0: (RotateClockwise L2 L1 J2 ANGLE0 ANGLE90) [1]\n; cost = 1 (unit cost)\n",
        "; a comment\n  0.000: (rotateclockwise l2 l1 j2 angle0 angle90)  [1.000]\n\n",
    ],
)
def test_ipc_plan_formats(text: str) -> None:
    assert parse_plan(text) == (
        GroundAction("rotateclockwise", ("l2", "l1", "j2", "angle0", "angle90")),
    )


def test_plan_round_trip_and_bad_line() -> None:
    actions = (GroundAction("a", ("x", "y")), GroundAction("b", ()))
    assert parse_plan(format_plan(actions)) == actions
    with pytest.raises(PDDLError, match=r"plan:2: 'rotate l1' is not a plan step"):
        parse_plan("(a x)\nrotate l1\n")


@pytest.mark.parametrize("formulation", list(Formulation))
def test_a_native_encoding_renders_its_texts_when_first_read(formulation: Formulation) -> None:
    """``Encoding.native`` renders nothing up front (planning without VAL needs no text); read, the
    texts are the generated domain and problem, rendered once."""
    obj = ArticulatedObject.chain(4, OrientationSet.uniform(8))
    task = PlanningTask(
        obj,
        Configuration.from_angles(obj, Frame.RELATIVE, ["0", "45", "0", "90"]),
        Goal.from_angles(obj, Frame.RELATIVE, ["0", "0", "315", "90"]),
        formulation,
    )
    enc = Encoding.native(task)
    assert "domain" not in vars(enc.texts) and "problem" not in vars(enc.texts)
    assert enc.domain == generate_domain(DomainOptions.of(task))
    assert enc.problem == generate_problem(task)
    assert enc.domain is enc.domain and enc == Encoding.native(task)


def test_an_encoding_built_the_old_way_is_refused_with_the_new_way_named() -> None:
    """``Encoding(task, domain, problem, ...)`` (before the texts were one value) fails at once,
    naming ``Encoding.of_texts``, instead of building an encoding whose ``domain`` breaks later."""
    with pytest.raises(TypeError, match="of_texts"):
        Encoding(None, "(define (domain d))", "(define (problem p))", None)  # type: ignore[arg-type]
    enc = Encoding.of_texts(None, "(define (domain d))", "(define (problem p))", None, "pddl")
    assert (enc.domain, enc.problem) == ("(define (domain d))", "(define (problem p))")
