"""Old import path of the planning task: ``PlanningTask`` and ``Formulation`` live in
``planhrc.model.task`` (below ``pddl``, which states them); this module re-exports them."""

from planhrc.model.task import Formulation, PlanningTask

__all__ = ["Formulation", "PlanningTask"]
