"""The paper's published problems (all four vocabularies): solved, VAL-valid, never longer."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from planhrc.model.rotation import replay
from planhrc.pddl.plans import parse_plan
from planhrc.pddl.published import load_encoding
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.result import Status
from planhrc.planning.service import plan_and_validate

PACO = Path(__file__).parent / "fixtures" / "paco"
PROBLEMS = sorted(PACO.glob("problems/*/*/*/*.pddl"))


def _logs() -> dict[str, tuple[int, int]]:
    out = {}
    for f in (PACO / "logs").iterdir():
        for row in csv.DictReader(f.open()):
            out[row["problem"]] = (int(row["np_actions"]), int(row["probe_actions"]))
    return out


LOGS = _logs()


def test_fixture_set_is_complete() -> None:
    assert len(PROBLEMS) == 120 and len(LOGS) == 120


@pytest.mark.parametrize("problem", PROBLEMS, ids=lambda p: p.stem.removeprefix("problem_"))
def test_published_problem(problem: Path) -> None:
    kind = problem.parent.parent.name
    enc = load_encoding(PACO / "domains" / kind / "domain.pddl", problem)
    assert enc.kind == f"published-{kind}"
    result = plan_and_validate(enc, BuiltinPlanner())
    assert result.status is Status.SOLVED_OPTIMALLY
    assert result.valid is True, result.validation.log[-1500:]
    madagascar, probe = LOGS[problem.stem.removeprefix("problem_")]
    assert result.length is not None and result.length <= min(madagascar, probe)
    assert enc.task.goal.satisfied_by(replay(enc.task.initial, result.plan)[-1])
    # Written back in the file's own vocabulary: the actions parse and interpret to the plan.
    text = "\n".join(str(a) for a in result.actions)
    assert tuple(enc.vocabulary.interpret(a) for a in parse_plan(text)) == result.plan
    assert all(a.name in ("increase_angle", "decrease_angle") for a in result.actions)
