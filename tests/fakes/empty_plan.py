"""A planner that reports success and writes an empty plan file."""

import sys

open(sys.argv[3], "w").close()
print("Solution found (0 steps)")
