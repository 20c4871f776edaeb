"""A planner that fails with exit code 3 and writes no plan."""

import sys

sys.stderr.write("error: cannot parse the problem\n")
sys.exit(3)
