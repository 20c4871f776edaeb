"""Predicate individuals and ground facts in the generated PDDL's names (eq. 18–23).

A fact is the tuple the core uses, ``("hasorientation", "angle90", "j2")``: the PDDL predicate
name in lower case and its arguments in PDDL order. Its individual (``hasorientation_angle90_j2``)
has the paper's ``arg1``/``arg2``/``arg3`` (eq. 21, 23). Names are never parsed back: facts are
read from the argument properties.
"""

from __future__ import annotations

from collections.abc import Iterable
from fractions import Fraction
from typing import Any

from planhrc.errors import InvalidValueError
from planhrc.knowledge.state import Fact, State
from planhrc.model.orientations import OrientationSet
from planhrc.ontology.tbox import SIGNATURE, SIGNATURES, PredicateSignature

_BY_PDDL = {(s.pddl.lower(), len(s.types)): s for s in SIGNATURES}


def signature_of(ind: Any) -> PredicateSignature:
    """The signature of a predicate individual's class."""
    for c in ind.is_a:
        sig = SIGNATURE.get(getattr(c, "name", ""))
        if sig is not None:
            return sig
    raise InvalidValueError(f"{ind.name} is not an instance of a predicate class")


def term(ind: Any) -> str:
    """An argument as PDDL writes it: a schema variable (``?l1``) or an object's name."""
    var = getattr(ind, "variableName", None)
    return str(var) if var else str(ind.name)


def read_atom(ind: Any) -> Fact:
    """The fact (or lifted atom) a predicate individual asserts, in PDDL order."""
    sig = signature_of(ind)
    args = []
    for k in sig.args:
        values = getattr(ind, f"arg{k}")
        if len(values) != 1:
            raise InvalidValueError(
                f"{ind.name}: {sig.cls} needs exactly one arg{k} (eq. 8–14), it has "
                f"{len(values)}: " + ", ".join(term(v) for v in values)
            )
        args.append(term(values[0]))
    return (sig.pddl.lower(), *args)


def read_atoms(inds: Iterable[Any]) -> State:
    """The facts of several predicate individuals."""
    return frozenset(read_atom(i) for i in inds)


def pddl_atom(fact: Fact) -> str:
    """``(HasOrientation angle90 j2)`` in the domain's spelling."""
    sig = _BY_PDDL[fact[0], len(fact) - 1]
    return "(" + " ".join((sig.pddl, *fact[1:])) + ")"


def _name(fact: Fact) -> str:
    return "_".join(("equal" if fact[0] == "=" else fact[0], *fact[1:]))


class FactIndex:
    """Get-or-create the ABox individuals of objects and ground facts, with a name cache."""

    def __init__(self, tbox: Any, abox: Any) -> None:
        self.tbox = tbox
        self.abox = abox
        self._cache: dict[str, Any] = {}

    def find(self, name: str) -> Any:
        """The ABox individual of a name, or None."""
        ind = self._cache.get(name)
        if ind is None:
            ind = self.abox[name]
            if ind is not None:
                self._cache[name] = ind
        return ind

    def remember(self, ind: Any) -> Any:
        """Cache an individual created elsewhere; return it."""
        self._cache[ind.name] = ind
        return ind

    def forget(self, name: str) -> None:
        """Drop a name from the cache (its individual is being destroyed)."""
        self._cache.pop(name, None)

    def obj(self, name: str) -> Any:
        """An existing object individual (link, joint, orientation)."""
        ind = self.find(name)
        if ind is None:
            raise InvalidValueError(f"{name!r} is not an object of this knowledge base")
        return ind

    def add_object(self, cls: str, name: str) -> Any:
        """A Link, Joint or Orientation individual."""
        ind = self.find(name)
        if ind is None:
            with self.abox:
                ind = getattr(self.tbox, cls)(name)
            self._cache[name] = ind
        return ind

    def add_orientations(self, o: OrientationSet) -> list[Any]:
        """The Orientation individuals of O, with their degrees and position (eq. 11)."""
        from planhrc.pddl.names import orientation_name

        out = []
        for i, a in enumerate(o.angles):
            ind = self.add_object("Orientation", orientation_name(a))
            ind.degrees = float(a)
            ind.orientationIndex = i
            out.append(ind)
        return out

    def orientation(self, name: str, degrees: Fraction | None = None) -> Any:
        """An orientation by name; one outside O is created (for the reasoner to reject)."""
        ind = self.find(name)
        if ind is None and degrees is not None:
            ind = self.add_object("Orientation", name)
            ind.degrees = float(degrees)
        if ind is None:
            raise InvalidValueError(f"{name!r} is not an orientation of this knowledge base")
        return ind

    def destroy(self, name: str) -> None:
        """Remove an individual and every assertion about it."""
        import owlready2 as ow

        ind = self.find(name)
        if ind is not None:
            self._cache.pop(name, None)
            ow.destroy_entity(ind)

    def fact(self, fact: Fact) -> Any:
        """The predicate individual of a ground fact (eq. 20–23)."""
        name = _name(fact)
        ind = self.find(name)
        if ind is not None:
            return ind
        key = (fact[0], len(fact) - 1)
        if key not in _BY_PDDL:
            raise InvalidValueError(f"{fact}: no predicate {fact[0]} of arity {key[1]}")
        sig = _BY_PDDL[key]
        args = [self.obj(a) for a in fact[1:]]
        with self.abox:
            ind = getattr(self.tbox, sig.cls)(name)
            for pos, k in enumerate(sig.args):
                setattr(ind, f"arg{k}", [args[pos]])
        self._cache[name] = ind
        return ind

    def atom(self, atom: Fact, variables: dict[str, Any], prefix: str) -> Any:
        """A partly ground atom of a step's conditional effect: ``?``-terms are schema variables."""
        sig = _BY_PDDL[atom[0], len(atom) - 1]
        args = [variables[a] if a.startswith("?") else self.obj(a) for a in atom[1:]]
        with self.abox:
            ind = getattr(self.tbox, sig.cls)(prefix + "__" + _name(atom).replace("?", "v"))
            for pos, k in enumerate(sig.args):
                setattr(ind, f"arg{k}", [args[pos]])
        return ind

    def facts(self, facts: Iterable[Fact]) -> list[Any]:
        """Individuals of several facts, in a stable order."""
        return [self.fact(f) for f in sorted(facts)]
