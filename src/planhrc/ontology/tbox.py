"""The TBox of Appendix 1 (eq. 8–17) in OWL-DL: types, predicates, actions, states, problems, plans.

Every class and property lives under one stable namespace. Extensions of the paper's TBox, needed
by the generated domains (docs/spec.md §3), are marked as such in their ``comment`` annotation: the
predicates of the options (Moves, Upstream, InRange, …), negative literals (``preNot``,
``whenNot``), the upstream actions, and ordering data (``position``, ``stepIndex``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import owlready2 as ow

from planhrc.errors import InvalidValueError
from planhrc.pddl.formulations import PREDICATES
from planhrc.pddl.names import ACTIONS as DOMAIN_ACTIONS

IRI = "http://planhrc.org/ontology/tbox"
NAMESPACE = IRI + "#"
VERSION = "1.0.0"
VERSION_IRI = f"{IRI}/{VERSION}"

_OWL_VERSION_IRI = "http://www.w3.org/2002/07/owl#versionIRI"


@dataclass(frozen=True)
class PredicateSignature:
    """A predicate class: its PDDL name, argument types in PDDL order, and which argk each is."""

    cls: str
    pddl: str
    types: tuple[str, ...]
    args: tuple[int, ...]
    extension: bool = False
    note: str = ""


#: One class per predicate of the domain description (``planhrc.pddl.formulations``): eq. 8–10
#: and 14 as printed, the generated domains' static predicates as extensions (docs/spec.md §3),
#: and PDDL equality. HasOrientation keeps the paper's arg1 = Joint, arg2 = Orientation; PDDL
#: lists ?o first.
SIGNATURES = (
    *(PredicateSignature(p.cls, p.name, p.types, p.args, not p.paper, p.note) for p in PREDICATES),
    PredicateSignature("Equal", "=", ("Type", "Type"), (1, 2), True, "PDDL equality"),
)
SIGNATURE = {s.cls: s for s in SIGNATURES}
_CLASS = {(s.pddl, len(s.types)): s.cls for s in SIGNATURES}


def predicate_class(name: str, arity: int) -> str:
    """The class of a PDDL predicate of an arity (``InRange``/3 is ``InRangeAfter``)."""
    try:
        return _CLASS[name, arity]
    except KeyError:
        raise InvalidValueError(f"no predicate class for {name}/{arity}") from None


#: The action classes: the paper's two (Section 4.2) and the upstream option's two.
ACTIONS = tuple(name for (_, up), name in DOMAIN_ACTIONS.items() if not up)
UPSTREAM_ACTIONS = tuple(name for (_, up), name in DOMAIN_ACTIONS.items() if up)


def _new(name: str, parents: tuple[Any, ...]) -> Any:
    return type(name, parents, {})


def _property(
    name: str,
    kind: Any,
    domain: list[Any],
    rng: list[Any],
    label: str = "",
    functional: bool = False,
) -> Any:
    prop = _new(name, (kind, ow.FunctionalProperty) if functional else (kind,))
    prop.domain = domain
    prop.range = rng
    if label:
        prop.label = [label]
    return prop


def _classes() -> None:
    """Type (Link, Joint, Orientation), Predicate, Action, State, Problem, Plan and extensions."""
    thing = ow.Thing
    _new("pddlName", (ow.AnnotationProperty,))
    _new("pddlArguments", (ow.AnnotationProperty,))
    type_ = _new("Type", (thing,))
    for n in ("Link", "Joint", "Orientation"):
        _new(n, (type_,)).pddlName = [n]
    _new("Parameter", (thing,)).comment = [
        "extension: a typed variable of an action schema (?l1 - Link)"
    ]
    predicate = _new("Predicate", (thing,))
    _new("CondPredicate", (predicate,))
    action = _new("Action", (thing,))
    _new("ActionSchema", (action,)).comment = [
        "extension: a lifted action of a domain, as opposed to a plan's step"
    ]
    for n in ("State", "Problem", "Plan", "ArticulatedObject"):
        _new(n, (thing,))
    _new("DomainModel", (thing,)).comment = [
        "extension: one generated domain (formulation and options)"
    ]


def _predicates(t: Any) -> None:
    """The predicate classes with the cardinality restrictions of eq. 8–10 and 14."""
    term = t.Type | t.Parameter
    args = [_property(f"arg{k}", ow.ObjectProperty, [t.Predicate], [term]) for k in (1, 2, 3)]
    degrees = _property("degrees", ow.DataProperty, [t.Orientation], [float], functional=True)
    _property("orientationIndex", ow.DataProperty, [t.Orientation], [int], functional=True)
    t.Parameter.is_a.append(degrees.max(0))
    _property("variableName", ow.DataProperty, [t.Parameter], [str], functional=True)
    _property("position", ow.DataProperty, [t.Parameter], [int], functional=True)
    for sig in SIGNATURES:
        c = _new(sig.cls, (t.Predicate,))
        c.pddlName = [sig.pddl]
        c.pddlArguments = [" ".join(f"arg{k}" for k in sig.args)]
        if sig.note:
            c.comment = [("extension: " if sig.extension else "") + sig.note]
        for k, type_name in sorted(zip(sig.args, sig.types, strict=True)):
            c.is_a += [args[k - 1].some(getattr(t, type_name)), args[k - 1].exactly(1)]


def _actions(t: Any) -> None:
    """Conditional predicates (eq. 12) and actions (eq. 13)."""
    cond, pred, term = t.CondPredicate, t.Predicate, t.Type | t.Parameter
    forall = _property("forall", ow.ObjectProperty, [cond], [term])
    when = _property("when", ow.ObjectProperty, [cond], [pred])
    when_not = _property("whenNot", ow.ObjectProperty, [cond], [pred], "when ¬")
    eff_neg_a = _property("effNegA", ow.ObjectProperty, [cond], [pred], "eff−a")
    eff_pos_a = _property("effPosA", ow.ObjectProperty, [cond], [pred], "eff+a")
    cond.is_a += [forall.some(t.Type), forall.min(1), when.some(pred), when.min(1)]
    cond.is_a += [eff_neg_a.some(pred), eff_neg_a.min(1), eff_pos_a.some(pred), eff_pos_a.min(1)]
    when_not.comment = ["extension: negated conditions, e.g. (not (= ?j2 ?j1))"]
    action = t.Action
    params = _property("params", ow.ObjectProperty, [action], [term])
    pre = _property("pre", ow.ObjectProperty, [action], [pred])
    pre_not = _property("preNot", ow.ObjectProperty, [action], [pred], "pre ¬")
    pre_not.comment = ["extension: negative preconditions, e.g. (not (= ?l1 ?l2))"]
    eff_neg = _property("effNeg", ow.ObjectProperty, [action], [pred], "eff−")
    eff_pos = _property("effPos", ow.ObjectProperty, [action], [pred], "eff+")
    cond_eff = _property("condEff", ow.ObjectProperty, [action], [cond])
    action.is_a += [params.some(t.Type), params.min(1), pre.some(pred), pre.min(1)]
    action.is_a += [eff_neg.some(pred), eff_neg.min(1), eff_pos.some(pred), eff_pos.min(1)]
    action.is_a.append(cond_eff.only(cond))
    for name in ACTIONS + UPSTREAM_ACTIONS:
        c = _new(name, (action,))
        c.pddlName = [name]
        if name in UPSTREAM_ACTIONS:
            c.comment = ["extension: upstream rotation (docs/spec.md §2.1, the paper's case (ii))"]
    _property("instantiates", ow.ObjectProperty, [action], [t.ActionSchema], functional=True)
    _property("groundAction", ow.DataProperty, [action], [str], functional=True)


def _states(t: Any) -> None:
    """States (eq. 15), problems (eq. 16), plans (eq. 17) and what the knowledge base records."""
    state, problem, plan, domain = t.State, t.Problem, t.Plan, t.DomainModel
    madeof = _property("madeof", ow.ObjectProperty, [state | plan], [t.Predicate | t.Action])
    state.is_a += [madeof.some(t.Predicate), madeof.min(1)]
    init = _property("init", ow.ObjectProperty, [problem], [state])
    goal = _property("goal", ow.ObjectProperty, [problem], [state])
    problem.is_a += [init.some(state), init.exactly(1), goal.some(state), goal.exactly(1)]
    plan.is_a += [madeof.some(t.Action), madeof.min(1)]
    _property("solves", ow.ObjectProperty, [plan], [problem], functional=True)
    _property("expectedState", ow.ObjectProperty, [plan], [state])
    _property("perceivedAt", ow.DataProperty, [state], [float], functional=True)
    _property("stepIndex", ow.DataProperty, [], [int], functional=True)
    for name in ("problemName", "domainName", "formulation", "specification"):
        _property(name, ow.DataProperty, [], [str], functional=True)
    for name in ("upstream", "bounded"):
        _property(name, ow.DataProperty, [domain], [bool], functional=True)
    _property("hasSchema", ow.ObjectProperty, [domain], [t.ActionSchema])
    _property("describedBy", ow.ObjectProperty, [problem], [domain], functional=True)


def define_tbox(world: Any) -> Any:
    """The TBox ontology in a world: built on first use, found again in a stored quadstore."""
    onto = world.get_ontology(NAMESPACE)
    if onto.Action is None:
        with onto:
            _classes()
            _predicates(onto)
            _actions(onto)
            _states(onto)
            onto.metadata.versionInfo = [VERSION]
            onto.metadata.comment = [
                "planhrc TBox: Capitanelli et al., RAS 2018, Appendix 1 (eq. 8-17), with the "
                "extensions the generated PDDL domains need (docs/spec.md §3)."
            ]
        onto._add_obj_triple_spo(
            onto.storid, world._abbreviate(_OWL_VERSION_IRI), world._abbreviate(VERSION_IRI)
        )
    stored = list(onto.metadata.versionInfo)
    if stored != [VERSION]:
        raise InvalidValueError(
            f"the stored TBox is version {stored}, this planhrc reads {VERSION}"
        )
    return onto
