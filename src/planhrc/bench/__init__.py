"""Benchmarks: the paper's instance grid (SPEC §7) and timing of planners over it."""
