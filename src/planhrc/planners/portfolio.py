"""A portfolio of backends: the first VAL-valid plan in order, or the shortest valid one in time.

Members run one after another, each with the time still left of the limit: ``first`` stops at the
first plan VAL accepts; ``shortest`` runs them all and keeps the shortest VAL-valid plan. (One at a
time: the machine's cores stay with the planner that runs, and no process is forked from threads.)
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum

from planhrc.errors import ExternalToolError, PlannerError
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import Capabilities, PlannerBackend
from planhrc.planning.result import PlanResult, Status, Validation
from planhrc.planning.val import validate_plan


class Mode(StrEnum):
    """How a portfolio picks its plan."""

    FIRST = "first"
    SHORTEST = "shortest"


def _judged(result: PlanResult, encoding: Encoding) -> PlanResult:
    if not result.status.solved or result.validation.valid is not None:
        return result
    try:
        verdict = validate_plan(encoding.domain, encoding.problem, result.actions)
    except ExternalToolError as exc:
        verdict = Validation(None, "", str(exc))
    return dataclasses.replace(result, validation=verdict)


def _combined_capabilities(members: Sequence[PlannerBackend]) -> Capabilities:
    caps = [m.capabilities for m in members]
    formulations = frozenset().union(*(c.formulations for c in caps))
    return Capabilities(
        formulations=formulations,
        conditional_effects=any(c.conditional_effects for c in caps),
        optimal=False,
        published=any(c.published for c in caps),
        requirements=frozenset().union(*(c.requirements for c in caps)),
    )


@dataclass(frozen=True)
class Portfolio:
    """Several backends behind one name."""

    name: str
    members: tuple[PlannerBackend, ...]
    mode: Mode = Mode.FIRST
    capabilities: Capabilities = field(init=False)

    def __post_init__(self) -> None:
        if not self.members:
            raise PlannerError(f"portfolio {self.name!r} has no members")
        object.__setattr__(self, "capabilities", _combined_capabilities(self.members))

    def solve(self, encoding: Encoding, timeout_s: float) -> PlanResult:
        """The chosen member's result (named portfolio[member]), with every member's log."""
        start = time.perf_counter()
        results = self._run(encoding, timeout_s, start)
        wall = time.perf_counter() - start
        log = "\n".join(f"=== {r.planner}: {r.status.value} {r.reason}\n{r.log}" for r in results)
        valid = [r for r in results if r.status.solved and r.valid is True]
        if valid:
            best = min(valid, key=lambda r: len(r.plan)) if self.mode is Mode.SHORTEST else valid[0]
            return dataclasses.replace(
                best, planner=f"{self.name}[{best.planner}]", time_s=wall, log=log
            )
        reasons = "; ".join(f"{r.planner}: {r.status.value} {r.reason}".strip() for r in results)
        status = _worst_status(results)
        return PlanResult(
            status,
            self.name,
            time_s=wall,
            cpu_s=sum(r.cpu_s for r in results),
            reason=f"no VAL-valid plan ({reasons})",
            log=log,
        )

    def _run(self, encoding: Encoding, timeout_s: float, start: float) -> list[PlanResult]:
        results = []
        for member in self.members:
            left = timeout_s - (time.perf_counter() - start)
            if left <= 0:
                results.append(PlanResult(Status.TIMEOUT, member.name, reason="no time left"))
                continue
            result = _judged(member.solve(encoding, left), encoding)
            results.append(result)
            if self.mode is Mode.FIRST and result.status.solved and result.valid is True:
                break
        return results


def _worst_status(results: Sequence[PlanResult]) -> Status:
    statuses = {r.status for r in results}
    for status in (Status.UNSOLVABLE, Status.TIMEOUT, Status.MEMOUT, Status.UNSUPPORTED):
        if status in statuses:
            return status
    return Status.ERROR
