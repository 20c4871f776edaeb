"""The physics world's speed: real-time factor of physics and control without rendering, the IK's
time per call (one per control period while a link is carried), and a whole episode with the
head camera (rendering, ArUco, planning, the loop).

    python benchmarks/physics_rtf.py [--runs 3] [--camera-episode]

Prints the machine (CPU model, cores, load average) and every number with its unit. The motion
timed is Baxter turning l2 of a 3-link wooden object by 45 degrees (hold l1, grasp l2, carry it
about j2, release, go home): the test suite's one-rotation case.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tests.cells import ONE_TURN  # the same cell the tests use
from tests.test_physics_world import _cell


def machine() -> str:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return f"{cpu}, {os.cpu_count()} logical CPUs, load average {load}, Python {platform.python_version()}"


def one_rotation() -> tuple[float, float, list[float], str]:
    """(simulated s, wall s, IK seconds per call, outcome) of the 45-degree turn."""
    from planhrc.execution.robot import command_for
    from planhrc.model.rotation import Direction, MovingSide, Rotation

    sc, world, robot = _cell()
    for ik in robot.arms.ik.values():
        ik.seconds.clear()
    cmd = command_for(
        sc.task.initial,
        Rotation(2, Direction.ANTICLOCKWISE, MovingSide.DOWNSTREAM),
        1,
        0,
        world.pose,
    )
    t0, w0 = world.now(), time.perf_counter()
    out = robot.execute(cmd)
    wall = time.perf_counter() - w0
    ik = [s for a in robot.arms.ik.values() for s in a.seconds]
    return world.now() - t0, wall, ik, f"{out.status.value} {out.degrees_done:+.2f} deg"


def camera_episode() -> tuple[float, float, str]:
    """(simulated s, wall s, outcome) of the one-turn scenario with the head camera."""
    import dataclasses

    from planhrc.app.episode import build_episode
    from planhrc.sim.scenario import parse_scenario

    sc = parse_scenario(ONE_TURN, "benchmark")
    sc = dataclasses.replace(sc, world="physics", perception_mode="camera")
    w0 = time.perf_counter()
    episode = build_episode(sc)
    summary = episode.run()
    wall = time.perf_counter() - w0
    return summary.sim_time_s, wall, f"{summary.end_reason}; {summary.perceiver}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--camera-episode", action="store_true", help="also time a camera episode")
    args = ap.parse_args()
    import mujoco

    print(f"machine: {machine()}; MuJoCo {mujoco.__version__}")
    rtf, iks = [], []
    for i in range(args.runs):
        sim, wall, ik, outcome = one_rotation()
        rtf.append(sim / wall)
        iks.extend(ik)
        print(
            f"run {i + 1}: {sim:.2f} s simulated in {wall:.2f} s wall = {sim / wall:.1f}x real time ({outcome})"
        )
    print(
        f"physics + control, no rendering: median {statistics.median(rtf):.1f}x real time "
        f"over {args.runs} runs"
    )
    iks.sort()
    p95 = iks[int(0.95 * (len(iks) - 1))]
    print(
        f"IK: {len(iks)} calls, median {statistics.median(iks) * 1e3:.3f} ms, "
        f"p95 {p95 * 1e3:.3f} ms"
    )
    if args.camera_episode:
        sim, wall, outcome = camera_episode()
        print(
            f"camera episode (rendering, ArUco, planning): {sim:.1f} s simulated in {wall:.1f} s "
            f"wall = {sim / wall:.2f}x real time ({outcome})"
        )


if __name__ == "__main__":
    main()
