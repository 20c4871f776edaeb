"""PDDL input checked as a planner's front end would, before any planner sees it.

Refused, each with the file and line: a requirement no PDDL version defines, a problem whose
``(:domain ...)`` names another domain, an object used in ``:init`` or ``:goal`` that neither the
problem's ``:objects`` nor the domain's ``:constants`` declare, an object of a type the domain
does not declare, a predicate the domain does not declare, an atom with another number of
arguments than its predicate's, and an argument of the wrong type (:mod:`planhrc.pddl.signatures`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from planhrc.errors import PDDLError
from planhrc.pddl.sexpr import Atom, SList, parse_sexpr, render
from planhrc.pddl.signatures import DomainTypes, Types, check_atom, check_objects, typed_list

#: Every requirement flag of PDDL 1.2 to 3.1 (and the IPC's :action-costs).
KNOWN_REQUIREMENTS = frozenset(
    [
        ":strips",
        ":typing",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":equality",
        ":existential-preconditions",
        ":universal-preconditions",
        ":quantified-preconditions",
        ":conditional-effects",
        ":fluents",
        ":numeric-fluents",
        ":object-fluents",
        ":adl",
        ":durative-actions",
        ":duration-inequalities",
        ":continuous-effects",
        ":derived-predicates",
        ":timed-initial-literals",
        ":preferences",
        ":constraints",
        ":action-costs",
        ":domain-axioms",
        ":action-expansions",
        ":foreach-expansions",
        ":dag-expansions",
        ":subgoals-through-axioms",
        ":safety-constraints",
        ":expression-evaluation",
        ":open-world",
        ":true-negation",
        ":ucpop",
        ":multi-agent",
        ":unfactored-privacy",
        ":factored-privacy",
        ":time",
        ":non-deterministic",
    ]
)
_LOGIC = frozenset({"and", "or", "not", "imply", "when", "forall", "exists", "preference"})
_COMPARE = frozenset({"=", "<", ">", "<=", ">=", "+", "-", "*", "/"})
_NUMERIC = frozenset({"increase", "decrease", "assign", "scale-up", "scale-down"})
_ACTION_KEYS = (":parameters", ":precondition", ":effect", ":vars", ":observe")


@dataclass(frozen=True)
class CheckedPDDL:
    """A domain and problem that passed the front-end checks, as s-expressions."""

    domain: SList
    problem: SList
    domain_name: str
    problem_path: str = "problem"

    def init_index(self) -> InitIndex:
        """Where the problem's ``:init`` facts are."""
        return InitIndex.of(self.problem, self.problem_path)


@dataclass(frozen=True)
class InitIndex:
    """Where a problem's ``:init`` and each of its ground atoms (lowercased) are: for errors that
    name the line."""

    path: str
    section: int
    facts: Mapping[tuple[str, ...], int]

    @classmethod
    def of(cls, problem: SList, path: str) -> InitIndex:
        """The index of a parsed problem."""
        init = problem.child(":init")
        facts: dict[tuple[str, ...], int] = {}
        for item in init.lists() if init is not None else []:
            if not item.lists():
                facts.setdefault(tuple(a.text for a in item.atoms()), item.line)
        return cls(path, init.line if init is not None else problem.line, facts)

    def at(self, fact: tuple[str, ...] | None = None) -> str:
        """``file:line`` of a fact (of ``(:init`` when the fact is None or not found)."""
        line = self.section if fact is None else self.facts.get(fact, self.section)
        return f"{self.path}:{line}"


def one_orientation_each(
    index: InitIndex,
    facts: Sequence[tuple[tuple[str, ...], str, str]],
    holders: Sequence[str],
    predicate: str,
    orientation_at: int = 0,
) -> dict[str, str]:
    """The one orientation ``:init`` gives each holder (a joint, or a link), from its facts
    ``(fact, orientation, holder)`` in file order; a PDDLError names the line of a second
    orientation, or the ``(:init`` that gives a holder none."""
    given: dict[str, str] = {}
    for fact, orientation, holder in sorted(facts, key=lambda f: index.facts.get(f[0], 0)):
        if holder in given and given[holder] != orientation:
            raise PDDLError(
                f"{index.at(fact)}: {holder} has two orientations in :init ({given[holder]} "
                f"and {orientation}); give it exactly one"
            )
        given[holder] = orientation
    missing = [h for h in holders if h not in given]
    if missing:
        args = ["ORIENTATION", missing[0]] if orientation_at == 0 else [missing[0], "ORIENTATION"]
        raise PDDLError(
            f"{index.at()}: :init gives {', '.join(missing)} no orientation; give each exactly "
            f"one, e.g. ({' '.join([predicate, *args])})"
        )
    return given


@dataclass(frozen=True)
class _Scope:
    """What the atoms of a problem may name: objects (with their types), predicates, types."""

    objects: Mapping[str, Types]
    predicates: set[str] | None
    types: DomainTypes
    path: str


def _name_of(root: SList, head: str, path: str) -> Atom:
    sec = root.child(head)
    names = sec.atoms()[1:] if sec is not None else []
    if sec is None or len(names) != 1:
        raise PDDLError(f"{path}:{root.line}: expected ({head} NAME)")
    return names[0]


