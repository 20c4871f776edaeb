"""The shortest physically feasible plan (SPEC §8): A* over configurations, exact lower bounds.

Search (docs/feasibility.md): the collision-ignoring optimum of :mod:`planhrc.planning.exact` is a
lower bound on every feasible plan, so when its own plan is feasible it is returned at once, proven
optimal. Otherwise A* searches the configurations with unit step costs and a consistent heuristic
(``Bound``: the per-joint — or, for absolute goals, per-group — step distances, which is the
collision-ignoring optimum itself for downstream-only rotations), with depth-first tie-breaking and
lazy edge evaluation: a motion is checked for contact only when its end is taken off the open list,
which keeps A*'s optimality (the search is A* on the graph of feasible motions, whose infeasible
edges are discovered before they are used). A plan is proven optimal when A* pops it; when the
budget runs out, a greedy search supplies the best feasible plan it finds, marked not proven.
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
