"""A planner that crashes: some output, then SIGABRT."""

import os
import sys

print("parsing domain", sys.argv[1], flush=True)
sys.stderr.write("fatal: something broke\n")
sys.stderr.flush()
os.abort()
