"""The vocabulary of a declarative domain description: predicates, literals, action schemas.

A description (``planhrc.pddl.formulations``) is data built from these frozen values; every
other form of the domain is derived from it: the PDDL text (``planhrc.pddl.native``), the TBox's
action schemas (``planhrc.ontology.schemas``), the ABox's static facts and the normative
precondition checks (``planhrc.knowledge.state``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from planhrc.errors import PDDLError

#: A lifted or ground atom: the predicate's PDDL name and its terms (``?``-variables or objects).
Atom = tuple[str, ...]


@dataclass(frozen=True)
class Literal:
    """An atom, asserted or negated; ``=`` is PDDL equality."""

    atom: Atom
    positive: bool = True

    @property
    def predicate(self) -> str:
        """The predicate's PDDL name."""
        return self.atom[0]

    @property
    def arity(self) -> int:
        """The number of terms."""
        return len(self.atom) - 1

    def pddl(self) -> str:
        """``(HasOrientation ?o1 ?j1)`` or ``(not (= ?l1 ?l2))``."""
        text = "(" + " ".join(self.atom) + ")"
        return text if self.positive else f"(not {text})"

    def bind(self, binding: Mapping[str, str]) -> Atom:
        """The atom with its variables replaced by the binding's objects (unbound ones stay)."""
        return (self.atom[0], *(binding.get(t, t) for t in self.atom[1:]))


def pos(*atom: str) -> Literal:
    """An asserted literal."""
    return Literal(atom)


def neg(*atom: str) -> Literal:
    """A negated literal."""
    return Literal(atom, False)


def parse_typed(text: str) -> tuple[tuple[str, str], ...]:
    """``"?l1 ?l2 - Link ?j1 - Joint"`` as ((?l1, Link), (?l2, Link), (?j1, Joint))."""
    out: list[tuple[str, str]] = []
    pending: list[str] = []
    words = text.split()
    i = 0
    while i < len(words):
        if words[i] == "-":
            if i + 1 >= len(words):
                raise PDDLError(f"typed list {text!r} ends with '-'")
            out += [(v, words[i + 1]) for v in pending]
            pending = []
            i += 2
        else:
            pending.append(words[i])
            i += 1
    if pending:
        raise PDDLError(f"typed list {text!r}: {' '.join(pending)} have no type")
    return tuple(out)


@dataclass(frozen=True)
class PredicateDecl:
    """A predicate: its PDDL name and typed parameters; its OWL class and argument mapping.

    ``owl_args`` says which ``argk`` property of the paper's Predicate class holds each PDDL
    argument (HasOrientation keeps the paper's arg1 = Joint while PDDL lists ?o first)."""

    name: str
    parameters: str
    owl_class: str = ""
    owl_args: tuple[int, ...] = ()
    note: str = ""
    paper: bool = False

    @property
    def types(self) -> tuple[str, ...]:
        """The argument types in PDDL order."""
        return tuple(t for _, t in parse_typed(self.parameters))

    @property
    def arity(self) -> int:
        """The number of arguments."""
        return len(self.types)

    @property
    def cls(self) -> str:
        """The OWL class (the PDDL name unless two arities share it)."""
        return self.owl_class or self.name

    @property
    def args(self) -> tuple[int, ...]:
        """Which ``argk`` holds each PDDL argument."""
        return self.owl_args or tuple(range(1, self.arity + 1))

    def pddl(self) -> str:
        """``(Connected ?j - Joint ?l - Link)``."""
        return f"({self.name} {self.parameters})"


@dataclass(frozen=True)
class Conditional:
    """``(forall (vars) (when (and condition) (and effect)))`` (eq. 5, Figure 7)."""

    parameters: str
    condition: tuple[Literal, ...]
    effect: tuple[Literal, ...]

    @property
    def variables(self) -> tuple[tuple[str, str], ...]:
        """The forall's typed variables."""
        return parse_typed(self.parameters)


@dataclass(frozen=True)
class ActionSchema:
    """A lifted action: name, typed parameters, ordered preconditions and effects (eq. 4–5)."""

    name: str
    parameters: str
    precondition: tuple[Literal, ...]
    effect: tuple[Literal, ...] = ()
    conditional: tuple[Conditional, ...] = ()

    @property
    def params(self) -> tuple[tuple[str, str], ...]:
        """The typed parameters in order."""
        return parse_typed(self.parameters)

    def literals(self) -> tuple[Literal, ...]:
        """Every literal the schema mentions, preconditions first."""
        out = [*self.precondition, *self.effect]
        for c in self.conditional:
            out += [*c.condition, *c.effect]
        return tuple(out)

    def binding(self, args: tuple[str, ...]) -> dict[str, str]:
        """Parameters bound to a ground action's arguments (names compared in lower case)."""
        params = self.params
        if len(args) != len(params):
            raise PDDLError(f"{self.name} takes {len(params)} arguments, not {len(args)}")
        return {v: a for (v, _), a in zip(params, args, strict=True)}


@dataclass(frozen=True)
class DomainDescription:
    """One generated domain: its name, predicates and action schemas, in PDDL order."""

    name: str
    predicates: tuple[PredicateDecl, ...]
    actions: tuple[ActionSchema, ...]

    @property
    def requirements(self) -> tuple[str, ...]:
        """What the schemas use: negative literals and equality, conditional effects."""
        reqs = [":strips", ":typing"]
        literals = [lit for a in self.actions for lit in a.literals()]
        if any(not lit.positive or lit.predicate == "=" for lit in literals):
            reqs += [":equality", ":negative-preconditions"]
        if any(a.conditional for a in self.actions):
            reqs.append(":conditional-effects")
        return tuple(reqs)

    def action(self, name: str) -> ActionSchema:
        """The schema of an action name (case-insensitive, as PDDL)."""
        for a in self.actions:
            if a.name.lower() == name.lower():
                return a
        raise PDDLError(
            f"action {name!r} is not one of {self.name}'s: "
            + ", ".join(a.name for a in self.actions)
        )


def render_conditional(c: Conditional) -> str:
    """A conditional effect as the generated domains print it."""
    cond = " ".join(lit.pddl() for lit in c.condition)
    eff = " ".join(lit.pddl() for lit in c.effect)
    return f"(forall ({c.parameters})\n      (when (and {cond})\n        (and {eff})))"


def render_action(a: ActionSchema) -> str:
    """One ``(:action ...)`` block."""
    pre = [lit.pddl() for lit in a.precondition]
    eff = [lit.pddl() for lit in a.effect] + [render_conditional(c) for c in a.conditional]
    return (
        f"  (:action {a.name}\n"
        f"    :parameters ({a.parameters})\n"
        "    :precondition (and\n      " + "\n      ".join(pre) + ")\n"
        "    :effect (and\n      " + "\n      ".join(eff) + "))\n"
    )


def render_domain(d: DomainDescription) -> str:
    """The PDDL domain text of a description."""
    return (
        f"(define (domain {d.name})\n"
        f"  (:requirements {' '.join(d.requirements)})\n"
        "  (:types Link Joint Orientation)\n"
        "  (:predicates\n    "
        + "\n    ".join(p.pddl() for p in d.predicates)
        + ")\n"
        + "".join(render_action(a) for a in d.actions)
        + ")\n"
    )
