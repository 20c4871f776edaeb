"""An encoding: a task, the PDDL texts that state it, and the vocabulary its plans use."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from planhrc.model.task import PlanningTask
from planhrc.pddl.actions import NativeVocabulary, Vocabulary


@dataclass(frozen=True)
class GivenTexts:
    """Texts read from files or made by a knowledge base."""

    domain: str
    problem: str


@dataclass(frozen=True)
class NativeTexts:
    """The generated PDDL of a task, rendered when first read: planning with the built-in planner
    and no VAL needs no text, so ``plan --no-validate`` loads no domain description."""

    task: PlanningTask

    @cached_property
    def domain(self) -> str:
        """The formulation's domain (Figure 6 or 7 with the task's options)."""
        from planhrc.pddl.native import DomainOptions, generate_domain

        return generate_domain(DomainOptions.of(self.task))

    @cached_property
    def problem(self) -> str:
        """The task's problem."""
        from planhrc.pddl.native import generate_problem

        return generate_problem(self.task)


@dataclass(frozen=True)
class Encoding:
    """What a planner is given (domain, problem) and how its plan maps back to rotations.

    Any PDDL pair is an encoding; ``task`` and ``vocabulary`` are None when the files do not
    state an articulated-object task (``unsupported`` then says why), and plans stay ground
    actions in the file's own names.
    """

    task: PlanningTask | None
    texts: GivenTexts | NativeTexts
    vocabulary: Vocabulary | None
    kind: str = "native"
    unsupported: str = ""
    trivial: bool | None = None  # does the goal hold initially (None: ask the task)

    def __post_init__(self) -> None:
        if not isinstance(self.texts, GivenTexts | NativeTexts):  # the pre-texts signature
            raise TypeError(
                "Encoding(task, texts, vocabulary, ...) takes GivenTexts or NativeTexts; for a "
                "domain and a problem as text use Encoding.of_texts(task, domain, problem, ...)"
            )

    @property
    def domain(self) -> str:
        """The domain's PDDL text."""
        return self.texts.domain

    @property
    def problem(self) -> str:
        """The problem's PDDL text."""
        return self.texts.problem

    @classmethod
    def of_texts(
        cls,
        task: PlanningTask | None,
        domain: str,
        problem: str,
        vocabulary: Vocabulary | None,
        kind: str = "native",
        unsupported: str = "",
        trivial: bool | None = None,
    ) -> Encoding:
        """An encoding of given texts (read from files, or queried from a knowledge base)."""
        return cls(task, GivenTexts(domain, problem), vocabulary, kind, unsupported, trivial)

    def goal_holds_initially(self) -> bool:
        """True when the empty plan solves the task (or that cannot be decided from the files)."""
        if self.task is not None:
            return self.task.goal.satisfied_by(self.task.initial)
        return self.trivial is not False

    @classmethod
    def native(cls, task: PlanningTask) -> Encoding:
        """A task's generated PDDL (docs/spec.md §3), its texts rendered when first read."""
        return cls(
            task, NativeTexts(task), NativeVocabulary(task), f"native-{task.formulation.value}"
        )
