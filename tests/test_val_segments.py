"""VAL on plans longer than it can read: segments judged from the state VAL itself reached."""

from __future__ import annotations

import pytest

from planhrc.model.task import Formulation
from planhrc.pddl.actions import GroundAction
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.val import SEGMENT_STEPS, validate_plan

from .corpus import make_task

LINKS = 300


@pytest.fixture(scope="module")
def long_plan() -> tuple[Encoding, tuple[GroundAction, ...]]:
    """A 10,764-step optimal plan: 299 joints turned half a turn at 5° resolution."""
    task = make_task(LINKS, 72, [0] * LINKS, [0] + [180] * (LINKS - 1))
    enc = Encoding.native(task)
    result = BuiltinPlanner().solve(enc, 60)
    assert result.length == 299 * 36 > 10_000
    return enc, result.actions


def _swap_angles(a: GroundAction) -> GroundAction:
    """The same rotation with its from/to orientations exchanged: not applicable in that state."""
    return GroundAction(a.name, (*a.args[:3], a.args[4], a.args[3]))


def test_a_plan_over_vals_limit_is_accepted_piecewise(long_plan) -> None:  # type: ignore[no-untyped-def]
    enc, actions = long_plan
    v = validate_plan(enc.domain, enc.problem, actions)
    assert v.valid is True, v.log[-2000:]
    assert "2 segments" in v.note and v.log.count("=== segment") == 2


@pytest.mark.parametrize("step", [100, SEGMENT_STEPS + 500])
def test_a_corrupted_step_in_any_segment_is_rejected(long_plan, step) -> None:  # type: ignore[no-untyped-def]
    enc, actions = long_plan
    bad = list(actions)
    bad[step] = _swap_angles(bad[step])
    v = validate_plan(enc.domain, enc.problem, bad)
    assert v.valid is False
    segment = 1 if step < SEGMENT_STEPS else 2
    if segment == 1:
        assert "segment 1 of 2" in v.note and "precondition" in v.note


def test_a_plan_stopping_short_of_the_goal_is_rejected(long_plan) -> None:  # type: ignore[no-untyped-def]
    enc, actions = long_plan
    assert validate_plan(enc.domain, enc.problem, actions[:-1]).valid is False


def test_vals_own_reader_cannot_judge_it_whole(long_plan) -> None:  # type: ignore[no-untyped-def]
    """The limit the segments work around: one VAL run says 'Bad plan description!'."""
    enc, actions = long_plan
    v = validate_plan(enc.domain, enc.problem, actions, segment_steps=len(actions))
    assert v.valid is None and "could not read the plan" in v.note


def test_a_val_time_out_is_no_verdict_never_false(long_plan) -> None:  # type: ignore[no-untyped-def]
    enc, actions = long_plan
    v = validate_plan(enc.domain, enc.problem, actions, timeout_s=0.001)
    assert v.valid is None and "did not finish" in v.note


@pytest.mark.parametrize("size", [1, 2, 3])
def test_segments_follow_conditional_effects(size: int) -> None:
    """Absolute formulation: VAL's trace of forall/when effects carries the state across."""
    task = make_task(
        6,
        8,
        [0, 45, 90, 0, 315, 0],
        [90, 0, 0, 45, 90, 180],
        formulation=Formulation.ABSOLUTE,
        anchored=True,
    )
    enc = Encoding.native(task)
    result = BuiltinPlanner().solve(enc, 10)
    assert result.length is not None and result.length > 3
    ok = validate_plan(enc.domain, enc.problem, result.actions, segment_steps=size)
    assert ok.valid is True and "segments" in ok.note, ok.log[-2000:]
    actions = list(result.actions)
    actions[-1] = _swap_angles(actions[-1])
    assert validate_plan(enc.domain, enc.problem, actions, segment_steps=size).valid is False
    dup = (*result.actions, result.actions[-1])
    assert validate_plan(enc.domain, enc.problem, dup, segment_steps=size).valid is False
