"""Plan and judge: run a backend on an encoding and attach VAL's verdict to the result."""

from __future__ import annotations

import dataclasses

from planhrc.errors import ExternalToolError
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import PlannerBackend
from planhrc.planning.result import PlanResult, Validation
from planhrc.planning.val import validate_plan


def plan_and_validate(
    encoding: Encoding, backend: PlannerBackend, timeout_s: float = 300.0, validate: bool = True
) -> PlanResult:
    """The backend's result, with every returned plan checked by VAL."""
    result = backend.solve(encoding, timeout_s)
    if not result.status.solved or not validate:
        return result
    try:
        verdict = validate_plan(encoding.domain, encoding.problem, result.actions)
    except ExternalToolError as exc:
        verdict = Validation(None, "", str(exc))
    return dataclasses.replace(result, validation=verdict)
