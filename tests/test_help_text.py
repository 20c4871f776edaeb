"""Every ``--help`` of the command line is plain terminal text: no reStructuredText or Markdown
markup, and every citation of the specification names a section of docs/spec.md."""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

from planhrc.cli.main import build_parser
from tests.speccite import SPEC, Spec, problems

#: Markup a terminal shows literally: ``literals``, `code`, :role:`x`, **bold**, .. directives.
MARKUP = re.compile(r"`|\*\*|:[a-z]+:|^\s*\.\. ", re.MULTILINE)


def parsers(parser: argparse.ArgumentParser, path: str) -> Iterator[tuple[str, str]]:
    """Each parser's command and help text, the subcommands' (and theirs) included."""
    yield path, parser.format_help()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from parsers(sub, f"{path} {name}")


def markup(text: str) -> list[str]:
    """The lines of a help text that carry markup."""
    return [line.strip() for line in text.splitlines() if MARKUP.search(line)]


HELP = dict(parsers(build_parser(), "planhrc"))


def test_every_command_is_there() -> None:
    commands = {path.split()[1] for path in HELP if path != "planhrc"}
    assert {"plan", "solve", "bench", "run", "demo", "soak", "perceive", "ontology"} <= commands
    assert {"planhrc ontology check", "planhrc ros run"} <= set(HELP)


@pytest.mark.parametrize("command", sorted(HELP))
def test_help_is_plain_text(command: str) -> None:
    text = HELP[command]
    assert not markup(text), f"{command} --help shows markup: {markup(text)}"
    cited = problems(text, Spec.parse(SPEC.read_text(encoding="utf-8")), Path(command))
    assert not cited, "\n".join(cited)


def test_markup_is_found() -> None:
    assert markup("``planhrc``: plan") and markup("see `planhrc planners`")
    assert markup("a :class:`Link`") and markup("**physical**") and markup("  .. note::")
    assert not markup("degrees per joint, * = any; |O|: angles of resolution 360/|O|, e.g. 4..20")
    assert not markup("seconds (default: 60); see: planhrc planners; 'planhrc ros run'")
