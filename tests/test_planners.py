"""The planner contract: registry, capabilities, and Fast Downward / LAPKT on real problems."""

from __future__ import annotations

from pathlib import Path

import pytest

from planhrc.bench.grid import make_instance
from planhrc.errors import PlannerError
from planhrc.model.configuration import Goal
from planhrc.model.rotation import replay
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.published import load_encoding
from planhrc.planners.command import CommandPlanner
from planhrc.planners.fast_downward import FastDownwardPlanner, _verdict, fast_downward_missing
from planhrc.planners.lapkt import lapkt_missing
from planhrc.planners.registry import availability, get_planner, list_planners
from planhrc.planning.exact import plan_exact
from planhrc.planning.process import Exit, ProcessResult
from planhrc.planning.result import PlanResult, Status
from planhrc.planning.service import plan_and_validate

from .corpus import EXAMPLES

PACO = Path(__file__).parent / "fixtures" / "paco"
VOCABULARIES = [
    ("relative", "simple"),
    ("oriented", "simple"),
    ("legacy", "conditional"),
    ("simplified", "conditional"),
]
needs_fd = pytest.mark.skipif(
    fast_downward_missing() is not None, reason=f"Fast Downward: {fast_downward_missing()}"
)
needs_lapkt = pytest.mark.skipif(lapkt_missing() is not None, reason=f"LAPKT: {lapkt_missing()}")


def published(vocabulary: str, kind: str, instance: str, n: int = 1) -> Encoding:
    """One of the paper's published problems."""
    problem = PACO / "problems" / kind / vocabulary / instance
    return load_encoding(
        PACO / "domains" / vocabulary / "domain.pddl",
        problem / f"problem_{vocabulary}_{instance}_n{n}.pddl",
    )


def assert_reaches_goal(enc: Encoding, res: PlanResult) -> None:
    """Solved, VAL-valid, and the rotations replayed reach the goal."""
    assert res.status.solved, f"{res.planner}: {res.status.value} {res.reason}\n{res.log[-2000:]}"
    assert res.valid is True, res.validation.log
    assert enc.task.goal.satisfied_by(replay(enc.task.initial, res.plan)[-1])


def test_registry_lists_every_backend_with_availability() -> None:
    names = {a.name for a in list_planners()}
    assert {"builtin", "fast-downward", "lapkt", "probe", "madagascar", "external"} <= names
    assert availability("builtin").available
    assert len(names) == len(list_planners())  # one entry a name


@pytest.mark.parametrize("name", ["probe", "madagascar"])
def test_absent_paper_planner_is_reported_not_crashed_on(
    name: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("PLANHRC_PROBE", raising=False)
    monkeypatch.delenv("PLANHRC_MADAGASCAR", raising=False)
    a = availability(name)
    assert not a.available
    assert a.reason is not None and a.reason.startswith("not installed (binary not found on PATH")
    enc = Encoding.native(EXAMPLES[0].task)
    res = plan_and_validate(enc, get_planner(name), 5)
    assert res.status is Status.ERROR and res.reason == a.reason


def test_paper_planner_found_by_environment_path(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    exe = tmp_path / "my-probe"
    exe.write_text("#!/bin/sh\nexit 1\n")
    exe.chmod(0o755)
    monkeypatch.setenv("PLANHRC_PROBE", str(exe))
    assert availability("probe").available
    backend = get_planner("probe")
    assert isinstance(backend, CommandPlanner)
    res = backend.solve(Encoding.native(EXAMPLES[0].task), 5)
    assert res.status is Status.ERROR and "code 1" in res.reason


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("nope", "unknown planner 'nope'"),
        ("lapkt:Nope", "unknown LAPKT planner 'Nope'"),
        ("shortest:", "names no planners"),
    ],
)
def test_bad_names_are_one_line_errors(spec: str, message: str) -> None:
    with pytest.raises(PlannerError, match=message) as info:
        get_planner(spec)
    assert "\n" not in str(info.value)


def test_fast_downward_specs_and_capabilities() -> None:
    assert FastDownwardPlanner().capabilities.conditional_effects
    opt = get_planner("fast-downward-opt")
    assert opt.capabilities.optimal and opt.capabilities.conditional_effects
    lmcut = get_planner("fast-downward:seq-opt-lmcut")
    assert lmcut.capabilities.optimal and not lmcut.capabilities.conditional_effects
    search = FastDownwardPlanner.from_spec("eager_greedy([ff()])")
    assert search.search == "eager_greedy([ff()])" and not search.capabilities.optimal


