"""Types and predicate signatures of a domain, for the front end's checks of a problem's atoms.

A typed list ``a b - t c - (either u v) d`` gives a and b the type t, c the types u or v, and d
the root type ``object``; ``(:types link joint - object)`` declares each type's parent. An atom of
the problem must give its predicate as many arguments as the domain declares, each an object of
the parameter's type (or of one of its subtypes).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from planhrc.errors import PDDLError
from planhrc.pddl.sexpr import Atom, SList

ROOT = "object"
Types = tuple[str, ...]  # one type, or the alternatives of an (either ...)


def typed_list(items: Sequence[Atom | SList]) -> list[tuple[Atom, Types]]:
    """The names of a typed list with their types (``(object,)`` when the list gives none)."""
    out: list[tuple[Atom, Types]] = []
    pending: list[Atom] = []
    i = 0
    while i < len(items):
        item = items[i]
        if isinstance(item, Atom) and item.text == "-" and i + 1 < len(items):
            kind = items[i + 1]
            types = (kind.text,) if isinstance(kind, Atom) else tuple(a.text for a in kind.atoms())
            types = types[1:] if types and types[0] == "either" else types
            out += [(name, types) for name in pending]
            pending = []
            i += 2
            continue
        if isinstance(item, Atom):
            pending.append(item)
        i += 1
    return out + [(name, (ROOT,)) for name in pending]


@dataclass(frozen=True)
class Signature:
    """A predicate's parameters as the domain declares them, and their types."""

    name: str
    params: tuple[tuple[str, Types], ...]

    def describe(self) -> str:
        """``(hasangle ?a - angle ?j - joint)``."""
        parts = [f"{p} - {_kind(t)}" if t != (ROOT,) else p for p, t in self.params]
        return "(" + " ".join([self.name, *parts]) + ")"


@dataclass(frozen=True)
class DomainTypes:
    """A domain's type hierarchy and predicate signatures (both empty when it declares none)."""

    parents: Mapping[str, Types]
    predicates: Mapping[str, Signature]

    @classmethod
    def of(cls, domain: SList) -> DomainTypes:
        """Read ``(:types ...)`` and ``(:predicates ...)``."""
        types = domain.child(":types")
        parents = {a.text: t for a, t in typed_list(types.items[1:])} if types is not None else {}
        preds = domain.child(":predicates")
        sigs = {}
        for p in preds.lists() if preds is not None else []:
            params = tuple((a.text, t) for a, t in typed_list(p.items[1:]))
            sigs[p.head] = Signature(p.head, params)
        return cls(parents, sigs)

    def is_a(self, have: Types, want: Types) -> bool:
        """True when one of the object's types is one of the wanted types or below one."""
        wanted = set(want)
        if ROOT in wanted:
            return True
        for t in have:
            seen: set[str] = set()
            todo = [t]
            while todo:
                cur = todo.pop()
                if cur in wanted:
                    return True
                if cur not in seen:
                    seen.add(cur)
                    todo += self.parents.get(cur, ())
        return False

    def declared(self, kind: str) -> bool:
        """True for the root type and every type the domain declares (as a type or a parent)."""
        return kind == ROOT or kind in self.parents or any(kind in p for p in self.parents.values())


def check_objects(
    objects: Sequence[tuple[Atom, Types]], types: DomainTypes, path: str, typed: bool
) -> None:
    """Every type an object is declared with is a type of the domain (when the domain has types)."""
    if not typed:
        return
    for name, kinds in objects:
        for kind in kinds:
            if not types.declared(kind):
                known = ", ".join(sorted({ROOT, *types.parents})) or ROOT
                raise PDDLError(
                    f"{path}:{name.line}: object {name.text!r} is of type {kind!r}, which the "
                    f"domain does not declare (its types: {known})"
                )


def check_atom(node: SList, types: DomainTypes, objects: Mapping[str, Types], path: str) -> None:
    """The atom gives its predicate the declared number of arguments, each of its type."""
    sig = types.predicates.get(node.head)
    if sig is None:
        return
    args = node.items[1:]
    if len(args) != len(sig.params):
        raise PDDLError(
            f"{path}:{node.line}: predicate {node.head!r} takes {len(sig.params)} argument(s), "
            f"{sig.describe()}, but this atom gives {len(args)}"
        )
    for k, (arg, (param, want)) in enumerate(zip(args, sig.params, strict=True), start=1):
        if not isinstance(arg, Atom) or arg.text.startswith("?") or arg.text not in objects:
            continue  # a variable, a number or a nested term: judged elsewhere
        have = objects[arg.text]
        if have != (ROOT,) and not types.is_a(have, want):
            raise PDDLError(
                f"{path}:{arg.line}: argument {k} of {node.head!r} ({param}) must be "
                f"{_article(_kind(want))}, but {arg.text!r} is {_article(_kind(have))}"
            )


def _kind(types: Types) -> str:
    return types[0] if len(types) == 1 else "(either " + " ".join(types) + ")"


def _article(kind: str) -> str:
    if kind.startswith("("):
        return kind
    return ("an " if kind[:1] in "aeiou" else "a ") + kind
