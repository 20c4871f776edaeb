"""Time plan, solve and perceive as whole processes against ``python -c pass`` and Probe (prints).

Run: .venv/bin/python benchmarks/process_start.py [--runs 15] [--probe PATH]

Every row is a whole process, started ``--runs`` times after one warm-up run (which also writes
the bytecode caches), the rows interleaved run by run (A B C … A B C …) so that a drift of a
shared machine's speed falls on all alike; the wall time is from the child's start to its exit,
the CPU time the kernel's account of the finished child. Children get the caller's environment
without ``PYTHONDONTWRITEBYTECODE`` (a user's interpreter writes its caches) and without what the
ROS wheels' start-up hook sets (``_ROS_WHEELS_BOOTSTRAP_COMPLETE``, ``LD_LIBRARY_PATH``), so the
hook runs wherever it is installed.

The task is the 20-link, 12-orientation zigzag (l1 at 0°, then 30° and 330°, free of contacts)
from all zeros, in the relative formulation: ``plan`` from the options, ``solve`` and Probe (the
paper's binary: ``--probe``, ``PLANHRC_PROBE`` or ``probe`` on PATH) from the PDDL files ``plan
--out`` writes. The frame is a rendered 5-link object (8 orientations) with the table's four
corner markers, read by ``perceive`` (its kernels as Python, as the command does for one image),
by ``perceive`` after loading the compiled kernels (what a loop does), and by a plain OpenCV ArUco
process (decode and detect only). ``python -c pass`` is timed in this environment and, when it
exists, in ``.venv-ros`` (the ROS wheels and their hook, docs/ros.md), with ``plan`` there too.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
INIT = ",".join(["0"] * 20)
GOAL = ",".join(["0"] + ["30", "330"] * 9 + ["30"])
TASK = ["--links", "20", "--orientations", "12", "--init", INIT, "--goal", GOAL]
HOOK = ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH", "PYTHONDONTWRITEBYTECODE")
ARUCO = (
    "import sys, cv2\n"
    "image = cv2.imread(sys.argv[1])\n"
    "dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)\n"
    "corners, ids, _ = cv2.aruco.ArucoDetector(dictionary).detectMarkers(image)\n"
    "print(len(ids))\n"
)
COMPILED = (
    "import sys\n"
    "from planhrc.perception import kernels\n"
    "kernels.warm()\n"
    "from planhrc.cli.main import main\n"
    "raise SystemExit(main(sys.argv[1:]))\n"
)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _time_rows(
    rows: dict[str, tuple[list[str], Path]], env: dict[str, str], runs: int
) -> dict[str, tuple[float, float, float]]:
    """Minimum and median wall, median CPU milliseconds per row, interleaved after a warm-up."""
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in rows}
    for i in range(runs + 1):
        for name, (argv, cwd) in rows.items():
            c0 = _children_cpu()
            t0 = time.perf_counter()
            done = subprocess.run(
                argv, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
            )
            wall = (time.perf_counter() - t0) * 1000
            if done.returncode not in (0, 1):
                raise SystemExit(f"{name}: {argv} exited with {done.returncode}: {done.stderr!r}")
            if i:
                times[name].append((wall, (_children_cpu() - c0) * 1000))
    return {
        name: (
            min(w for w, _ in t),
            statistics.median(w for w, _ in t),
            statistics.median(c for _, c in t),
        )
        for name, t in times.items()
    }


def _probe(given: str | None) -> Path | None:
    for candidate in (given, os.environ.get("PLANHRC_PROBE"), shutil.which("probe")):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return Path(candidate)
    return None


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main() -> None:
    """Prepare the task and the frame, time every row, print the table."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=15)
    ap.add_argument("--python", default=sys.executable, help="the commands' interpreter")
    ap.add_argument("--ros-python", default=str(ROOT / ".venv-ros" / "bin" / "python"))
    ap.add_argument("--probe", help="Probe's binary (default: PLANHRC_PROBE, or probe on PATH)")
    args = ap.parse_args()
    env = {k: v for k, v in os.environ.items() if k not in HOOK}
    py = args.python
    work = Path(tempfile.mkdtemp(prefix="planhrc-start-"))
    try:
        cli = [py, "-m", "planhrc"]
        task = work / "task"
        prepare = [*cli, "plan", *TASK, "--out", str(task), "--no-validate", "--json"]
        subprocess.run(prepare, env=env, check=True, stdout=subprocess.DEVNULL)
        frame = work / "frame.png"
        render = [*cli, "perceive-render", "--links", "5", "--orientations", "8"]
        render += ["--angles", "0,45,90,45,0", "--out", str(frame)]
        subprocess.run(render, env=env, check=True, stdout=subprocess.DEVNULL)
        domain, problem = str(task / "domain.pddl"), str(task / "problem.pddl")
        perceive = ["perceive", str(frame), "--links", "5", "--orientations", "8", "--json"]
        rows: dict[str, tuple[list[str], Path]] = {
            "python -c pass": ([py, "-c", "pass"], work),
            "plan 20x12 --json (VAL, contacts)": ([*cli, "plan", *TASK, "--json"], work),
            "plan 20x12 --json --no-validate": (
                [*cli, "plan", *TASK, "--json", "--no-validate"],
                work,
            ),
            "solve 20x12 PDDL --json (VAL)": ([*cli, "solve", domain, problem, "--json"], work),
            "perceive FRAME --json": ([*cli, *perceive], work),
            "perceive FRAME, kernels compiled": ([py, "-c", COMPILED, *perceive], work),
            "OpenCV ArUco alone, same FRAME": ([py, "-c", ARUCO, str(frame)], work),
        }
        probe = _probe(args.probe)
        if probe is not None:
            rundir = work / "probe"
            rundir.mkdir()  # Probe drops its .stats files in its working directory
            rows["Probe, same task (its binary)"] = (
                [str(probe), "-d", domain, "-i", problem, "-o", str(rundir / "plan")],
                rundir,
            )
            solve = [*cli, "solve", domain, problem, "--json", "--planner", "probe"]
            rows["solve --planner probe (VAL)"] = (solve, work)
            env["PLANHRC_PROBE"] = str(probe)
        ros = Path(args.ros_python)
        if ros.exists() and ros.absolute() != Path(py).absolute():  # both link one interpreter
            # the ROS wheels' environment: what every process paid when they shared .venv
            rows["python -c pass in .venv-ros (ROS hook)"] = ([str(ros), "-c", "pass"], work)
            rows["plan --no-validate in .venv-ros"] = (
                [str(ros), "-m", "planhrc", "plan", *TASK, "--json", "--no-validate"],
                work,
            )
        now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
        load = os.getloadavg()
        print(f"{_cpu_model()}, {os.cpu_count()} CPUs; Python {platform.python_version()}; {now}")
        print(f"commands: {py}; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
        print(
            f"{args.runs} runs per row after a warm-up, interleaved; probe: {probe or 'not found'}"
        )
        results = _time_rows(rows, env, args.runs)
        floor = results["python -c pass"][1]
        print(f"{'process':44} | wall ms min   med | cpu ms med | med - python -c pass")
        for name, (low, med, cpu) in results.items():
            print(f"{name:44} | {low:11.1f} {med:5.1f} | {cpu:10.1f} | {med - floor:+8.1f}")
        load = os.getloadavg()
        print(f"load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
