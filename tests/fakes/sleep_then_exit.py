"""A planner that works for SECONDS and stops without a plan: ``DOMAIN PROBLEM PLAN SECONDS``."""

import sys
import time

time.sleep(float(sys.argv[4]))
print("no plan")