@pytest.mark.parametrize(
    ("code", "status"),
    [
        (10, Status.UNSOLVABLE),
        (11, Status.UNSOLVABLE),
        (12, Status.ERROR),
        (22, Status.MEMOUT),
        (23, Status.TIMEOUT),
        (34, Status.UNSUPPORTED),
        (31, Status.ERROR),
        (0, Status.ERROR),
    ],
)
def test_fast_downward_exit_codes(code: int, status: Status) -> None:
    proc = ProcessResult(("fd",), Exit.EXITED, code, "", "", 0.1, 0.1)
    assert _verdict(proc).status is status


def test_capabilities_refuse_what_they_do_not_support() -> None:
    absolute = Encoding.native(make_instance(4, 4, 0).task(Formulation.ABSOLUTE))
    res = get_planner("fast-downward:seq-opt-lmcut").solve(absolute, 10)
    assert res.status is Status.UNSUPPORTED and "conditional effects" in res.reason


PLANNERS = [
    pytest.param("fast-downward", marks=[needs_fd, pytest.mark.integration]),
    pytest.param("fast-downward-opt", marks=[needs_fd, pytest.mark.integration]),
    pytest.param("lapkt", marks=[needs_lapkt, pytest.mark.integration]),
]


@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize(("vocabulary", "kind"), VOCABULARIES)
def test_published_problems_are_solved_and_valid(planner: str, vocabulary: str, kind: str) -> None:
    enc = published(vocabulary, kind, "3_4_d1", 2)
    res = plan_and_validate(enc, get_planner(planner), 60)
    assert_reaches_goal(enc, res)
    if planner == "fast-downward-opt":
        assert res.status is Status.SOLVED_OPTIMALLY
        assert res.length == len(plan_exact(enc.task).plan or ())


@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("instance", ["3_8_d1", "7_4_d1"])
def test_published_relative_larger_instances(planner: str, instance: str) -> None:
    enc = published("relative", "simple", instance, 3)
    assert_reaches_goal(enc, plan_and_validate(enc, get_planner(planner), 60))


@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("formulation", list(Formulation))
@pytest.mark.parametrize(("links", "orientations"), [(4, 3), (6, 8), (9, 4)])
def test_grid_instances_are_solved_and_valid(
    planner: str, formulation: Formulation, links: int, orientations: int
) -> None:
    enc = Encoding.native(make_instance(links, orientations, 0).task(formulation))
    res = plan_and_validate(enc, get_planner(planner), 60)
    assert_reaches_goal(enc, res)


@needs_fd
@pytest.mark.integration
def test_fast_downward_proves_unsolvable() -> None:
    enc = Encoding.native(next(e for e in EXAMPLES if e.name == "base-turn-free").task)
    res = get_planner("fast-downward").solve(enc, 30)
    assert res.status is Status.UNSOLVABLE
    assert "unsolvable" in res.reason and res.log


@needs_lapkt
@pytest.mark.integration
def test_lapkt_without_plan_is_an_error_with_its_log() -> None:
    enc = Encoding.native(next(e for e in EXAMPLES if e.name == "base-turn-free").task)
    res = get_planner("lapkt").solve(enc, 30)
    assert res.status is Status.ERROR
    assert "without a plan" in res.reason and "LAPKT_SOLVE_TASK" in res.log


@needs_lapkt
@pytest.mark.integration
def test_lapkt_empty_plan_when_the_goal_holds() -> None:
    task = EXAMPLES[0].task
    trivial = Encoding.native(PlanningTask(task.object, task.initial, Goal.of(task.initial)))
    res = plan_and_validate(trivial, get_planner("lapkt"), 30)
    assert res.status is Status.SOLVED and res.length == 0 and res.valid is True


@pytest.mark.integration
@needs_fd
@needs_lapkt
def test_external_portfolio_returns_a_valid_plan() -> None:
    enc = Encoding.native(make_instance(5, 4, 0).task(Formulation.ABSOLUTE))
    res = plan_and_validate(enc, get_planner("external"), 60)
    assert_reaches_goal(enc, res)
    assert res.planner == "external[fast-downward]"