def check_pddl(
    domain_text: str, domain_path: str, problem_text: str, problem_path: str
) -> CheckedPDDL:
    """Parse and check a domain and problem; raises PDDLError naming the file and line."""
    dom = parse_sexpr(domain_text, domain_path, "domain")
    prob = parse_sexpr(problem_text, problem_path, "problem")
    name = _name_of(dom, "domain", domain_path)
    _name_of(prob, "problem", problem_path)
    for root, path in ((dom, domain_path), (prob, problem_path)):
        reqs = root.child(":requirements")
        for flag in reqs.atoms()[1:] if reqs is not None else []:
            if flag.text not in KNOWN_REQUIREMENTS:
                raise PDDLError(
                    f"{path}:{flag.line}: unknown requirement {flag.text!r}; PDDL defines "
                    ":strips, :typing, :negative-preconditions, :conditional-effects, :adl, …"
                )
    target = prob.child(":domain")
    given = target.atoms()[1:] if target is not None else []
    if target is None or len(given) != 1:
        raise PDDLError(f"{problem_path}:{prob.line}: expected (:domain NAME)")
    if given[0].text != name.text:
        raise PDDLError(
            f"{problem_path}:{given[0].line}: the problem is for domain {given[0].text!r}, "
            f"but {domain_path} defines {name.text!r}"
        )
    types = DomainTypes.of(dom)
    reqs = dom.child(":requirements")
    typed = dom.child(":types") is not None or (
        reqs is not None and any(a.text in (":typing", ":adl") for a in reqs.atoms())
    )
    objects = _section(prob, ":objects")
    check_objects(objects, types, problem_path, typed)
    constants = {a.text: t for a, t in _section(dom, ":constants")}
    declared = {**constants, **{a.text: t for a, t in objects}}
    preds = dom.child(":predicates")
    known_preds = {p.head for p in preds.lists()} if preds is not None else None
    funcs = dom.child(":functions")
    known_preds = None if known_preds is None else known_preds | _function_names(funcs)
    in_domain = _Scope(constants, known_preds, types, domain_path)
    for action in dom.lists():
        if action.head == ":action":
            _check_action(action, in_domain)
    scope = _Scope(declared, known_preds, types, problem_path)
    for head in (":init", ":goal"):
        sec = prob.child(head)
        if sec is None:
            raise PDDLError(f"{problem_path}:{prob.line}: the problem has no ({head} ...)")
        for item in sec.items[1:]:
            _check_formula(item, scope, set())
    return CheckedPDDL(dom, prob, name.text, problem_path)


def _check_action(action: SList, scope: _Scope) -> None:
    """An action's shape (a name, then keyword and value pairs) and its formulas: predicates
    declared, with their arity, variables bound by its parameters or a quantifier."""
    items = action.items
    if len(items) < 2 or not isinstance(items[1], Atom) or len(items) % 2:
        raise PDDLError(f"{scope.path}:{action.line}: expected (:action NAME :KEYWORD VALUE ...)")
    name = items[1].text
    params: set[str] = set()
    for key, value in zip(items[2::2], items[3::2], strict=True):
        if not isinstance(key, Atom) or key.text not in _ACTION_KEYS:
            raise PDDLError(
                f"{scope.path}:{_line(key)}: action {name}: expected one of "
                f"{', '.join(_ACTION_KEYS)}, got {render(key)}"
            )
        if key.text == ":parameters":
            if not isinstance(value, SList):
                raise PDDLError(f"{scope.path}:{key.line}: action {name}: :parameters (?x - t ...)")
            params = {a.text for a, _ in typed_list(value.items)}
        elif isinstance(value, SList) and value.items:  # () is an empty precondition or effect
            _check_formula(value, scope, params)


def _line(node: Atom | SList) -> int:
    return node.line


def _section(root: SList, head: str) -> list[tuple[Atom, Types]]:
    sec = root.child(head)
    return typed_list(sec.items[1:]) if sec is not None else []


def _function_names(funcs: SList | None) -> set[str]:
    return {f.head for f in funcs.lists()} if funcs is not None else set()


def _check_formula(node: Atom | SList, scope: _Scope, variables: set[str]) -> None:
    """Every object a formula names is declared, every predicate (when the domain lists them),
    and every atom fits its predicate's signature."""
    if isinstance(node, Atom):
        _check_term(node, scope, variables)
        return
    head = node.head
    if head in ("forall", "exists") and len(node.items) >= 3 and isinstance(node.items[1], SList):
        bound = {a.text for a, _ in typed_list(node.items[1].items)}
        for sub in node.items[2:]:
            _check_formula(sub, scope, variables | bound)
        return
    if head in _LOGIC or head in _COMPARE or head in _NUMERIC or (head == "at" and _timed(node)):
        for sub in node.items[1:]:
            if head in ("at", "preference") and isinstance(sub, Atom):
                continue  # (at 10 (fact)): a time; (preference p (fact)): a name
            _check_formula(sub, scope, variables)
        return
    if scope.predicates is not None and head and head not in scope.predicates:
        raise PDDLError(
            f"{scope.path}:{node.line}: predicate {head!r} is not declared by the domain"
        )
    for arg in node.items[1:]:
        if isinstance(arg, SList):
            _check_formula(arg, scope, variables)
        else:
            _check_term(arg, scope, variables)
    check_atom(node, scope.types, scope.objects, scope.path)


def _timed(node: SList) -> bool:
    """True for a timed initial literal ``(at 10 (fact))``, not the common predicate ``at``."""
    return len(node.items) == 3 and isinstance(node.items[2], SList)


def _check_term(term: Atom, scope: _Scope, variables: set[str]) -> None:
    text = term.text
    if text.startswith("?"):
        if text not in variables:
            raise PDDLError(f"{scope.path}:{term.line}: variable {text} is not bound")
        return
    try:
        float(text)
        return
    except ValueError:
        pass
    if text not in scope.objects:
        raise PDDLError(
            f"{scope.path}:{term.line}: object {text!r} is not declared in :objects "
            "(nor a constant of the domain)"
        )
