"""Knowledge: states as sets of ground predicates, expected states, compatibility (SPEC §4)."""
