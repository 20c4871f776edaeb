"""PDDL: the paper's two formulations, the published benchmark's vocabularies, IPC plans."""
