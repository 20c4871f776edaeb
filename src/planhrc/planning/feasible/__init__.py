"""The shortest physically feasible plan (docs/spec.md §8.6): A* over configurations, exact bounds.

Search (docs/feasibility.md): the collision-ignoring optimum of :mod:`planhrc.planning.exact` and
the fold-cut bound (each joint's distance along its ring cut at the fold, :mod:`.bound`) are lower
bounds on every feasible plan, so when the DP's own plan is feasible and as long as the bound it
is returned at once, proven optimal. Otherwise two resumable A* searches, from the start and from
a full goal back, take turns (:func:`.search.prove`), with the fold-cut bound as their consistent
heuristic and lazy edge evaluation: a motion is tested for contact only when its end is taken off
the open list (:mod:`.motion`: a cheap filter, the exact sweep, pair verdicts cached by relative
pose), which keeps A*'s optimality. A plan is proven optimal when a search takes it off its open
list; when the budget runs out, a greedy search supplies a feasible plan, marked not proven.

The public names load on first use: checking the DP's plan on a small object needs no numpy
(:mod:`planhrc.model.contacts`), the search does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planhrc.lazy import lazy_getattr

if TYPE_CHECKING:
    from planhrc.planning.feasible.outcome import (
        NODE_LIMIT,
        FeasibleOutcome,
        SearchStatus,
        StepCheck,
    )
    from planhrc.planning.feasible.planner import plan_feasible
    from planhrc.planning.feasible.walk import check_plan

_HOME = {
    "NODE_LIMIT": "planhrc.planning.feasible.outcome",
    "FeasibleOutcome": "planhrc.planning.feasible.outcome",
    "SearchStatus": "planhrc.planning.feasible.outcome",
    "StepCheck": "planhrc.planning.feasible.outcome",
    "check_plan": "planhrc.planning.feasible.walk",
    "plan_feasible": "planhrc.planning.feasible.planner",
}
__all__ = [
    "NODE_LIMIT",
    "FeasibleOutcome",
    "SearchStatus",
    "StepCheck",
    "check_plan",
    "plan_feasible",
]

__getattr__ = lazy_getattr(__name__, _HOME)
