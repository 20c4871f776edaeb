"""A planner that never finishes."""

import time

print("searching...", flush=True)
while True:
    time.sleep(1)
