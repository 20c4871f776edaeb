"""The action schemas of each generated domain (Figures 6–7, SPEC §3), stored as TBox individuals.

A schema is an ``ActionSchema`` individual of its action class whose ``params`` are typed
``Parameter`` individuals and whose ``pre``/``eff−``/``eff+``/``condEff`` are lifted predicate
individuals. One ``DomainModel`` individual per formulation and options lists its schemas; the
translator (``planhrc.ontology.translate``) writes PDDL by querying them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from planhrc.ontology.tbox import SIGNATURE

#: A literal: predicate class and arguments (``?``-variables or object names), in PDDL order.
Atom = tuple[str, ...]


@dataclass(frozen=True)
class CondSpec:
    """A conditional effect: forall variables, when-conditions (positive and negated), effects."""

    forall: tuple[tuple[str, str], ...]
    when: tuple[Atom, ...]
    when_not: tuple[Atom, ...]
    eff_neg: tuple[Atom, ...]
    eff_pos: tuple[Atom, ...]


@dataclass(frozen=True)
class SchemaSpec:
    """One lifted action: its class, typed parameters in order, preconditions and effects."""

    action: str
    params: tuple[tuple[str, str], ...]
    pre: tuple[Atom, ...]
    pre_not: tuple[Atom, ...] = ()
    eff_neg: tuple[Atom, ...] = ()
    eff_pos: tuple[Atom, ...] = ()
    cond: CondSpec | None = None


def _typed(text: str) -> tuple[tuple[str, str], ...]:
    """``"?l1 ?l2 - Link ?j1 - Joint"`` as ((?l1, Link), (?l2, Link), (?j1, Joint))."""
    out: list[tuple[str, str]] = []
    pending: list[str] = []
    words = text.split()
    i = 0
    while i < len(words):
        if words[i] == "-":
            out += [(v, words[i + 1]) for v in pending]
            pending = []
            i += 2
        else:
            pending.append(words[i])
            i += 1
    return tuple(out)


def _ord(a: str, b: str, sign: int) -> Atom:
    """OrientationOrd a b one step clockwise, or b a anticlockwise (eq. 10)."""
    return ("OrientationOrd", a, b) if sign > 0 else ("OrientationOrd", b, a)


def _ho(o: str, j: str) -> Atom:
    return ("HasOrientation", o, j)


def _turn(sign: int, exclude_self: bool) -> CondSpec:
    """Every joint affected by the rotation of ?l1 about ?j1 turns one step (eq. 7, Figure 7)."""
    return CondSpec(
        forall=_typed("?j2 - Joint ?o3 ?o4 - Orientation"),
        when=(("Affected", "?j2", "?l1", "?j1"), _ho("?o3", "?j2"), _ord("?o3", "?o4", sign)),
        when_not=(("Equal", "?j2", "?j1"),) if exclude_self else (),
        eff_neg=(_ho("?o3", "?j2"),),
        eff_pos=(_ho("?o4", "?j2"),),
    )


_LINKS = (("Connected", "?j1", "?l1"), ("Connected", "?j1", "?l2"))
_DISTINCT = (("Equal", "?l1", "?l2"),)


def _relative(sign: int, upstream: bool, bounded: bool) -> SchemaSpec:
    if not upstream:
        pre: tuple[Atom, ...] = (*_LINKS, _ho("?o1", "?j1"), _ord("?o1", "?o2", sign))
        if bounded:
            pre += (("InRange", "?j1", "?o2"),)
        return SchemaSpec(
            "RotateClockwise" if sign > 0 else "RotateAntiClockwise",
            _typed("?l1 ?l2 - Link ?j1 - Joint ?o1 ?o2 - Orientation"),
            pre,
            _DISTINCT,
            (_ho("?o1", "?j1"),),
            (_ho("?o2", "?j1"),),
        )
    # Upstream: l(k-1) and the links before it turn: θr_1 += step, θr_k −= step (SPEC §2).
    pre = (
        ("Upstream", "?l1", "?j1"),
        ("Connected", "?j1", "?l2"),
        ("Base", "?j0"),
    )
    pre += (_ho("?o1", "?j1"), _ord("?o2", "?o1", sign), _ho("?o3", "?j0"))
    pre += (_ord("?o3", "?o4", sign),)
    if bounded:
        pre += (("InRange", "?j1", "?o2"), ("InRange", "?j0", "?o4"))
    return SchemaSpec(
        "RotateUpstreamClockwise" if sign > 0 else "RotateUpstreamAntiClockwise",
        _typed("?l1 ?l2 - Link ?j1 ?j0 - Joint ?o1 ?o2 ?o3 ?o4 - Orientation"),
        pre,
        (*_DISTINCT, ("Equal", "?j1", "?j0")),
        (_ho("?o1", "?j1"), _ho("?o3", "?j0")),
        (_ho("?o2", "?j1"), _ho("?o4", "?j0")),
    )


def _absolute(sign: int, upstream: bool, bounded: bool) -> SchemaSpec:
    if not upstream:
        params = "?l1 ?l2 - Link ?j1 - Joint ?o1 ?o2 - Orientation"
        pre: tuple[Atom, ...] = (
            *_LINKS,
            ("Moves", "?l1", "?j1"),
            _ho("?o1", "?j1"),
            _ord("?o1", "?o2", sign),
        )
        if bounded:
            params += " ?jh - Joint ?oh - Orientation"
            pre += (("Precedes", "?jh", "?j1"), _ho("?oh", "?jh"))
            pre += (("InRangeAfter", "?j1", "?oh", "?o2"),)
        return SchemaSpec(
            "RotateClockwise" if sign > 0 else "RotateAntiClockwise",
            _typed(params),
            pre,
            _DISTINCT,
            (_ho("?o1", "?j1"),),
            (_ho("?o2", "?j1"),),
            _turn(sign, exclude_self=True),
        )
    params = "?l1 ?l2 - Link ?j1 - Joint"
    pre = (*_LINKS, ("MovesUpstream", "?l1", "?j1"))
    if bounded:
        params += " ?jm ?jb ?jr - Joint ?om1 ?om2 ?oh ?ob1 ?ob2 ?oref - Orientation"
        pre += (("Precedes", "?jm", "?j1"), _ho("?om1", "?jm"), _ord("?om1", "?om2", sign))
        pre += (_ho("?oh", "?j1"), ("InRangeAfter", "?j1", "?om2", "?oh"), ("Base", "?jb"))
        pre += (("Precedes", "?jr", "?jb"), _ho("?ob1", "?jb"), _ord("?ob1", "?ob2", sign))
        pre += (_ho("?oref", "?jr"), ("InRangeAfter", "?jb", "?oref", "?ob2"))
    return SchemaSpec(
        "RotateUpstreamClockwise" if sign > 0 else "RotateUpstreamAntiClockwise",
        _typed(params),
        pre,
        _DISTINCT,
        cond=_turn(sign, exclude_self=False),
    )


def domain_schemas(formulation: str, upstream: bool, bounded: bool) -> tuple[SchemaSpec, ...]:
    """The schemas of one domain: downstream rotations, and upstream ones if asked."""
    build = _relative if formulation == "relative" else _absolute
    out = []
    for sign in (1, -1):
        out.append(build(sign, False, bounded))
        if upstream:
            out.append(build(sign, True, bounded))
    return tuple(out)


def domain_key(formulation: str, upstream: bool, bounded: bool) -> str:
    """``relative-upstream-bounded``: names the domain's individuals and its PDDL name."""
    return formulation + ("-upstream" if upstream else "") + ("-bounded" if bounded else "")


