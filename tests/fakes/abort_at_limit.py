"""A planner that allocates until the memory limit refuses, then aborts (SIGABRT), as MpC does."""

import os

blocks = []
try:
    while True:
        blocks.append(bytearray(32 * 1024 * 1024))
except MemoryError:
    os.abort()
