"""Any PDDL through the planner contract: recognised by structure, or solved by general planners."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from planhrc.errors import PDDLError
from planhrc.model.task import Formulation
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.reading import load_any
from planhrc.planners.fast_downward import fast_downward_missing
from planhrc.planners.registry import get_planner
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.exact import plan_exact
from planhrc.planning.result import Status
from planhrc.planning.service import plan_and_validate

from .corpus import make_task

FOREIGN = Path(__file__).parent / "fixtures" / "foreign"
needs_fd = pytest.mark.skipif(
    fast_downward_missing() is not None, reason=f"Fast Downward: {fast_downward_missing()}"
)


def _load(name: str) -> Encoding:
    return load_any(FOREIGN / f"{name}-domain.pddl", FOREIGN / f"{name}-problem.pddl")


def test_renamed_figure_6_with_reordered_parameters_is_planned_in_its_own_names() -> None:
    enc = _load("snake")
    assert enc.kind == "recognised-relative"
    res = plan_and_validate(enc, BuiltinPlanner())
    assert res.status is Status.SOLVED_OPTIMALLY and res.valid is True, res.validation.log
    assert res.length == 4  # neck north→south (2), waist west→east (2)
    assert {a.name for a in res.actions} <= {"turn-left", "turn-right"}
    assert str(res.actions[0]) == "(turn-left north east neck head mid)"


def test_renamed_figure_7_with_a_guard_is_planned_and_judged() -> None:
    enc = _load("cable")
    assert enc.kind == "recognised-absolute" and enc.task is not None
    assert enc.task.object.anchored  # the clamp is the fixture l0
    res = plan_and_validate(enc, BuiltinPlanner())
    assert res.status is Status.SOLVED_OPTIMALLY and res.valid is True, res.validation.log
    assert [str(a) for a in res.actions] == [
        "(spin-cw d0 d90 p1 a clamp)",
        "(spin-cw d180 d270 p3 c b)",
    ]


def test_upper_case_everything_is_the_same_domain(tmp_path: Path) -> None:
    for part in ("domain", "problem"):
        text = (FOREIGN / f"snake-{part}.pddl").read_text()
        (tmp_path / f"{part}.pddl").write_text(text.upper())
    enc = load_any(tmp_path / "domain.pddl", tmp_path / "problem.pddl")
    res = plan_and_validate(enc, BuiltinPlanner())
    assert res.valid is True and res.length == 4


def _rename(text: str, mapping: dict[str, str]) -> str:
    pattern = re.compile(r"(?<![\w?-])(" + "|".join(map(re.escape, mapping)) + r")(?![\w-])", re.I)
    return pattern.sub(lambda m: mapping[m.group(1).lower()], text)


@pytest.mark.parametrize("formulation", list(Formulation))
def test_generated_domains_with_every_name_changed(
    formulation: Formulation, tmp_path: Path
) -> None:
    init, goal = [0, 45, 315, 90, 0, 180], [0, 0, 90, 270, 45, 135]
    task = make_task(6, 8, init, goal, formulation=formulation, anchored=True)
    enc = Encoding.native(task)
    names = {
        "connected": "Touches", "hasorientation": "Pose", "orientationord": "Follows",
        "affected": "Carries", "moves": "Leads", "rotateclockwise": "Go", "rotateanticlockwise":
        "Back", "link": "Bone", "joint": "Knuckle", "orientation": "Way", "planhrc-task": "hand",
        f"articulated-object-{formulation.value}": "fingers",
    }  # fmt: skip
    names |= {f"l{k}": f"bone{k * 7}" for k in range(7)} | {f"j{k}": f"kn{k}" for k in range(7)}
    names |= {f"angle{a}": f"w{i}" for i, a in enumerate(range(0, 360, 45))}
    (tmp_path / "d.pddl").write_text(_rename(enc.domain, names))
    (tmp_path / "p.pddl").write_text(_rename(enc.problem, names))
    renamed = load_any(tmp_path / "d.pddl", tmp_path / "p.pddl")
    assert renamed.kind == f"recognised-{formulation.value}"
    res = plan_and_validate(renamed, BuiltinPlanner())
    assert res.status is Status.SOLVED_OPTIMALLY and res.valid is True, res.validation.log[-1500:]
    best = plan_exact(task).plan
    assert best is not None and res.length == len(best)
    assert {a.name for a in res.actions} <= {"go", "back"}


def test_figure_7_as_printed_admits_one_link_turning_alone_and_is_refused() -> None:
    enc = _load("cable-unguarded")
    res = BuiltinPlanner().solve(enc, 10)
    assert res.status is Status.UNSUPPORTED
    assert "turning clamp about p1 moves ['p1'], not a rotation of the chain" in res.reason


def test_a_domain_that_is_no_articulated_object_is_unsupported_with_the_reason() -> None:
    res = BuiltinPlanner().solve(_load("lights"), 10)
    assert res.status is Status.UNSUPPORTED
    assert res.reason == (
        "not an articulated-object domain: action switch-on: its effect is not ¬H(o1, j) ∧ H(o2, j)"
    )


@needs_fd
@pytest.mark.parametrize("name", ["lights", "cable-unguarded", "snake"])
def test_a_general_planner_solves_any_pddl_and_val_judges_it(name: str) -> None:
    res = plan_and_validate(_load(name), get_planner("fast-downward"), 60)
    assert res.status.solved and res.valid is True, res.reason
    assert res.length == len(res.actions) > 0


@needs_fd
def test_solve_reports_a_general_plan_in_the_files_own_names() -> None:
    argv = [sys.executable, "-m", "planhrc.cli.main", "solve"]
    argv += [str(FOREIGN / "lights-domain.pddl"), str(FOREIGN / "lights-problem.pddl")]
    out = subprocess.run([*argv, "--planner", "fast-downward", "--json"], capture_output=True,
                         text=True, timeout=120, check=False)  # fmt: skip
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["encoding"] == "pddl" and data["valid"] is True
    assert sorted(s["pddl"] for s in data["plan"]) == ["(switch-on x)", "(switch-on z)"]


def _write(tmp_path: Path, domain: str, problem: str) -> tuple[Path, Path]:
    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(domain)
    p.write_text(problem)
    return d, p


LIGHTS = (FOREIGN / "lights-domain.pddl").read_text()
HALL = (FOREIGN / "lights-problem.pddl").read_text()


@pytest.mark.parametrize(
    ("domain", "problem", "message"),
    [
        (LIGHTS, HALL.replace("(wired y z)", "(wired y w)"),
         "problem.pddl:3: object 'w' is not declared in :objects"),
        (LIGHTS, HALL.replace("(on x)", "(on q)"), "problem.pddl:4: object 'q' is not declared"),
        (LIGHTS, HALL.replace("(:domain lights)", "(:domain lamps)"),
         "problem.pddl:1: the problem is for domain 'lamps', but"),
        (LIGHTS.replace(":negative-preconditions", ":negative-precondition"), HALL,
         "domain.pddl:3: unknown requirement ':negative-precondition'"),
        (LIGHTS, HALL.replace("(wired x y)", "(wire x y)"),
         "problem.pddl:3: predicate 'wire' is not declared by the domain"),
        (LIGHTS, HALL.replace("(wired x y)", "(wired x)"),
         "problem.pddl:3: predicate 'wired' takes 2 argument(s), (wired ?a - lamp ?b - lamp), "
         "but this atom gives 1"),
        (LIGHTS.replace("(:types lamp)", "(:types lamp wire)"),
         HALL.replace("x y z - lamp", "x y z - lamp w - wire").replace("(on x)", "(on w)"),
         "problem.pddl:4: argument 1 of 'on' (?l) must be a lamp, but 'w' is a wire"),
        (LIGHTS, HALL.replace("x y z - lamp", "x y z - bulb"),
         "problem.pddl:2: object 'x' is of type 'bulb', which the domain does not declare"),
        # a recognised articulated-object domain: one orientation per joint, or refused
        ((FOREIGN / "cable-domain.pddl").read_text(),
         (FOREIGN / "cable-problem.pddl").read_text().replace("(Heading p3 d90))", "(Heading p3 d90)\n(Heading p3 d0))"),
         "problem.pddl:9: p3 has two orientations in :init (d90 and d0); give it exactly one"),
        ((FOREIGN / "cable-domain.pddl").read_text(),
         (FOREIGN / "cable-problem.pddl").read_text().replace("(Heading p3 d90))", ")"),
         "problem.pddl:4: :init gives p3 no orientation; give each exactly one, e.g. (heading p3 ORIENTATION)"),
    ],
)  # fmt: skip
def test_front_end_refuses_with_file_and_line(
    domain: str, problem: str, message: str, tmp_path: Path
) -> None:
    d, p = _write(tmp_path, domain, problem)
    with pytest.raises(PDDLError) as info:
        load_any(d, p)
    assert message in str(info.value)
    res = subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", "solve", str(d), str(p)],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert res.returncode == 2 and message in res.stderr and res.stderr.count("\n") == 1


def test_types_are_checked_through_the_hierarchy_and_either(tmp_path: Path) -> None:
    domain = LIGHTS.replace("(:types lamp)", "(:types lamp - device led - lamp fan - device)")
    domain = domain.replace("(on ?l - lamp)", "(on ?l - (either lamp fan))")
    problem = HALL.replace("x y z - lamp", "x y - lamp z - led f - fan").replace(
        "(on z) (on x)", "(on z) (on f)"
    )
    d, p = _write(tmp_path, domain, problem)
    assert load_any(d, p).kind == "pddl"  # led is a lamp, a fan is one of (either lamp fan)
    d, p = _write(tmp_path, domain, problem.replace("(wired y z)", "(wired y f)"))
    with pytest.raises(
        PDDLError, match=r"argument 2 of 'wired' \(\?b\) must be a lamp, but 'f' is a fan"
    ):
        load_any(d, p)


def _snake_variant(
    tmp_path: Path, domain_edit: tuple[str, str], problem_edit: tuple[str, str]
) -> Encoding:
    d = (FOREIGN / "snake-domain.pddl").read_text().replace(*domain_edit)
    p = (FOREIGN / "snake-problem.pddl").read_text().replace(*problem_edit)
    (tmp_path / "d.pddl").write_text(d)
    (tmp_path / "p.pddl").write_text(p)
    return load_any(tmp_path / "d.pddl", tmp_path / "p.pddl")


def test_orientations_ordered_as_a_chain_bound_every_joint(tmp_path: Path) -> None:
    enc = _snake_variant(tmp_path, ("", ""), ("(Next west north)", ""))
    assert enc.task is not None and not enc.task.object.orientations.circular
    res = plan_and_validate(enc, BuiltinPlanner())
    assert res.status is Status.SOLVED_OPTIMALLY and res.valid is True and res.length == 4


def test_a_parameter_that_plays_no_part_is_not_figure_6(tmp_path: Path) -> None:
    edit = (":parameters (?from ?to - Ang ?h - Hinge ?b ?a - Seg)",
            ":parameters (?from ?to ?spare - Ang ?h - Hinge ?b ?a - Seg)")  # fmt: skip
    enc = _snake_variant(tmp_path, edit, ("", ""))
    assert enc.task is None
    res = BuiltinPlanner().solve(enc, 10)
    assert res.status is Status.UNSUPPORTED
    assert "action turn-left: parameter(s) ?spare play no part in it" in res.reason


def test_front_end_knows_the_predicate_at_from_timed_literals_and_preferences(
    tmp_path: Path,
) -> None:
    domain = """(define (domain log) (:requirements :strips :typing :preferences :numeric-fluents)
      (:types truck loc) (:predicates (at ?t - truck ?l - loc)) (:functions (total-cost))
      (:action drive :parameters (?t - truck ?a ?b - loc) :precondition (at ?t ?a)
        :effect (and (at ?t ?b) (not (at ?t ?a)))))"""
    problem = """(define (problem p) (:domain log) (:objects t1 - truck l1 l2 - loc)
      (:init (at t1 l1) (= (total-cost) 0))
      (:goal (and (preference near (at t1 l2)) (at t1 l2))))"""
    d, p = _write(tmp_path, domain, problem)
    assert load_any(d, p).kind == "pddl"
    d, p = _write(tmp_path, domain, problem.replace("(at t1 l1)", "(at t9 l1)"))
    with pytest.raises(PDDLError, match=r"problem\.pddl:2: object 't9' is not declared"):
        load_any(d, p)