def _atom(tbox: Any, prefix: str, atom: Atom, scope: dict[str, Any]) -> Any:
    """The lifted predicate individual of an atom whose variables are in ``scope``."""
    cls, *args = atom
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


def _write(tbox: Any, key: str, spec: SchemaSpec) -> Any:
    name = f"schema_{key.replace('-', '_')}_{spec.action}"
    ind = getattr(tbox, spec.action)(name)
    ind.is_a.append(tbox.ActionSchema)
    scope = _parameters(tbox, name, spec.params)
    ind.params = list(scope.values())
    ind.pre = [_atom(tbox, name, a, scope) for a in spec.pre]
    ind.preNot = [_atom(tbox, name, a, scope) for a in spec.pre_not]
    ind.effNeg = [_atom(tbox, name, a, scope) for a in spec.eff_neg]
    ind.effPos = [_atom(tbox, name, a, scope) for a in spec.eff_pos]
    if spec.cond is not None:
        c = spec.cond
        cond = tbox.CondPredicate(name + "__cond")
        local = {**scope, **_parameters(tbox, name, c.forall)}
        cond.forall = [local[v] for v, _ in c.forall]
        cond.when = [_atom(tbox, name, a, local) for a in c.when]
        cond.whenNot = [_atom(tbox, name, a, local) for a in c.when_not]
        cond.effNegA = [_atom(tbox, name, a, local) for a in c.eff_neg]
        cond.effPosA = [_atom(tbox, name, a, local) for a in c.eff_pos]
        ind.condEff = [cond]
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
