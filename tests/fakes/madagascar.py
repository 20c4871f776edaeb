"""Madagascar's command line and plan formats: ``M [-Q] [-m MB] DOMAIN PROBLEM -o PLAN``.

The steps come from the IPC plan named by PLANHRC_FAKE_PLAN; they are written as Madagascar
writes them (``STEP 0: act(a,b) act(c,d)``, two actions per step, or with -Q ``0 : (act a b)``).
The argv goes to PLANHRC_FAKE_ARGV, and an ``M.stats`` file is dropped in the working directory.
"""

import os
import sys

argv = sys.argv[1:]
quiet = "-Q" in argv
out = argv[argv.index("-o") + 1]
with open(os.environ["PLANHRC_FAKE_ARGV"], "w") as fh:
    fh.write("\n".join(argv))
with open(os.environ["PLANHRC_FAKE_PLAN"]) as fh:
    steps = [line.strip().strip("()").split() for line in fh if line.strip() and line[0] != ";"]
with open("M.stats", "w") as fh:
    fh.write("time 0.01\n")
with open(out, "w") as fh:
    for t in range(0, len(steps), 2):
        group = steps[t : t + 2]
        if quiet:
            fh.writelines(f"{t // 2} : ({' '.join(s)})\n" for s in group)
        else:
            fh.write(
                f"STEP {t // 2}: " + " ".join(f"{s[0]}({','.join(s[1:])})" for s in group) + "\n"
            )
print("PLAN FOUND: ", len(steps), "steps")
