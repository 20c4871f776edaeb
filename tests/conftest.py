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
