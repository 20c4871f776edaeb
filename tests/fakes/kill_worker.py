"""A planner that kills the process that runs it: its supervisor's parent (a Dask worker)."""

import os
import signal
from pathlib import Path

supervisor = os.getppid()
stat = Path(f"/proc/{supervisor}/stat").read_text()
worker = int(stat.rsplit(")", 1)[1].split()[1])
os.kill(worker, signal.SIGKILL)
