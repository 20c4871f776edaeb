"""Planning: tasks, the exact built-in planner, VAL validation and results (SPEC §3)."""
