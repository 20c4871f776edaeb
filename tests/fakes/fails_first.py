"""A planner that fails its first calls, then solves: ``fails_first.py DOMAIN PROBLEM PLAN COUNTER N``.

Each call adds one to the number in the file COUNTER; the first N calls exit 3 without a plan (a
planner error, no proof that no plan exists), later ones solve with planhrc's own planner.
"""

import subprocess
import sys
from pathlib import Path

domain, problem, plan, counter, failures = sys.argv[1:6]
count = Path(counter)
calls = int(count.read_text()) + 1 if count.exists() else 1
count.write_text(str(calls))
if calls <= int(failures):
    print(f"call {calls}: failing on purpose", file=sys.stderr)
    sys.exit(3)
out = Path("solved")
subprocess.run(
    [sys.executable, "-m", "planhrc.cli.main", "solve", domain, problem, "--out", str(out),
     "--no-validate", "--json"],
    check=True, stdout=subprocess.DEVNULL,
)  # fmt: skip
Path(plan).write_text((out / "plan.txt").read_text())
