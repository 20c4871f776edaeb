"""Shared fixtures: the paper's published benchmark and a corpus of named example problems."""

from __future__ import annotations

from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"
PACO = FIXTURES / "paco"


@pytest.fixture(scope="session")
def paco() -> Path:
    """The published benchmark (domains, problems, logs)."""
    return PACO


def anchor(name: str) -> Path | None:
    """A binary of the paper's planners built for testing here (``../shared/anchors/bin`` beside
    the repository, or the directory in PLANHRC_ANCHORS); None when absent (the tests skip)."""
    import os

    base = os.environ.get("PLANHRC_ANCHORS")
    where = Path(base) if base else Path(__file__).resolve().parents[2] / "shared/anchors/bin"
    path = where / name
    return path if path.is_file() and os.access(path, os.X_OK) else None
