"""Recognise an articulated-object domain by the structure of its actions, whatever its names.

An action has Figure 6 semantics when, for some binary predicates H (orientation of a joint),
Q (order of orientations) and C (joint–link connection), it is exactly:

    pre:  C(j, la), C(j, lb), [la ≠ lb], H(o1, j), Q(o1, o2) or Q(o2, o1)   (H's arguments in
    eff:  ¬H(o1, j), H(o2, j)                                                either order)

and Figure 7 semantics when its effect also carries ∀ j2 o3 o4: when A(j2, la, j) [∧ j2 ≠ j] ∧
H(o3, j2) ∧ Q(o3, o4) (same sense) then ¬H(o3, j2) ∧ H(o4, j2), with an optional static guard
G(la, j). A domain is recognised when every action is one of these over the same H, Q and C, with
one clockwise (Q(o1, o2)) and one anticlockwise action at least; otherwise the reason says which
part did not match. Names, case and parameter order are free.
"""

from __future__ import annotations

from dataclasses import dataclass

from planhrc.pddl.sexpr import Atom, SList, render


@dataclass(frozen=True)
class Literal:
    """A predicate over variables or constants, possibly negated; ``=`` for equality."""

    pred: str
    args: tuple[str, ...]
    positive: bool = True

    def __str__(self) -> str:
        body = "(" + " ".join((self.pred, *self.args)) + ")"
        return body if self.positive else f"(not {body})"


@dataclass(frozen=True)
class Layout:
    """Where H keeps its orientation and its joint (argument positions 0/1)."""

    pred: str
    orientation_at: int

    def atom(self, orientation: str, joint: str) -> tuple[str, str]:
        """H's arguments for an orientation and a joint."""
        return (orientation, joint) if self.orientation_at == 0 else (joint, orientation)


@dataclass(frozen=True)
class RotationSchema:
    """One recognised action: its sign and which parameter plays which part."""

    name: str
    params: tuple[str, ...]
    sign: int  # +1: from o1 to its Q-successor (clockwise), −1: to its Q-predecessor
    joint: str
    moving: str  # the link the forall's A(j2, la, j) names (relative: the first link parameter)
    held: str
    source: str  # o1
    target: str  # o2
    guard: Literal | None = None
    affected: str | None = None  # A, for Figure 7 schemas


@dataclass(frozen=True)
class DomainStructure:
    """A recognised domain: its predicates' parts and its rotation schemas."""

    orientation: Layout
    order: str
    connected: str
    connected_joint_at: int
    schemas: tuple[RotationSchema, ...]

    @property
    def absolute(self) -> bool:
        """True for Figure 7 semantics (conditional effects turn the affected joints)."""
        return any(s.affected is not None for s in self.schemas)

    @property
    def guard(self) -> str | None:
        """The static guard predicate naming the link that moves about a joint, if any."""
        return next((s.guard.pred for s in self.schemas if s.guard is not None), None)


class NotRecognised(Exception):
    """Why a domain is not an articulated-object domain (caught by :func:`recognise_domain`)."""


def _literal(node: Atom | SList) -> Literal:
    if isinstance(node, Atom) or (node.lists() and node.head != "not"):
        raise NotRecognised(f"{render(node)} is not a literal")
    if node.head == "not":
        inner = node.items[1] if len(node.items) == 2 else None
        if not isinstance(inner, SList) or inner.lists():
            raise NotRecognised(f"{render(node)} is not a negated atom")
        return Literal(inner.head, tuple(a.text for a in inner.atoms()[1:]), False)
    return Literal(node.head, tuple(a.text for a in node.atoms()[1:]))


def _conjuncts(node: Atom | SList | None) -> list[Atom | SList]:
    if node is None:
        return []
    if isinstance(node, SList) and node.head == "and":
        return [x for item in node.items[1:] for x in _conjuncts(item)]
    return [node]


def _keyword(action: SList, key: str) -> Atom | SList | None:
    items = action.items
    for i, item in enumerate(items[:-1]):
        if isinstance(item, Atom) and item.text == key:
            return items[i + 1]
    return None


def _params(action: SList) -> tuple[str, ...]:
    node = _keyword(action, ":parameters")
    if not isinstance(node, SList):
        return ()
    return tuple(a.text for a in node.atoms() if a.text.startswith("?"))


