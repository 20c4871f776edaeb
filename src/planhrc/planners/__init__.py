"""PDDL planner backends behind the contract of :mod:`planhrc.planning.backend`, and their registry."""
