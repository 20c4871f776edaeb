"""Probe's command line, ``probe -d DOMAIN -i PROBLEM -o PLAN``, and either build's plan files.

The steps come from the IPC plan named by PLANHRC_FAKE_PLAN; PLANHRC_FAKE_BUILD=paper writes them to
PLAN.1 (the paper's build), anything else to PLAN (the IPC-2014 build). A ``probe.stats`` file
is dropped in the working directory, as Probe does.
"""

import os
import shutil
import sys

argv = sys.argv[1:]
out = argv[argv.index("-o") + 1]
suffix = ".1" if os.environ.get("PLANHRC_FAKE_BUILD") == "paper" else ""
shutil.copy(os.environ["PLANHRC_FAKE_PLAN"], out + suffix)
with open("probe.stats", "w") as fh:
    fh.write("expanded 12\n")
