"""Each generated domain's action schemas (Figures 6–7, docs/spec.md §3) as TBox individuals.

A schema is an ``ActionSchema`` individual of its action class whose ``params`` are typed
``Parameter`` individuals and whose ``pre``/``eff−``/``eff+``/``condEff`` are lifted predicate
individuals. They are written from the domain description (``planhrc.pddl.formulations``), never
restated here. One ``DomainModel`` individual per formulation and options lists its schemas; the
translator (``planhrc.ontology.translate``) writes PDDL by querying them.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from planhrc.model.task import Formulation
from planhrc.ontology.tbox import SIGNATURE, predicate_class
from planhrc.pddl.formulations import DomainOptions, describe_domain
from planhrc.pddl.schema import ActionSchema, Atom, Literal


def domain_schemas(formulation: str, upstream: bool, bounded: bool) -> tuple[ActionSchema, ...]:
    """The schemas of one domain, from the description: downstream rotations, upstream if asked."""
    return describe_domain(DomainOptions(Formulation(formulation), upstream, bounded)).actions


def domain_key(formulation: str, upstream: bool, bounded: bool) -> str:
    """``relative-upstream-bounded``: names the domain's individuals and its PDDL name."""
    return DomainOptions(Formulation(formulation), upstream, bounded).key


def _atom(tbox: Any, prefix: str, atom: Atom, scope: dict[str, Any]) -> Any:
    """The lifted predicate individual of an atom whose variables are in ``scope``."""
    name_, *args = atom
    cls = predicate_class(name_, len(args))
    sig = SIGNATURE[cls]
    inds = [scope[a] for a in args]
    name = f"{prefix}__{cls.lower()}_" + "_".join(a.lstrip("?") for a in args)
    found = tbox[name]
    if found is not None:
        return found
    ind = getattr(tbox, cls)(name)
    for pddl_pos, arg_k in enumerate(sig.args):
        setattr(ind, f"arg{arg_k}", [inds[pddl_pos]])
    return ind


def _parameters(tbox: Any, prefix: str, typed: tuple[tuple[str, str], ...]) -> dict[str, Any]:
    out = {}
    for pos, (var, type_) in enumerate(typed):
        p = getattr(tbox, type_)(f"{prefix}__{var[1:]}")
        p.is_a.append(tbox.Parameter)
        p.variableName = var
        p.position = pos
        out[var] = p
    return out


def _atoms(
    tbox: Any, prefix: str, literals: Iterable[Literal], positive: bool, scope: dict[str, Any]
) -> list[Any]:
    """The individuals of the literals of one sign (``pre`` or ``preNot``, ``eff+`` or ``eff−``)."""
    return [_atom(tbox, prefix, lit.atom, scope) for lit in literals if lit.positive is positive]


def _write(tbox: Any, key: str, spec: ActionSchema) -> Any:
    name = f"schema_{key.replace('-', '_')}_{spec.name}"
    ind = getattr(tbox, spec.name)(name)
    ind.is_a.append(tbox.ActionSchema)
    scope = _parameters(tbox, name, spec.params)
    ind.params = list(scope.values())
    ind.pre = _atoms(tbox, name, spec.precondition, True, scope)
    ind.preNot = _atoms(tbox, name, spec.precondition, False, scope)
    ind.effNeg = _atoms(tbox, name, spec.effect, False, scope)
    ind.effPos = _atoms(tbox, name, spec.effect, True, scope)
    conds = []
    for c in spec.conditional:
        cond = tbox.CondPredicate(name + "__cond")
        local = {**scope, **_parameters(tbox, name, c.variables)}
        cond.forall = [local[v] for v, _ in c.variables]
        cond.when = _atoms(tbox, name, c.condition, True, local)
        cond.whenNot = _atoms(tbox, name, c.condition, False, local)
        cond.effNegA = _atoms(tbox, name, c.effect, False, local)
        cond.effPosA = _atoms(tbox, name, c.effect, True, local)
        conds.append(cond)
    if conds:
        ind.condEff = conds
    return ind


def domain_model(tbox: Any, formulation: str, upstream: bool, bounded: bool) -> Any:
    """The ``DomainModel`` individual of a formulation and options, written on first use."""
    key = domain_key(formulation, upstream, bounded)
    name = "domain_" + key.replace("-", "_")
    found = tbox[name]
    if found is not None:
        return found
    with tbox:
        dom = tbox.DomainModel(name)
        dom.domainName = f"articulated-object-{key}"
        dom.formulation = formulation
        dom.upstream = upstream
        dom.bounded = bounded
        dom.hasSchema = [
            _write(tbox, key, s) for s in domain_schemas(formulation, upstream, bounded)
        ]
    return dom
