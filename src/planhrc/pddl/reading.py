"""Any domain and problem into an encoding: checked, then read into the model where it fits.

1. The front-end checks (:mod:`planhrc.pddl.frontend`) refuse malformed input with file and line.
2. planhrc's own domains (``articulated-object-*``) and the paper's published vocabularies
   (``HasAngle``) are read by :mod:`planhrc.pddl.published`.
3. Any other domain whose actions have Figure 6 or Figure 7 semantics is recognised by its
   structure (:mod:`planhrc.pddl.recognise`), whatever its names.
4. Anything else is still an encoding: general planners solve it and VAL judges it; the built-in
   planner answers ``unsupported`` with the reason the recogniser gave.
"""

from __future__ import annotations

from pathlib import Path

from planhrc.files import read_input_text
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.frontend import CheckedPDDL, check_pddl
from planhrc.pddl.recognise import recognise_domain
from planhrc.pddl.sexpr import Atom, SList, render
from planhrc.pddl.structural import read_structural


def _read(path: Path, what: str) -> str:
    """A PDDL file as text: regular files only, size-capped, decoding errors named (files.py)."""
    return read_input_text(path, what)


def load_any(domain_path: Path, problem_path: Path) -> Encoding:
    """The encoding of a domain/problem pair; raises PDDLError (file and line) on bad input."""
    dtext, ptext = _read(domain_path, "domain"), _read(problem_path, "problem")
    checked = check_pddl(dtext, str(domain_path), ptext, str(problem_path))
    preds = checked.domain.child(":predicates")
    names = {p.head for p in preds.lists()} if preds is not None else set()
    if checked.domain_name.startswith("articulated-object-") or "hasangle" in names:
        from planhrc.pddl.published import load_encoding

        return load_encoding(domain_path, problem_path, (dtext, ptext, checked))
    structure = recognise_domain(checked.domain)
    if isinstance(structure, str):
        return _general(checked, dtext, ptext, f"not an articulated-object domain: {structure}")
    found = read_structural(checked, structure, problem_path.stem)
    if isinstance(found, str):
        return _general(checked, dtext, ptext, f"not an articulated-object problem: {found}")
    task, vocabulary = found
    kind = f"recognised-{task.formulation.value}"
    return Encoding.of_texts(task, dtext, ptext, vocabulary, kind)


def _general(checked: CheckedPDDL, dtext: str, ptext: str, reason: str) -> Encoding:
    return Encoding.of_texts(None, dtext, ptext, None, "pddl", reason, _trivial(checked.problem))


def _trivial(problem: SList) -> bool | None:
    """Whether the goal holds in the initial state, when the goal is a conjunction of atoms."""
    init, goal = problem.child(":init"), problem.child(":goal")
    if init is None or goal is None:
        return None
    facts = {render(x) for x in init.items[1:]}
    atoms: list[Atom | SList] = list(goal.items[1:])
    wanted = []
    while atoms:
        node = atoms.pop()
        if isinstance(node, SList) and node.head == "and":
            atoms += node.items[1:]
        elif isinstance(node, SList) and not node.lists() and node.head not in ("not", "="):
            wanted.append(render(node))
        else:
            return None
    return all(w in facts for w in wanted)
