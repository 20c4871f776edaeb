"""The ontology knowledge base (docs/spec.md §4, Appendix 1): TBox, ABox, translation, reasoning.

Needs the ``ontology`` extra (owlready2, rdflib); the core never imports this package.
"""
