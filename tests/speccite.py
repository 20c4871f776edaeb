"""Citations of docs/spec.md: its numbered headings, and what a text cites of it that it lacks.

The one form of citation (docs/spec.md's introduction): ``docs/spec.md §N`` or ``§N.M``, several
at once as ``docs/spec.md §1, §2`` (also ``and``, ``or``, ``–``). Any other use of a section sign
with a number outside docs/spec.md (after ``SPEC``, or alone in brackets) is a problem, as is a
Markdown link to a heading of docs/spec.md that does not exist.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "docs" / "spec.md"

_NUMBER = r"§\d+(?:\.\d+)*"
HEADING = re.compile(r"^(#{2,4}) (§(\d+(?:\.\d+)*)) (.+)$", re.MULTILINE)
CITATION = re.compile(rf"docs/spec\.md\s+({_NUMBER}(?:(?:,\s+|\s+and\s+|\s+or\s+|–){_NUMBER})*)")
NUMBER = re.compile(_NUMBER)
SECTION_SIGN = re.compile(r"§\s*\d")  # a section sign with a number: a citation of some kind
LINK = re.compile(r"\]\(([^()\s#]*spec\.md)(?:#([^()\s]*))?\)")


def slug(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


@dataclass(frozen=True)
class Spec:
    """The numbered sections of docs/spec.md and the anchors of all its headings."""

    sections: frozenset[str]
    anchors: frozenset[str]

    @classmethod
    def parse(cls, text: str) -> Spec:
        """Sections from ``## §N Title`` / ``### §N.M Title`` headings."""
        sections = frozenset(m.group(3) for m in HEADING.finditer(text))
        titles = re.findall(r"^#{1,6} (.+)$", text, re.MULTILINE)
        return cls(sections, frozenset(slug(t) for t in titles))


def problems(text: str, spec: Spec, where: Path, *, is_spec: bool = False) -> list[str]:
    """What ``text`` (the file ``where``) cites of the spec that the spec lacks, each as one line:
    a citation of a section that does not exist, a section sign used in another form (the spec's
    own cross references ``§N`` excepted, which must exist too), a link to a missing heading."""
    out: list[str] = []

    def line(pos: int) -> str:
        return f"{where}:{text.count(chr(10), 0, pos) + 1}"

    covered: list[tuple[int, int]] = []
    for m in CITATION.finditer(text):
        covered.append(m.span())
        for n in NUMBER.findall(m.group(1)):
            if n[1:] not in spec.sections:
                out.append(f"{line(m.start())}: cites docs/spec.md {n}, which has no such section")
    if is_spec:
        covered += [m.span() for m in HEADING.finditer(text)]
        for m in NUMBER.finditer(text):
            if m.group()[1:] not in spec.sections:
                out.append(f"{line(m.start())}: refers to {m.group()}, which is no section")
    else:
        for m in SECTION_SIGN.finditer(text):
            if not any(a <= m.start() < b for a, b in covered):
                found = text[max(0, m.start() - 12) : m.end() + 4].replace("\n", " ")
                out.append(
                    f"{line(m.start())}: {found.strip()!r} is not a citation of the form "
                    "'docs/spec.md §N'"
                )
    for m in LINK.finditer(text):
        target = (where.parent / m.group(1)).resolve()
        if target != SPEC.resolve():
            continue
        anchor = m.group(2)
        if anchor and anchor not in spec.anchors:
            out.append(f"{line(m.start())}: links to docs/spec.md#{anchor}, which is no heading")
    return out
