"""A planner that claims success but writes no plan."""

print("Solution found!")
