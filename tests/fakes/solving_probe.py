"""Probe's command line (``-d DOMAIN -i PROBLEM -o PLAN``), solved by planhrc's own planner."""

import subprocess
import sys
from pathlib import Path

argv = sys.argv[1:]
domain, problem, plan = (argv[argv.index(flag) + 1] for flag in ("-d", "-i", "-o"))
subprocess.run(
    [sys.executable, "-m", "planhrc.cli.main", "solve", domain, problem, "--out", "solved",
     "--no-validate", "--json"],
    check=True, stdout=subprocess.DEVNULL,
)  # fmt: skip
Path(plan + ".1").write_text(Path("solved/plan.txt").read_text())
