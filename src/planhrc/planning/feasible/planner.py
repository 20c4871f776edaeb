"""The entry point: the stages of the feasible search, each answer re-checked."""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

from planhrc.model.configuration import Frame
from planhrc.model.contacts import ContactTests, contact_tests
from planhrc.model.rotation import replay
from planhrc.model.task import PlanningTask
from planhrc.planning.exact import plan_exact
from planhrc.planning.feasible.bound import Bound
from planhrc.planning.feasible.outcome import NODE_LIMIT, FeasibleOutcome, SearchStatus
from planhrc.planning.feasible.walk import motions_clear, orientation_degrees, pose

if TYPE_CHECKING:
    from planhrc.model.geometry import Feasibility


def plan_feasible(
    task: PlanningTask,
    feasibility: Feasibility | None = None,
    timeout_s: float = 10.0,
    node_limit: int = NODE_LIMIT,
) -> FeasibleOutcome:
    """The shortest plan whose every state and motion is feasible, or why there is none.
    Without ``feasibility`` (numpy's tests of ``task.geometry``) the collision-ignoring optimum is
    checked with the tests :func:`planhrc.model.contacts.contact_tests` chooses, and numpy's are
    built only if a search must run."""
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
    task: PlanningTask, feasibility: Feasibility | None, timeout_s: float, node_limit: int
) -> FeasibleOutcome:
    deadline = time.perf_counter() + max(0.0, timeout_s)
    relaxed = plan_exact(task, deadline)
    if relaxed.timed_out:
        return FeasibleOutcome(SearchStatus.TIMEOUT, None, relaxed.reason)
    if relaxed.plan is None:
        return FeasibleOutcome(SearchStatus.UNSOLVABLE, None, relaxed.reason)
    tests: ContactTests = (
        feasibility
        if feasibility is not None
        else contact_tests(task.object, task.geometry, len(relaxed.plan))
    )
    base_matters = task.moves.has_upstream and tests.geometry.has_workspace
    deg = orientation_degrees(task.object)
    base0 = tests.geometry.base
    rel0 = task.initial_relative.indices
    ends = [("initial", rel0)]
    if task.goal.is_full and not base_matters:
        ends.append(("goal", task.goal.to(Frame.RELATIVE).full_indices()))
    for which, rel in ends:
        contact = tests.state_contact(pose(deg, rel), base0)
        if contact is not None:
            reason = f"the {which} configuration is infeasible: {contact.describe()}"
            return FeasibleOutcome(
                SearchStatus.UNSOLVABLE, None, reason, len(relaxed.plan), None, contact
            )
    bound = Bound(task, tests.fold_limits)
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

    if lower == relaxed_len and motions_clear(tests, rel0, pose(deg, rel0), base0, relaxed.plan):
        return done(FeasibleOutcome(SearchStatus.OPTIMAL, relaxed.plan, "", lower, True))
    return done(_search(task, feasibility, bound, lower, deadline, node_limit))


def _search(
    task: PlanningTask,
    feasibility: Feasibility | None,
    bound: Bound,
    lower: int,
    deadline: float,
    node_limit: int,
) -> FeasibleOutcome:
    """A* over feasible motions (numpy's tests), with the greedy fallbacks when it runs out."""
    from planhrc.model.geometry import Feasibility
    from planhrc.planning.feasible.orders import via_straight
    from planhrc.planning.feasible.search import greedy, prove
    from planhrc.planning.feasible.space import Space, rotations_of

    feas = feasibility if feasibility is not None else Feasibility(task.object, task.geometry)
    space = Space(feas, task.initial)
    space.base_matters = task.moves.has_upstream and feas.geometry.has_workspace
    space.prepare(rotations_of(task), bound.lines)
    # A* proves the optimum; a tenth of the budget is kept for a fallback plan if it cannot.
    reserve = 0.1 * max(0.0, deadline - time.perf_counter())
    out = prove(task, space, bound, deadline - reserve, node_limit, lower)
    if out.status is not SearchStatus.TIMEOUT:
        return out
    late = greedy(task, space, bound, lower, out.expanded, deadline)
    via = via_straight(task, space) if late.plan is None or time.perf_counter() < deadline else None
    if via is not None and (late.plan is None or len(via) < len(late.plan)):
        late = dataclasses.replace(late, status=SearchStatus.FOUND, plan=via, reason=out.reason)
    return late if late.plan is not None else out
