"""PDDL: the one description of the formulations, the PDDL it renders, encodings and IPC plans."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planhrc.lazy import lazy_getattr

if TYPE_CHECKING:
    from planhrc.pddl.actions import GroundAction, NativeVocabulary, Vocabulary, render_plan
    from planhrc.pddl.encoding import Encoding
    from planhrc.pddl.formulations import PREDICATES, DomainOptions, describe_domain
    from planhrc.pddl.native import generate_domain, generate_problem
    from planhrc.pddl.plans import format_plan, parse_plan
    from planhrc.pddl.schema import (
        ActionSchema,
        Conditional,
        DomainDescription,
        Literal,
        PredicateDecl,
    )

#: Where each public name lives; imported on first use, so that importing one module of
#: the package does not load the others.
_HOME = {
    "GroundAction": "planhrc.pddl.actions",
    "Vocabulary": "planhrc.pddl.actions",
    "render_plan": "planhrc.pddl.actions",
    "Encoding": "planhrc.pddl.encoding",
    "PREDICATES": "planhrc.pddl.formulations",
    "DomainOptions": "planhrc.pddl.formulations",
    "describe_domain": "planhrc.pddl.formulations",
    "NativeVocabulary": "planhrc.pddl.actions",
    "generate_domain": "planhrc.pddl.native",
    "generate_problem": "planhrc.pddl.native",
    "format_plan": "planhrc.pddl.plans",
    "parse_plan": "planhrc.pddl.plans",
    "ActionSchema": "planhrc.pddl.schema",
    "Conditional": "planhrc.pddl.schema",
    "DomainDescription": "planhrc.pddl.schema",
    "Literal": "planhrc.pddl.schema",
    "PredicateDecl": "planhrc.pddl.schema",
}
__all__ = [
    "PREDICATES",
    "ActionSchema",
    "Conditional",
    "DomainDescription",
    "DomainOptions",
    "Encoding",
    "GroundAction",
    "Literal",
    "NativeVocabulary",
    "PredicateDecl",
    "Vocabulary",
    "describe_domain",
    "format_plan",
    "generate_domain",
    "generate_problem",
    "parse_plan",
    "render_plan",
]


__getattr__ = lazy_getattr(__name__, _HOME)
