"""The application layer: the composition root that picks the knowledge base (ontology or memory)
and the perceiver (camera or simulated) of an episode, with plain imports."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planhrc.lazy import lazy_getattr

if TYPE_CHECKING:
    from planhrc.app.episode import (
        build_episode,
        default_knowledge_base,
        make_perceiver,
        ontology_knowledge_base,
    )
    from planhrc.sim.scenario import load_scenario

#: Where each public name lives; imported on first use, so that importing one module of
#: the package does not load the others.
_HOME = {
    "build_episode": "planhrc.app.episode",
    "default_knowledge_base": "planhrc.app.episode",
    "make_perceiver": "planhrc.app.episode",
    "ontology_knowledge_base": "planhrc.app.episode",
    "load_scenario": "planhrc.sim.scenario",
}
__all__ = [
    "build_episode",
    "default_knowledge_base",
    "load_scenario",
    "make_perceiver",
    "ontology_knowledge_base",
]


__getattr__ = lazy_getattr(__name__, _HOME)
