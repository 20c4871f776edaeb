"""An encoding: a task, the PDDL texts that state it, and the vocabulary its plans use."""

from __future__ import annotations

from dataclasses import dataclass

from planhrc.model.task import PlanningTask
from planhrc.pddl.actions import Vocabulary
from planhrc.pddl.native import DomainOptions, NativeVocabulary, generate_domain, generate_problem


@dataclass(frozen=True)
class Encoding:
    """What a planner is given (domain, problem) and how its plan maps back to rotations.

    Any PDDL pair is an encoding; ``task`` and ``vocabulary`` are None when the files do not
    state an articulated-object task (``unsupported`` then says why), and plans stay ground
    actions in the file's own names.
    """

    task: PlanningTask | None
    domain: str
    problem: str
    vocabulary: Vocabulary | None
    kind: str = "native"
    unsupported: str = ""
    trivial: bool | None = None  # does the goal hold initially (None: ask the task)

    def goal_holds_initially(self) -> bool:
        """True when the empty plan solves the task (or that cannot be decided from the files)."""
        if self.task is not None:
            return self.task.goal.satisfied_by(self.task.initial)
        return self.trivial is not False

    @classmethod
    def native(cls, task: PlanningTask) -> Encoding:
        """The generated PDDL of SPEC §3 for a task."""
        return cls(
            task,
            generate_domain(DomainOptions.of(task)),
            generate_problem(task),
            NativeVocabulary(task),
            f"native-{task.formulation.value}",
        )
