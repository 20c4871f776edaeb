"""An anytime planner: writes each plan file given after PLAN as PLAN.1, PLAN.2, … (last best)."""

import shutil
import sys

plan = sys.argv[3]
for i, source in enumerate(sys.argv[4:], start=1):
    shutil.copy(source, f"{plan}.{i}")
print(f"wrote {len(sys.argv) - 4} plans")
