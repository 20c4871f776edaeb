"""The built-in exact planner: optimal (against BFS), VAL-valid, reaching the goal when replayed."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings

from planhrc.model.rotation import replay
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.exact import plan_exact
from planhrc.planning.quality import plan_quality
from planhrc.planning.result import Status
from planhrc.planning.service import plan_and_validate

from .bfs import bfs_length
from .corpus import EXAMPLES
from .strategies import tasks


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: e.name)
def test_corpus_optimal_lengths(example) -> None:  # type: ignore[no-untyped-def]
    out = plan_exact(example.task)
    if example.optimal is None:
        assert out.plan is None and out.reason
        return
    assert out.plan is not None and len(out.plan) == example.optimal
    assert bfs_length(example.task) == example.optimal
    result = plan_and_validate(Encoding.native(example.task), BuiltinPlanner())
    assert result.status is Status.SOLVED_OPTIMALLY and result.valid is True, result.validation.log


def test_unsolvable_base_turn_says_why() -> None:
    task = next(e.task for e in EXAMPLES if e.name == "base-turn-free")
    result = BuiltinPlanner().solve(Encoding.native(task), 10)
    assert result.status is Status.UNSOLVABLE
    assert "base link l1" in result.reason and "--upstream" in result.reason


@given(tasks(min_links=1, max_links=4, max_orient=6))
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_exact_is_as_short_as_breadth_first_search(task) -> None:  # type: ignore[no-untyped-def]
    out = plan_exact(task)
    best = bfs_length(task)
    if best is None:
        assert out.plan is None
        return
    assert out.plan is not None and len(out.plan) == best
    assert task.goal.satisfied_by(replay(task.initial, out.plan)[-1])


@given(tasks(min_links=3, max_links=20, max_orient=12))
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_val_accepts_and_the_simulator_reaches_the_goal(task) -> None:  # type: ignore[no-untyped-def]
    enc = Encoding.native(task)
    result = plan_and_validate(enc, BuiltinPlanner())
    if not result.status.solved:
        assert result.status is Status.UNSOLVABLE and result.reason
        return
    assert result.valid is True, result.validation.log[-2000:]
    final = replay(task.initial, result.plan)[-1]
    assert task.goal.satisfied_by(final)
    # Every plan step interprets back to the same rotation (vocabulary round trip).
    assert tuple(enc.vocabulary.interpret(a) for a in result.actions) == result.plan


@given(tasks(min_links=3, max_links=12, max_orient=12))
@settings(max_examples=150, deadline=None)
def test_steps_on_one_joint_stay_together(task) -> None:  # type: ignore[no-untyped-def]
    """H4: every joint is worked in one block (unless limits force interleaving)."""
    out = plan_exact(task)
    if out.plan is None or task.object.bounded:
        return
    q = plan_quality(out.plan)
    assert q.runs == q.joints_touched
