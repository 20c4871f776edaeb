"""PDDL from the ontology (Appendix 1): the domain by querying the TBox, the problem the ABox."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import owlready2 as ow

from planhrc.knowledge.state import Fact
from planhrc.ontology.facts import pddl_atom, read_atom, signature_of, term
from planhrc.ontology.schemas import domain_model
from planhrc.ontology.tbox import PredicateSignature

_TYPES = ("Link", "Joint", "Orientation")


def _type_of(ind: Any) -> str:
    for c in ind.is_a:
        if getattr(c, "name", "") in _TYPES:
            return str(c.name)
    raise ValueError(f"{ind.name} has none of the types {', '.join(_TYPES)}")


def _declaration(sig: PredicateSignature, tbox: Any) -> str:
    """A predicate's PDDL declaration with argument types read from its restrictions (eq. 8–14)."""
    cls = getattr(tbox, sig.cls)
    types = {}
    for r in cls.is_a:
        prop, value = getattr(r, "property", None), getattr(r, "value", None)
        if prop is not None and value is not None and getattr(r, "type", None) == ow.SOME:
            types[int(prop.name[3:])] = value.name
    args = " ".join(f"?a{i} - {types[k]}" for i, k in enumerate(sig.args, 1))
    return f"({sig.pddl} {args})"


def _literal(ind: Any, negated: bool = False) -> str:
    atom = read_atom(ind)
    sig = signature_of(ind)
    text = "(" + " ".join((sig.pddl, *atom[1:])) + ")"
    return f"(not {text})" if negated else text


def _conj(parts: list[str]) -> str:
    return "(and " + " ".join(parts) + ")"


def _params(inds: Iterable[Any]) -> str:
    ordered = sorted(inds, key=lambda p: p.position)
    return " ".join(f"{term(p)} - {_type_of(p)}" for p in ordered)


def _condition(cond: Any) -> str:
    when = [_literal(a) for a in cond.when] + [_literal(a, True) for a in cond.whenNot]
    eff = [_literal(a, True) for a in cond.effNegA] + [_literal(a) for a in cond.effPosA]
    return f"(forall ({_params(cond.forall)}) (when {_conj(when)} {_conj(eff)}))"


def schema_pddl(schema: Any) -> str:
    """One ``(:action ...)`` from an ``ActionSchema`` individual."""
    cls = next(c for c in schema.is_a if c.name != "ActionSchema")
    pre = [_literal(a) for a in schema.pre] + [_literal(a, True) for a in schema.preNot]
    eff = [_literal(a, True) for a in schema.effNeg] + [_literal(a) for a in schema.effPos]
    eff += [_condition(c) for c in schema.condEff]
    return (
        f"  (:action {cls.pddlName[0]}\n    :parameters ({_params(schema.params)})\n"
        f"    :precondition {_conj(pre)}\n    :effect {_conj(eff)})\n"
    )


def _all_atoms(schema: Any) -> list[Any]:
    out = [*schema.pre, *schema.preNot, *schema.effNeg, *schema.effPos]
    for c in schema.condEff:
        out += [*c.when, *c.whenNot, *c.effNegA, *c.effPosA]
    return out


def domain_pddl(tbox: Any, formulation: str, upstream: bool = False, bounded: bool = False) -> str:
    """The PDDL domain of a formulation and options, generated from the TBox's classes and schemas."""
    dom = domain_model(tbox, formulation, upstream, bounded)
    schemas = list(dom.hasSchema)
    sigs: dict[str, PredicateSignature] = {}
    conditional = negative = False
    for s in schemas:
        conditional |= bool(s.condEff)
        negative |= bool(s.preNot) or any(c.whenNot for c in s.condEff)
        for a in _all_atoms(s):
            sig = signature_of(a)
            if sig.pddl != "=":
                sigs[sig.cls] = sig
    reqs = [":strips", ":typing"]
    if negative:
        reqs += [":equality", ":negative-preconditions"]
    if conditional:
        reqs.append(":conditional-effects")
    types = " ".join(getattr(tbox, t).pddlName[0] for t in _TYPES)
    preds = "\n    ".join(_declaration(sigs[c], tbox) for c in sorted(sigs))
    actions = "".join(schema_pddl(s) for s in sorted(schemas, key=lambda s: s.name))
    return (
        f"(define (domain {dom.domainName})\n  (:requirements {' '.join(reqs)})\n"
        f"  (:types {types})\n  (:predicates\n    {preds})\n{actions})\n"
    )


def problem_pddl(problem: Any) -> str:
    """The PDDL problem of a ``Problem`` individual (eq. 25): its init and goal states."""
    (init,) = problem.init
    (goal,) = problem.goal
    init_facts = sorted(read_atom(a) for a in init.madeof)
    goal_facts = sorted(read_atom(a) for a in goal.madeof)
    objects: dict[str, list[str]] = {t: [] for t in _TYPES}
    seen: set[str] = set()
    for a in init.madeof:
        for k in signature_of(a).args:
            (v,) = getattr(a, f"arg{k}")
            if v.name not in seen:
                seen.add(v.name)
                objects[_type_of(v)].append(v.name)
    decl = "\n    ".join(f"{' '.join(sorted(v))} - {t}" for t, v in objects.items() if v)
    return (
        f"(define (problem {problem.problemName})\n"
        f"  (:domain {problem.describedBy.domainName})\n"
        f"  (:objects\n    {decl})\n"
        f"  (:init\n    {_lines(init_facts)})\n"
        f"  (:goal (and\n    {_lines(goal_facts)})))\n"
    )


def _lines(facts: list[Fact]) -> str:
    return "\n    ".join(pddl_atom(f) for f in facts)
