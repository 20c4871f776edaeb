"""Time ``planhrc plan`` as a whole process, 20 links × 12 orientations (prints medians).

Run: .venv/bin/python benchmarks/cli_process.py [--runs 20] [--python OTHER/bin/python]

Each variant is started ``--runs`` times after one warm-up run (which also writes the bytecode
caches); the wall time is from the start of the child to its exit. ``python -c pass`` is the
interpreter's own floor in this environment. The ROS wheels install a ``.pth`` start-up hook
(``ros_wheels_bootstrapper``) that re-executes the interpreter once to set LD_LIBRARY_PATH, unless
``_ROS_WHEELS_BOOTSTRAP_COMPLETE`` is set; every variant is timed both ways, so the share of that
hook, which the project does not control, is measured rather than guessed. ``--python`` times
another interpreter with planhrc installed (e.g. a venv without the ``ros`` extra, as ``./dev demo``
makes). Each figure is printed as the minimum (the machine's best, robust to other work on a shared
host) and the median (what a run typically took at the printed load).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import time

INIT = ",".join(["0"] * 20)
GOAL = ",".join(["0"] + ["30", "330"] * 9 + ["30"])  # a zigzag: free of contacts
PLAN = ["-m", "planhrc.cli.main", "plan", "--links", "20", "--orientations", "12"]
PLAN += ["--init", INIT, "--goal", GOAL, "--json"]
VARIANTS = {
    "python -c pass": ["-c", "pass"],
    "plan --no-validate --ignore-collisions": [*PLAN, "--no-validate", "--ignore-collisions"],
    "plan --ignore-collisions (VAL)": [*PLAN, "--ignore-collisions"],
    "plan --no-validate (contacts checked)": [*PLAN, "--no-validate"],
    "plan (VAL, contacts checked)": PLAN,
}


def _time(
    argv: list[str], envs: list[dict[str, str]], runs: int
) -> list[tuple[float, float, float]]:
    """Minimum and median wall, median CPU milliseconds per environment, runs interleaved (A B A B …)
    after a warm-up, so that a drift of the shared machine's speed falls on both alike."""
    out: list[list[tuple[float, float]]] = [[] for _ in envs]
    for i in range(runs + 1):
        for env, times in zip(envs, out, strict=True):
            c0 = _children_cpu()
            t0 = time.perf_counter()
            code = subprocess.run(argv, env=env, stdout=subprocess.DEVNULL, check=False).returncode
            wall = (time.perf_counter() - t0) * 1000
            if code != 0:
                raise SystemExit(f"{argv} exited with {code}")
            if i:
                times.append((wall, (_children_cpu() - c0) * 1000))
    return [
        (
            min(w for w, _ in t),
            statistics.median(w for w, _ in t),
            statistics.median(c for _, c in t),
        )
        for t in out
    ]


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    """Print one row per variant: with the ROS start-up hook, and with it already satisfied."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--python", default=sys.executable, help="the interpreter to time")
    args = ap.parse_args()
    # This interpreter has itself been through the hook: undo what it set for the first variant.
    drop = ("PYTHONDONTWRITEBYTECODE", "_ROS_WHEELS_BOOTSTRAP_COMPLETE")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    done = {**env, "_ROS_WHEELS_BOOTSTRAP_COMPLETE": "1"}
    print(f"{_cpu_model()}, Python {platform.python_version()}, {args.python}")
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs, {args.runs} runs each")
    print(f"{'':40} | {'with the ROS hook (if installed)':^26} | {'without the ROS hook':^26}")
    print(f"{'variant':40} | wall ms min  med | cpu med | wall ms min  med | cpu med")
    for name, extra in VARIANTS.items():
        argv = [args.python, *extra]
        (hm, hw, hc), (dm, dw, dc) = _time(argv, [env, done], args.runs)
        print(f"{name:40} | {hm:11.1f} {hw:5.1f} | {hc:7.1f} | {dm:11.1f} {dw:5.1f} | {dc:7.1f}")


def _cpu_model() -> str:
    """The CPU's model name (``lscpu``'s), or the platform's machine when /proc cannot say."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


if __name__ == "__main__":
    main()