def _schema(action: SList, statics: set[str]) -> tuple[RotationSchema, Layout, str, str, int]:
    name = action.items[1].text if isinstance(action.items[1], Atom) else "?"
    params = _params(action)
    pre = [_literal(x) for x in _conjuncts(_keyword(action, ":precondition"))]
    effects = _conjuncts(_keyword(action, ":effect"))
    foralls = [e for e in effects if isinstance(e, SList) and e.head == "forall"]
    plain = [_literal(e) for e in effects if not (isinstance(e, SList) and e.head == "forall")]
    dels = [e for e in plain if not e.positive]
    adds = [e for e in plain if e.positive]
    if len(dels) != 1 or len(adds) != 1 or dels[0].pred != adds[0].pred or len(adds[0].args) != 2:
        raise NotRecognised(f"action {name}: its effect is not ¬H(o1, j) ∧ H(o2, j)")
    h = adds[0].pred
    d, a = dels[0].args, adds[0].args
    same = [i for i in (0, 1) if d[i] == a[i]]
    if len(same) != 1:
        raise NotRecognised(f"action {name}: {dels[0]} and {adds[0]} do not change one orientation")
    layout = Layout(h, 1 - same[0])
    joint, o1, o2 = d[same[0]], d[layout.orientation_at], a[layout.orientation_at]
    if Literal(h, d) not in pre:
        raise NotRecognised(
            f"action {name}: it deletes {dels[0]} without requiring {Literal(h, d)}"
        )
    rest = [x for x in pre if x != Literal(h, d)]
    orders = [x for x in rest if x.positive and set(x.args) == {o1, o2} and len(x.args) == 2]
    if len(orders) != 1 or orders[0].pred not in statics:
        raise NotRecognised(f"action {name}: no static order Q(o1, o2) between {o1} and {o2}")
    q = orders[0].pred
    sign = 1 if orders[0].args == (o1, o2) else -1
    rest.remove(orders[0])
    near = [x for x in rest if x.positive and len(x.args) == 2 and joint in x.args]
    near = [x for x in near if x.pred in statics and x.pred != q]
    pairs = [[x for x in near if x.pred == p] for p in dict.fromkeys(x.pred for x in near)]
    pairs = [c for c in pairs if len(c) == 2 and c[0].args.index(joint) == c[1].args.index(joint)]
    if len(pairs) != 1:
        raise NotRecognised(f"action {name}: {joint} is not connected to two links C({joint}, l)")
    conn = pairs[0]
    at = conn[0].args.index(joint)
    la, lb = conn[0].args[1 - at], conn[1].args[1 - at]
    if la == lb:
        raise NotRecognised(f"action {name}: both connections name {la}")
    for c in conn:
        rest.remove(c)
    distinct = {Literal("=", (la, lb), False), Literal("=", (lb, la), False)}
    rest = [x for x in rest if x not in distinct]
    affected, moving = None, la
    if foralls:
        if len(foralls) != 1:
            raise NotRecognised(f"action {name}: more than one forall effect")
        affected, moving = _forall(foralls[0], name, layout, q, sign, joint, (la, lb))
    guard = None
    if rest:
        g = rest[0]
        if (
            len(rest) > 1
            or not g.positive
            or g.pred not in statics
            or set(g.args) != {moving, joint}
        ):
            raise NotRecognised(
                f"action {name}: precondition {rest[0]} has no counterpart in Figures 6 and 7"
            )
        guard = g
    held = lb if moving == la else la
    extra = sorted(set(params) - {joint, moving, held, o1, o2})
    if extra or len(params) != len(set(params)):
        raise NotRecognised(f"action {name}: parameter(s) {', '.join(extra)} play no part in it")
    schema = RotationSchema(name, params, sign, joint, moving, held, o1, o2, guard, affected)
    return schema, layout, q, conn[0].pred, at


def _forall(
    node: SList,
    name: str,
    layout: Layout,
    q: str,
    sign: int,
    joint: str,
    links: tuple[str, str],
) -> tuple[str, str]:
    """The Affected predicate and the moving link of a Figure 7 forall/when effect."""
    bad = NotRecognised(f"action {name}: its forall is not Figure 7's turn of the affected joints")
    if len(node.items) != 3 or not isinstance(node.items[1], SList):
        raise bad
    variables = [a.text for a in node.items[1].atoms() if a.text.startswith("?")]
    when = node.items[2]
    if len(variables) != 3 or not isinstance(when, SList) or when.head != "when":
        raise bad
    cond = [_literal(x) for x in _conjuncts(when.items[1])]
    eff = [_literal(x) for x in _conjuncts(when.items[2])]
    for j2 in variables:
        o3, o4 = (v for v in variables if v != j2)
        for old, new in ((o3, o4), (o4, o3)):
            step = Literal(q, (old, new) if sign > 0 else (new, old))
            turn = {
                Literal(layout.pred, layout.atom(old, j2), False),
                Literal(layout.pred, layout.atom(new, j2)),
            }
            holds = Literal(layout.pred, layout.atom(old, j2))
            if set(eff) != turn or holds not in cond or step not in cond:
                continue
            others = {Literal("=", (j2, joint), False), Literal("=", (joint, j2), False)}
            extra = [c for c in cond if c not in (holds, step) and c not in others]
            if len(extra) == 1 and extra[0].positive and len(extra[0].args) == 3:
                aff = extra[0]
                if aff.args[0] == j2 and aff.args[2] == joint and aff.args[1] in links:
                    return aff.pred, aff.args[1]
    raise bad


def recognise_domain(domain: SList) -> DomainStructure | str:
    """The domain's structure, or the reason it is not an articulated-object domain."""
    actions = [x for x in domain.lists() if x.head == ":action"]
    if not actions:
        return "the domain has no actions"
    changed: set[str] = set()
    for act in actions:
        effect = _keyword(act, ":effect")
        if effect is not None:
            changed |= _effect_predicates(effect)
    preds = domain.child(":predicates")
    declared = {p.head for p in preds.lists()} if preds is not None else set()
    statics = declared - changed
    try:
        found = [_schema(a, statics) for a in actions]
    except NotRecognised as exc:
        return str(exc)
    layouts = {(f[1], f[2], f[3], f[4]) for f in found}
    if len(layouts) != 1:
        return "the actions do not share one orientation, order and connection predicate"
    (layout, q, c, at), schemas = layouts.pop(), tuple(f[0] for f in found)
    if {s.sign for s in schemas} != {1, -1}:
        return "the domain lacks a clockwise or an anticlockwise rotation"
    if len({s.affected is not None for s in schemas}) != 1:
        return "some actions turn the affected joints (Figure 7) and others do not (Figure 6)"
    return DomainStructure(layout, q, c, at, schemas)


def _effect_predicates(node: Atom | SList) -> set[str]:
    """The predicates an effect can change (conditions of when are not changed)."""
    if isinstance(node, Atom):
        return set()
    if node.head == "and":
        return {p for item in node.items[1:] for p in _effect_predicates(item)}
    if node.head in ("forall", "when") and len(node.items) == 3:
        return _effect_predicates(node.items[2])
    if node.head == "not" and len(node.items) == 2:
        return _effect_predicates(node.items[1])
    return {node.head}
