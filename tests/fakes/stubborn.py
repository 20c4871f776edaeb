"""A planner that ignores SIGTERM and forks a child that ignores it too; the child's pid goes to argv[4]."""

import os
import signal
import sys
import time

signal.signal(signal.SIGTERM, signal.SIG_IGN)
pid = os.fork()
if pid == 0:
    while True:
        time.sleep(1)
with open(sys.argv[4], "w") as fh:
    fh.write(str(pid))
print("forked", pid, flush=True)
while True:
    time.sleep(1)
