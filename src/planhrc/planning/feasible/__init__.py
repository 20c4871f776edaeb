"""The shortest physically feasible plan (SPEC §8): A* over configurations, exact lower bounds.

Search (docs/feasibility.md): the collision-ignoring optimum of :mod:`planhrc.planning.exact` and
the fold-cut bound (each joint's distance along its ring cut at the fold, :mod:`.bound`) are lower
bounds on every feasible plan, so when the DP's own plan is feasible and as long as the bound it
is returned at once, proven optimal. Otherwise two resumable A* searches, from the start and from
a full goal back, take turns (:func:`.search.prove`), with the fold-cut bound as their consistent
heuristic and lazy edge evaluation: a motion is tested for contact only when its end is taken off
the open list (:mod:`.motion`: a cheap filter, the exact sweep, pair verdicts cached by relative
pose), which keeps A*'s optimality. A plan is proven optimal when a search takes it off its open
list; when the budget runs out, a greedy search supplies a feasible plan, marked not proven.
"""

from planhrc.planning.feasible.planner import plan_feasible
from planhrc.planning.feasible.space import (
    NODE_LIMIT,
    FeasibleOutcome,
    SearchStatus,
    StepCheck,
    check_plan,
)

__all__ = [
    "NODE_LIMIT",
    "FeasibleOutcome",
    "SearchStatus",
    "StepCheck",
    "check_plan",
    "plan_feasible",
]
