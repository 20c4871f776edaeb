"""Planning: tasks, the exact and feasible planners, VAL, results (docs/spec.md §3, §8.6)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planhrc.lazy import lazy_getattr

if TYPE_CHECKING:
    from planhrc.model.task import Formulation, PlanningTask
    from planhrc.planning.backend import BuiltinPlanner, PlannerBackend
    from planhrc.planning.exact import plan_exact
    from planhrc.planning.result import PlanResult, Status
    from planhrc.planning.service import plan_and_validate
    from planhrc.planning.val import validate_plan

#: Where each public name lives; imported on first use, so that importing one module of
#: the package does not load the others.
_HOME = {
    "BuiltinPlanner": "planhrc.planning.backend",
    "PlannerBackend": "planhrc.planning.backend",
    "plan_exact": "planhrc.planning.exact",
    "PlanResult": "planhrc.planning.result",
    "Status": "planhrc.planning.result",
    "plan_and_validate": "planhrc.planning.service",
    "validate_plan": "planhrc.planning.val",
    "Formulation": "planhrc.model.task",
    "PlanningTask": "planhrc.model.task",
}
__all__ = [
    "BuiltinPlanner",
    "Formulation",
    "PlanResult",
    "PlannerBackend",
    "PlanningTask",
    "Status",
    "plan_and_validate",
    "plan_exact",
    "validate_plan",
]


__getattr__ = lazy_getattr(__name__, _HOME)
