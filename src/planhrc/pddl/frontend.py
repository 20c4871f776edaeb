"""PDDL input checked as a planner's front end would, before any planner sees it.

Refused, each with the file and line: a requirement no PDDL version defines, a problem whose
``(:domain ...)`` names another domain, an object used in ``:init`` or ``:goal`` that neither the
problem's ``:objects`` nor the domain's ``:constants`` declare, and a predicate the domain does not
declare.
"""

from __future__ import annotations

from dataclasses import dataclass

from planhrc.errors import PDDLError
from planhrc.pddl.sexpr import Atom, SList, parse_sexpr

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


@dataclass(frozen=True)
class CheckedPDDL:
    """A domain and problem that passed the front-end checks, as s-expressions."""

    domain: SList
    problem: SList
    domain_name: str


def _typed_names(items: list[Atom]) -> list[Atom]:
    """The names of a typed list ``a b - t c``: a, b, c (types dropped)."""
    out, skip = [], False
    for a in items:
        if skip:
            skip = False
        elif a.text == "-":
            skip = True
        else:
            out.append(a)
    return out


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
    declared = {a.text for a in _section_names(prob, ":objects")}
    declared |= {a.text for a in _section_names(dom, ":constants")}
    preds = dom.child(":predicates")
    known_preds = {p.head for p in preds.lists()} if preds is not None else None
    funcs = dom.child(":functions")
    known_preds = None if known_preds is None else known_preds | _function_names(funcs)
    for head in (":init", ":goal"):
        sec = prob.child(head)
        if sec is None:
            raise PDDLError(f"{problem_path}:{prob.line}: the problem has no ({head} ...)")
        for item in sec.items[1:]:
            _check_formula(item, declared, known_preds, set(), problem_path)
    return CheckedPDDL(dom, prob, name.text)


def _section_names(root: SList, head: str) -> list[Atom]:
    sec = root.child(head)
    return _typed_names(sec.atoms()[1:]) if sec is not None else []


def _function_names(funcs: SList | None) -> set[str]:
    return {f.head for f in funcs.lists()} if funcs is not None else set()


def _check_formula(
    node: Atom | SList,
    objects: set[str],
    predicates: set[str] | None,
    variables: set[str],
    path: str,
) -> None:
    """Every object a formula names is declared, and every predicate (when the domain lists them)."""
    if isinstance(node, Atom):
        _check_term(node, objects, variables, path)
        return
    head = node.head
    if head in ("forall", "exists") and len(node.items) >= 3 and isinstance(node.items[1], SList):
        bound = {a.text for a in _typed_names(node.items[1].atoms())}
        for sub in node.items[2:]:
            _check_formula(sub, objects, predicates, variables | bound, path)
        return
    if head in _LOGIC or head in _COMPARE or (head == "at" and _timed(node)):
        for sub in node.items[1:]:
            if head in ("at", "preference") and isinstance(sub, Atom):
                continue  # (at 10 (fact)): a time; (preference p (fact)): a name
            _check_formula(sub, objects, predicates, variables, path)
        return
    if predicates is not None and head and head not in predicates:
        raise PDDLError(f"{path}:{node.line}: predicate {head!r} is not declared by the domain")
    for arg in node.items[1:]:
        if isinstance(arg, SList):
            _check_formula(arg, objects, predicates, variables, path)
        else:
            _check_term(arg, objects, variables, path)


def _timed(node: SList) -> bool:
    """True for a timed initial literal ``(at 10 (fact))``, not the common predicate ``at``."""
    return len(node.items) == 3 and isinstance(node.items[2], SList)


def _check_term(term: Atom, objects: set[str], variables: set[str], path: str) -> None:
    text = term.text
    if text.startswith("?"):
        if text not in variables:
            raise PDDLError(f"{path}:{term.line}: variable {text} is not bound")
        return
    try:
        float(text)
        return
    except ValueError:
        pass
    if text not in objects:
        raise PDDLError(
            f"{path}:{term.line}: object {text!r} is not declared in :objects "
            "(nor a constant of the domain)"
        )
