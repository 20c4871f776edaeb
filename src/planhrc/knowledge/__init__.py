"""Knowledge: states as sets of ground predicates, expected states, compatibility (SPEC §4)."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from planhrc.knowledge.base import KnowledgeBase, MemoryKnowledgeBase, first_compatible
    from planhrc.knowledge.state import Fact, State, compatible, goal_facts, state_of

#: Where each public name lives; imported on first use, so that importing one module of
#: the package does not load the others.
_HOME = {
    "KnowledgeBase": "planhrc.knowledge.base",
    "MemoryKnowledgeBase": "planhrc.knowledge.base",
    "first_compatible": "planhrc.knowledge.base",
    "Fact": "planhrc.knowledge.state",
    "State": "planhrc.knowledge.state",
    "compatible": "planhrc.knowledge.state",
    "goal_facts": "planhrc.knowledge.state",
    "state_of": "planhrc.knowledge.state",
}
__all__ = [
    "Fact",
    "KnowledgeBase",
    "MemoryKnowledgeBase",
    "State",
    "compatible",
    "first_compatible",
    "goal_facts",
    "state_of",
]


def __getattr__(name: str) -> Any:
    """The public name ``name`` of ``planhrc.knowledge``, imported from its module."""
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'planhrc.knowledge' has no attribute {name!r}")
    return getattr(importlib.import_module(home), name)
