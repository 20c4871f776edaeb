"""A planner that writes garbage where the plan should be."""

import sys

print("\x00\x01 solution?? %%%%", flush=True)
with open(sys.argv[3], "w") as fh:
    fh.write("this is not a plan\n(((\n")
