"""The planner backend contract, the built-in exact backend, and the entry to the registry."""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from typing import Protocol

from planhrc.model.task import Formulation
from planhrc.pddl.actions import render_plan
from planhrc.pddl.encoding import Encoding
from planhrc.planning.exact import plan_exact
from planhrc.planning.result import Physical, PlanResult, Status

ADL_REQUIREMENTS = frozenset(
    {
        ":strips",
        ":typing",
        ":equality",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":existential-preconditions",
        ":universal-preconditions",
        ":quantified-preconditions",
        ":conditional-effects",
        ":adl",
    }
)

_REQUIREMENTS = re.compile(r"\(:requirements([^)]*)\)", re.IGNORECASE)
_WHEN = re.compile(r"\(\s*when\b", re.IGNORECASE)


@dataclass(frozen=True)
class Capabilities:
    """What a backend supports: formulations, PDDL requirements, conditional effects, optimality."""

    formulations: frozenset[Formulation] = frozenset(Formulation)
    conditional_effects: bool = True
    optimal: bool = False
    published: bool = True
    requirements: frozenset[str] = ADL_REQUIREMENTS

    def unsupported(self, encoding: Encoding) -> str | None:
        """Why the backend cannot take this encoding, or None when it can."""
        if encoding.task is not None and encoding.task.formulation not in self.formulations:
            return f"the {encoding.task.formulation.value} formulation is not supported"
        if not self.published and encoding.kind.startswith("published"):
            return "published PDDL vocabularies are not supported"
        match = _REQUIREMENTS.search(encoding.domain)
        declared = set(match.group(1).lower().split()) if match else set()
        missing = sorted(declared - self.requirements)
        if missing:
            return "PDDL requirements not supported: " + " ".join(missing)
        if not self.conditional_effects and _WHEN.search(encoding.domain):
            return "the domain has conditional effects, which this configuration does not support"
        return None


class PlannerBackend(Protocol):
    """One planner: a name, what it supports, and one method."""

    @property
    def name(self) -> str:
        """The registry name."""
        ...

    @property
    def capabilities(self) -> Capabilities:
        """What the backend supports."""
        ...

    def solve(self, encoding: Encoding, timeout_s: float) -> PlanResult:
        """Plan for the encoding (VAL is applied by the caller)."""
        ...


@dataclass(frozen=True)
class BuiltinPlanner:
    """The exact planner of :mod:`planhrc.planning.exact`: optimal, milliseconds."""

    name: str = "builtin"
    capabilities: Capabilities = field(default_factory=lambda: Capabilities(optimal=True))

    def solve(self, encoding: Encoding, timeout_s: float) -> PlanResult:
        """The optimal plan written in the encoding's vocabulary (feasible when the task is
        physical: the shortest plan whose every state and motion is free of contacts)."""
        task, vocabulary = encoding.task, encoding.vocabulary
        if task is None or vocabulary is None:  # PDDL that does not state an articulated object
            return PlanResult(Status.UNSUPPORTED, self.name, reason=encoding.unsupported)
        if task.geometry is not None:
            return _solve_feasible(self.name, encoding, timeout_s)
        start, cpu0 = time.perf_counter(), time.process_time()
        outcome = plan_exact(task, start + timeout_s)
        elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu0
        if outcome.plan is None:
            return PlanResult(
                Status.TIMEOUT if outcome.timed_out else Status.UNSOLVABLE,
                self.name,
                optimal=None,
                time_s=elapsed,
                cpu_s=cpu,
                reason=outcome.reason,
            )
        actions = render_plan(vocabulary, task.initial, outcome.plan)
        return PlanResult(
            Status.SOLVED_OPTIMALLY,
            self.name,
            outcome.plan,
            actions,
            optimal=True,
            time_s=elapsed,
            cpu_s=cpu,
        )


def _solve_feasible(name: str, encoding: Encoding, timeout_s: float) -> PlanResult:
    """The built-in planner on a physical task: :func:`planhrc.planning.feasible.plan_feasible`."""
    from planhrc.planning.feasible import SearchStatus, plan_feasible

    task, vocabulary = encoding.task, encoding.vocabulary
    assert task is not None and vocabulary is not None and task.geometry is not None
    start, cpu0 = time.perf_counter(), time.process_time()
    out = plan_feasible(task, None, timeout_s)  # numpy only if the search must run
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu0
    status = {
        SearchStatus.OPTIMAL: Status.SOLVED_OPTIMALLY,
        SearchStatus.FOUND: Status.TIMEOUT,
        SearchStatus.TIMEOUT: Status.TIMEOUT,
        SearchStatus.UNSOLVABLE: Status.UNSOLVABLE,
    }[out.status]
    physical = Physical(
        out.plan is not None,
        None if out.plan is not None else (-1 if out.contact is not None else None),
        out.contact,
        out.relaxed_length,
        out.relaxed_feasible,
    )
    plan = out.plan or ()
    actions = render_plan(vocabulary, task.initial, plan) if out.plan else ()
    return PlanResult(
        status,
        name,
        plan,
        actions,
        optimal=True if out.optimal else (None if out.plan is None else False),
        time_s=elapsed,
        cpu_s=cpu,
        reason=out.reason,
        physical=physical if (out.plan is not None or out.contact is not None) else None,
    )


BUILTIN_DESCRIPTION = (
    "exact dynamic programme over the joints, A* over collision-free motions (optimal)"
)
