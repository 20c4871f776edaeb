"""The unit programme (planning/units.py) against the joint-by-joint one and brute force."""

from __future__ import annotations

import random
from unittest import mock

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planhrc.bench.scale import OPTIONS, random_task
from planhrc.model.chain import ChainState
from planhrc.model.task import PlanningTask
from planhrc.planning import coupled, units
from planhrc.planning.exact import _normalize, _schedule
from planhrc.planning.targets import Targets

from .bfs import bfs_length
from .strategies import tasks


def _length(counts: dict[int, tuple[int, int]] | None) -> int | None:
    return None if counts is None else sum(abs(d) + abs(u) for d, u in counts.values())


def _reaches(task: PlanningTask, counts: dict[int, tuple[int, int]]) -> bool:
    _normalize(counts, task)
    state = ChainState(task.initial_relative)
    for r in _schedule(task, counts):
        state.apply(r)
    return task.goal.satisfied_by(state.configuration(task.goal.frame))


@given(tasks(min_links=2, max_links=5, max_orient=6))
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_units_are_as_short_as_breadth_first_search(task: PlanningTask) -> None:
    targets = Targets.of(task)
    if not units.applies(task, targets):
        return
    counts = units.solve_units(task, targets)
    assert _length(counts) == bfs_length(task)
    assert counts is None or _reaches(task, counts)


@given(tasks(min_links=2, max_links=40, max_orient=24))
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_units_match_the_joint_programme_on_long_chains(task: PlanningTask) -> None:
    targets = Targets.of(task)
    if not units.applies(task, targets) or not (task.moves.upstream or targets.absolute):
        return
    counts = units.solve_units(task, targets)
    assert _length(counts) == _length(coupled.solve_coupled(task, targets))
    assert counts is None or _reaches(task, counts)


@given(tasks(min_links=2, max_links=40, max_orient=24))
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_free_step_shortcut_and_the_programme_agree(task: PlanningTask) -> None:
    """When the units' free upstream counts cover every residue the programme is skipped; the
    programme itself (the shortcut switched off) must find the same length."""
    targets = Targets.of(task)
    circular_base = task.object.ranges[0].circular  # the shortcut's case: Σu on a ring
    if not units.applies(task, targets) or not task.moves.upstream or not circular_base:
        return
    m = task.object.orientations.size
    parts = units.units_of(task, targets)
    quick = None if parts is None else units._within_free_steps(task, targets, parts, m)
    with mock.patch.object(units, "_within_free_steps", lambda *_: None):
        full = units.solve_units(task, targets)
    if quick is not None:
        assert _length(quick) == _length(full)
        assert _reaches(task, quick)


def test_every_benchmark_option_takes_the_unit_programme() -> None:
    rng = random.Random(3)
    for opt in OPTIONS:
        task = random_task(rng, 30, 24, opt)
        targets = Targets.of(task)
        assert units.applies(task, targets), opt.label
        if task.moves.upstream or targets.absolute:
            counts = units.solve_units(task, targets)
            assert _length(counts) == _length(coupled.solve_coupled(task, targets)), opt.label


@given(
    st.integers(-40, 40),
    st.integers(-40, 40),
    st.integers(0, 11),
    st.sampled_from([1, 5, 12]),
    st.integers(-60, 60),
)
def test_span_nearest_is_the_closest_member(
    lo: int, width: int, res: int, period: int, x: int
) -> None:
    hi = lo + abs(width)
    span = units.Span(lo, hi, res % period, period)
    members = [a for a in range(lo, hi + 1) if (a - span.res) % period == 0]
    got = span.nearest(x)
    if not members:
        assert got is None
        return
    assert got in members and abs(got - x) == min(abs(a - x) for a in members)


@given(
    st.lists(st.tuples(st.integers(-6, 0), st.integers(0, 6)), min_size=1, max_size=5),
    st.booleans(),
    st.integers(-30, 30),
    st.integers(-30, 30),
)
def test_split_meets_both_bounds(
    bounds: list[tuple[int, int]], circular: bool, a: int, u: int
) -> None:
    if circular:
        bounds[0] = (-units.BIG, units.BIG)
    lo, hi = sum(b[0] for b in bounds), sum(b[1] for b in bounds)
    if not lo <= a <= hi:
        return
    unit = units.Unit(tuple(range(2, 2 + len(bounds))), tuple(bounds), units.Span(lo, hi, 0, 1))
    parts = units.split(unit, a, u)
    assert sum(d - v for d, v in parts) == a and sum(v for _, v in parts) == u
    assert sum(abs(d) for d, _ in parts) == abs(a + u) and sum(abs(v) for _, v in parts) == abs(u)
    assert all(b[0] <= d - v <= b[1] for (d, v), b in zip(parts, bounds, strict=True))
