"""Benchmarks: the paper's instance grid (docs/spec.md §7) and timing of planners over it."""
