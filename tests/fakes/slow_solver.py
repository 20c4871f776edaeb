"""A slow planner that also tries to escape: it records itself, daemonises a child, then solves.

``slow_solver.py DOMAIN PROBLEM PLAN RECORD_DIR DELAY``: writes its pid and that of a child that
left the session with ``setsid`` (as a daemonising planner would) into RECORD_DIR/pids, its working
directory into RECORD_DIR/dirs, sleeps DELAY seconds, then solves with planhrc's own planner and
writes the plan. Whatever kills the run must kill both processes and remove the directory.
"""

import os
import subprocess
import sys
import time
from pathlib import Path

domain, problem, plan, record, delay = sys.argv[1:6]
rec = Path(record)
rec.mkdir(parents=True, exist_ok=True)
child = os.fork()
if child == 0:
    os.setsid()
    time.sleep(600)
    os._exit(0)
with (rec / "pids").open("a") as fh:
    fh.write(f"{os.getpid()}\n{child}\n")
with (rec / "dirs").open("a") as fh:
    fh.write(os.getcwd() + "\n")
time.sleep(float(delay))
out = Path("solved")
subprocess.run(
    [sys.executable, "-m", "planhrc.cli.main", "solve", domain, problem, "--out", str(out),
     "--no-validate", "--json"],
    check=True, stdout=subprocess.DEVNULL,
)  # fmt: skip
Path(plan).write_text((out / "plan.txt").read_text())
os.kill(child, 9)
