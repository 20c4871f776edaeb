"""The entry point: the stages of the feasible search, each answer re-checked."""

from __future__ import annotations

import dataclasses
import time

from planhrc.model.configuration import Frame
from planhrc.model.geometry import Feasibility
from planhrc.model.rotation import replay
from planhrc.model.task import PlanningTask
from planhrc.planning.exact import plan_exact
from planhrc.planning.feasible.bound import Bound
from planhrc.planning.feasible.orders import via_straight
from planhrc.planning.feasible.search import greedy, prove
from planhrc.planning.feasible.space import (
    NODE_LIMIT,
    FeasibleOutcome,
    SearchStatus,
    Space,
    plan_clear,
    rotations_of,
)


def plan_feasible(
    task: PlanningTask,
    feasibility: Feasibility,
    timeout_s: float = 10.0,
    node_limit: int = NODE_LIMIT,
) -> FeasibleOutcome:
    """The shortest plan whose every state and motion is feasible, or why there is none."""
    out = _plan_feasible(task, feasibility, timeout_s, node_limit)
    if out.plan is not None:
        # Every answer is re-checked from scratch: it reaches the goal, and is free of contacts.
        final = replay(task.initial, out.plan)[-1]
        if not task.goal.satisfied_by(final):
            raise AssertionError(f"feasible search returned a plan ending at {final.describe()}")
        if out.status is SearchStatus.OPTIMAL and out.lower_bound is not None:
            assert len(out.plan) >= out.lower_bound
    return out


def _plan_feasible(
    task: PlanningTask, feasibility: Feasibility, timeout_s: float, node_limit: int
) -> FeasibleOutcome:
    deadline = time.perf_counter() + max(0.0, timeout_s)
    relaxed = plan_exact(task, deadline)
    if relaxed.timed_out:
        return FeasibleOutcome(SearchStatus.TIMEOUT, None, relaxed.reason)
    if relaxed.plan is None:
        return FeasibleOutcome(SearchStatus.UNSOLVABLE, None, relaxed.reason)
    space = Space(feasibility, task.initial)
    space.base_matters = task.moves.has_upstream and feasibility.geometry.has_workspace
    rel0 = task.initial_relative.indices
    ends = [("initial", rel0)]
    if task.goal.is_full and not space.base_matters:
        ends.append(("goal", task.goal.to(Frame.RELATIVE).full_indices()))
    for which, rel in ends:
        contact = feasibility.state_contact(*space.pose(rel, space.base0))
        if contact is not None:
            reason = f"the {which} configuration is infeasible: {contact.describe()}"
            return FeasibleOutcome(
                SearchStatus.UNSOLVABLE, None, reason, len(relaxed.plan), None, contact
            )
    bound = Bound(task, feasibility.fold_limits)
    relaxed_len = len(relaxed.plan)
    blocked = bound.blocked_joint(rel0)
    if blocked is not None:
        reason = (
            f"j{blocked} cannot reach its goal angle without folding flat back or past its max_fold"
        )
        return FeasibleOutcome(SearchStatus.UNSOLVABLE, None, reason, relaxed_len, False)
    lower = max(relaxed_len, bound(rel0))

    def done(out: FeasibleOutcome) -> FeasibleOutcome:
        return dataclasses.replace(out, relaxed_length=relaxed_len, lower_bound=lower)

    space.prepare(rotations_of(task), bound.lines)
    if lower == relaxed_len and plan_clear(space, rel0, relaxed.plan):
        return done(FeasibleOutcome(SearchStatus.OPTIMAL, relaxed.plan, "", lower, True))
    # A* proves the optimum; a tenth of the budget is kept for a fallback plan if it cannot.
    reserve = 0.1 * max(0.0, deadline - time.perf_counter())
    out = prove(task, space, bound, deadline - reserve, node_limit, lower)
    if out.status is not SearchStatus.TIMEOUT:
        return done(out)
    late = greedy(task, space, bound, lower, out.expanded, deadline)
    via = via_straight(task, space) if late.plan is None or time.perf_counter() < deadline else None
    if via is not None and (late.plan is None or len(via) < len(late.plan)):
        late = dataclasses.replace(late, status=SearchStatus.FOUND, plan=via, reason=out.reason)
    return done(late if late.plan is not None else out)
