"""The step-by-step cursor and the lazy expected states agree with the simulator everywhere."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planhrc.errors import InvalidValueError
from planhrc.execution.monitor import _applicable
from planhrc.knowledge.state import (
    precondition_facts,
    preconditions_along,
    state_of,
    states_along,
)
from planhrc.model.chain import ChainState, ExpectedStates
from planhrc.model.configuration import Frame
from planhrc.model.orientations import JointLimits
from planhrc.model.rotation import (
    Direction,
    MovingSide,
    Rotation,
    apply_rotation,
    can_apply,
    replay,
)
from planhrc.planning.exact import plan_exact

from .corpus import make_task
from .strategies import tasks


@given(tasks(min_links=1, max_links=8, max_orient=8))
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_cursor_and_expected_states_match_apply_rotation(task) -> None:  # type: ignore[no-untyped-def]
    out = plan_exact(task)
    if out.plan is None:
        return
    expected = [task.initial]
    for r in out.plan:
        expected.append(apply_rotation(expected[-1], r))
    lazy = ExpectedStates(task.initial, out.plan)
    assert len(lazy) == len(expected)
    assert list(lazy) == expected
    assert [lazy[i] for i in range(len(lazy))] == expected
    assert lazy[-1] == lazy.final == expected[-1]
    cursor = ChainState(task.initial)
    for r, before in zip(out.plan, expected, strict=False):
        n = task.object.n
        assert [cursor.relative(k) for k in range(1, n + 1)] == list(before.relative_indices())
        if task.object.orientations.is_group:
            want = before.to(Frame.ABSOLUTE).indices
            assert [cursor.absolute(k) for k in range(1, n + 1)] == list(want)
        cursor.apply(r)


def test_a_step_past_a_limit_is_refused_by_cursor_and_states() -> None:
    task = make_task(2, 4, [0, 90], [0, 0], limits=[None, JointLimits.parse("-90:90")])
    up = Rotation(2, Direction.CLOCKWISE, MovingSide.DOWNSTREAM)
    cursor = ChainState(task.initial)
    assert cursor.room(up) == 0 and not cursor.can_apply(up)
    with pytest.raises(InvalidValueError, match="past its limit"):
        cursor.apply(up)
    with pytest.raises(InvalidValueError, match="step 1"):
        ExpectedStates(task.initial, [up])


@given(tasks(min_links=1, max_links=8, max_orient=8))
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_facts_along_a_plan_are_the_per_state_facts(task) -> None:  # type: ignore[no-untyped-def]
    """The knowledge base's shared-piece construction gives exactly the per-step answers."""
    out = plan_exact(task)
    if out.plan is None:
        return
    states = replay(task.initial, out.plan)
    f = task.formulation
    assert states_along(states, f) == tuple(state_of(c, f) for c in states)
    assert preconditions_along(task.initial, out.plan, f) == tuple(
        precondition_facts(r, s, f) for r, s in zip(out.plan, states, strict=False)
    )


@given(tasks(min_links=2, max_links=6, max_orient=8), st.data())
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_monitor_s_applicability_is_the_step_by_step_one(task, data) -> None:  # type: ignore[no-untyped-def]
    moves = [Rotation(k, d) for k in range(1, task.object.n + 1) for d in Direction]
    moves += [
        Rotation(k, d, MovingSide.UPSTREAM) for k in range(2, task.object.n + 1) for d in Direction
    ]
    rotation = data.draw(st.sampled_from(moves))
    steps = data.draw(st.integers(0, task.object.orientations.size + 1))
    config, ok = task.initial, True
    for _ in range(steps):
        if not can_apply(config, rotation):
            ok = False
            break
        config = apply_rotation(config, rotation)
    assert _applicable(task.initial, rotation, steps) is ok
