"""PDDL as s-expressions with their lines and offsets: for checks that name the line, and edits.

The ``pddl`` package parses PDDL into a model but forgets where each part came from; a front end
that refuses input must say the file and line, and VAL's segments rewrite one section of a
problem in place. This reader keeps both; names are lowercased (PDDL is case-insensitive).
"""

from __future__ import annotations

from dataclasses import dataclass

from planhrc.errors import PDDLError


@dataclass(frozen=True)
class Atom:
    """A name, variable or number, lowercased, and the line it is on."""

    text: str
    line: int


@dataclass(frozen=True)
class SList:
    """A parenthesised list: its items, its first line and its [start, end) offsets in the text."""

    items: tuple[Atom | SList, ...]
    line: int
    start: int
    end: int

    @property
    def head(self) -> str:
        """The first item's text when it is an atom (``:init``, ``and``, a predicate), else ''."""
        return self.items[0].text if self.items and isinstance(self.items[0], Atom) else ""

    def child(self, head: str) -> SList | None:
        """The first sub-list whose head is ``head``."""
        for item in self.items:
            if isinstance(item, SList) and item.head == head:
                return item
        return None

    def atoms(self) -> list[Atom]:
        """The atoms directly inside the list (sub-lists skipped)."""
        return [i for i in self.items if isinstance(i, Atom)]

    def lists(self) -> list[SList]:
        """The sub-lists directly inside the list."""
        return [i for i in self.items if isinstance(i, SList)]


Node = Atom | SList


def parse_sexpr(text: str, source: str, what: str = "file") -> SList:
    """The one top-level list of a PDDL file; raises PDDLError naming the file and line."""
    bad = f"malformed PDDL {what}"
    stack: list[tuple[list[Node], int, int]] = []
    top: list[SList] = []
    line, i, n = 1, 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
        elif c == ";":
            while i < n and text[i] != "\n":
                i += 1
            continue
        elif c == "(":
            stack.append(([], line, i))
        elif c == ")":
            if not stack:
                raise PDDLError(f"{source}:{line}: {bad}: unbalanced ')'")
            items, first, start = stack.pop()
            node = SList(tuple(items), first, start, i + 1)
            if stack:
                stack[-1][0].append(node)
            else:
                top.append(node)
        elif not c.isspace():
            j = i
            while j < n and not text[j].isspace() and text[j] not in "();":
                j += 1
            if not stack:
                raise PDDLError(f"{source}:{line}: {bad}: {text[i:j]!r} outside the (define ...)")
            stack[-1][0].append(Atom(text[i:j].lower(), line))
            i = j
            continue
        i += 1
    if stack:
        raise PDDLError(f"{source}:{stack[-1][1]}: {bad}: '(' is never closed")
    if len(top) != 1 or top[0].head != "define":
        raise PDDLError(f"{source}: {bad}: expected one (define ...), found {len(top)} lists")
    return top[0]


def render(node: Node) -> str:
    """The s-expression as one normalised line: ``(hasorientation angle0 j1)``."""
    if isinstance(node, Atom):
        return node.text
    return "(" + " ".join(render(i) for i in node.items) + ")"


def section_atoms(text: str, key: str) -> list[str] | None:
    """The ground atoms of a problem section such as ``:init``; None if it holds anything else."""
    root = parse_sexpr(text, "problem")
    sec = root.child(key)
    if sec is None:
        return None
    out = []
    for item in sec.items[1:]:
        if not isinstance(item, SList) or item.lists() or item.head in ("not", "=", "at"):
            return None
        out.append(render(item))
    return out


def replace_section(text: str, key: str, new: str) -> str:
    """The text with one top-level section (e.g. ``(:init ...)``) replaced by ``new``."""
    sec = parse_sexpr(text, "problem").child(key)
    if sec is None:
        raise PDDLError(f"the problem has no ({key} ...) section")
    return text[: sec.start] + new + text[sec.end :]
