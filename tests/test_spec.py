"""docs/spec.md is the specification the code cites: every citation in the repository names one of
its sections, every section links to the code that implements it, the README links it."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

from tests.speccite import HEADING, ROOT, SPEC, Spec, problems, slug

#: Where citations live: the package (code, help texts, the dashboard's page), docs, tests, tools.
SCANNED_DIRS = ("src", "docs", "tests", "benchmarks", "scripts", ".ci")
SCANNED_FILES = ("README.md", "pyproject.toml", "dev")
TEXT_SUFFIXES = {".py", ".md", ".js", ".html", ".css", ".yaml", ".yml", ".toml", ".sh", ".txt"}
SKIPPED_DIRS = {"__pycache__", "fixtures"}  # fixtures: third-party files, not ours to cite in

SPEC_TEXT = SPEC.read_text(encoding="utf-8")
THE_SPEC = Spec.parse(SPEC_TEXT)


def scanned_files() -> Iterator[Path]:
    """Every text file of ours in which a citation of the spec may appear."""
    for name in SCANNED_FILES:
        if (ROOT / name).is_file():
            yield ROOT / name
    for top in SCANNED_DIRS:
        for path in sorted((ROOT / top).rglob("*")):
            parts = set(path.relative_to(ROOT).parts)
            if path.is_file() and path.suffix in TEXT_SUFFIXES and not parts & SKIPPED_DIRS:
                yield path


def test_every_citation_names_a_section_of_the_spec() -> None:
    found = []
    files = list(scanned_files())
    assert len(files) > 100  # the package, the docs and the tests were all read
    for path in files:
        text = path.read_text(encoding="utf-8")
        found += problems(text, THE_SPEC, path, is_spec=path == SPEC)
    assert not found, "\n".join(found)


#: The section sign, kept out of this file's literal text: the scan above reads this file too.
S = "\u00a7"


def test_a_wrong_citation_is_found() -> None:
    spec = Spec.parse(f"## {S}1 One\n### {S}1.1 Sub\n## {S}2 Two\n")
    here = ROOT / "src" / "x.py"
    assert problems(f"docs/spec.md {S}1, {S}1.1 and {S}2; (docs/spec.md {S}2)", spec, here) == []
    text = f"a\ndocs/spec.md {S}1.2\n(SPEC {S}2) ({S}1) docs/spec.md {S}1, {S}7"
    bad = problems(text, spec, here)
    assert [p.split(": ", 1)[0] for p in bad] == [f"{here}:2"] + [f"{here}:3"] * 3
    assert f"{S}1.2, which has no such section" in bad[0] and f"{S}7, which" in bad[1]
    assert f"(SPEC {S}2)" in bad[2] and f"({S}1)" in bad[3]
    # the spec's own cross references must exist too
    own = problems(f"## {S}1 One\nsee {S}1 and {S}3\n", spec, SPEC, is_spec=True)
    assert len(own) == 1 and f"{S}3" in own[0]


def test_a_link_to_a_missing_heading_is_found() -> None:
    spec = Spec.parse(f"## {S}8 Geometry and feasibility (beyond the paper)\n")
    assert spec.anchors == {"8-geometry-and-feasibility-beyond-the-paper"}
    doc = ROOT / "docs" / "x.md"
    good = f"[docs/spec.md {S}8](spec.md#8-geometry-and-feasibility-beyond-the-paper)"
    assert problems(good, spec, doc) == []
    bad = problems(f"[docs/spec.md {S}8](spec.md#8-geometry)", spec, doc)
    assert len(bad) == 1 and "#8-geometry, which is no heading" in bad[0]
    readme = problems("[spec](docs/spec.md#nowhere) [other](docs/x.md#nowhere)", spec, ROOT / "R")
    assert len(readme) == 1 and "#nowhere" in readme[0]


def test_sections_are_numbered_in_order_and_link_their_code() -> None:
    headings = [(len(m.group(1)), m.group(3), m.group(4)) for m in HEADING.finditer(SPEC_TEXT)]
    tops = [n for level, n, _ in headings if level == 2]
    assert tops == [str(k) for k in range(1, len(tops) + 1)] and len(tops) >= 8
    last: dict[str, int] = {}
    for level, number, title in headings:
        if level == 3:
            top, sub = number.split(".")
            assert int(sub) == last.get(top, 0) + 1, f"§{number} {title} is out of order"
            last[top] = int(sub)
    titles = re.findall(r"^#{1,6} (.+)$", SPEC_TEXT, re.MULTILINE)
    assert len({slug(t) for t in titles}) == len(titles), "two headings share an anchor"
    # every top-level section links to at least one module, and every link leads somewhere
    for part in re.split(r"^## ", SPEC_TEXT, flags=re.MULTILINE)[1:]:
        assert "](../src/planhrc/" in part, f"{part.split()[0]} links no module"
    for target in re.findall(r"\]\(([^()\s#]+)(?:#[^()\s]*)?\)", SPEC_TEXT):
        assert (SPEC.parent / target).exists(), f"docs/spec.md links to a missing {target}"
    for anchor in re.findall(r"\]\(#([^()\s]+)\)", SPEC_TEXT):
        assert anchor in THE_SPEC.anchors, f"docs/spec.md links to its missing #{anchor}"


def test_the_readme_links_the_spec() -> None:
    assert "](docs/spec.md)" in (ROOT / "README.md").read_text(encoding="utf-8")
