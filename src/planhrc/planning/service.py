"""Plan and judge: run a backend on an encoding and attach VAL's verdict to the result."""

from __future__ import annotations

import dataclasses

from planhrc.errors import ExternalToolError
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import PlannerBackend
from planhrc.planning.result import Physical, PlanResult, Validation


def plan_and_validate(
    encoding: Encoding,
    backend: PlannerBackend,
    timeout_s: float = 300.0,
    validate: bool = True,
    val_timeout_s: float = 60.0,
) -> PlanResult:
    """The backend's result, with every returned plan checked by VAL (within ``val_timeout_s``)."""
    if validate:  # VAL's supervisor starts while the backend plans
        from planhrc.planning.process import prestart

        prestart()
    result = backend.solve(encoding, timeout_s)
    if not result.has_plan:
        return result
    result = judge_physically(encoding, result)
    if not validate:
        return result
    from planhrc.planning.val import validate_plan  # subprocess machinery: only to validate

    try:
        verdict = validate_plan(encoding.domain, encoding.problem, result.actions, val_timeout_s)
    except ExternalToolError as exc:
        verdict = Validation(None, "", str(exc))
    return dataclasses.replace(result, validation=verdict)


def judge_physically(encoding: Encoding, result: PlanResult) -> PlanResult:
    """Attach the physical verdict to a plan of a physical task: every planner's plan is replayed
    through the contact tests, since PDDL cannot express the geometry (docs/spec.md §8.6)."""
    task = encoding.task
    if task is None or task.geometry is None or result.physical is not None:
        return result
    from planhrc.model.contacts import contact_tests
    from planhrc.planning.feasible import check_plan

    tests = contact_tests(task.object, task.geometry, len(result.plan))
    try:
        check = check_plan(tests, task.initial, result.plan)
    except ValueError as exc:
        return dataclasses.replace(result, physical=Physical(False), reason=str(exc))
    if check is None:
        return dataclasses.replace(result, physical=Physical(True))
    return dataclasses.replace(result, physical=Physical(False, check.index, check.contact))
