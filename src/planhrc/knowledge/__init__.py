"""Knowledge: states as ground predicates, expected states, compatibility (docs/spec.md §4.1)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planhrc.lazy import lazy_getattr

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


__getattr__ = lazy_getattr(__name__, _HOME)
