"""Load on the dashboard: viewers watching a soak-like live run; events lost and decision time.

Runs the same seeded live episode twice, paced to the wall clock: once with no viewer, once with
VIEWERS concurrent viewers (in a separate process, as browsers would be) reading the event stream
and checking its numbering. Prints the events each viewer lost and the monitor's time per
decision in both runs. Everything stays on 127.0.0.1.

Run: .venv/bin/python benchmarks/dashboard_load.py [--viewers 20] [--seconds 120] [--speed 10]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from typing import Any

from planhrc.dashboard.backend import LiveBackend
from planhrc.dashboard.live import LiveOptions, LiveSession
from planhrc.dashboard.security import new_token
from planhrc.dashboard.serve import DashboardServer
from planhrc.dashboard.server import DashboardConfig
from planhrc.sim.scenario import parse_scenario

SCENARIO = """
name: dashboard-load
description: soak-like live run, a meddling operator who also helps, random robot faults
seed: {seed}
object: {{links: 6, orientations: 8}}
initial: [0, 45, 315, 90, 0, 45]
goal: [0, 0, 90, 270, 45, 0]
perception: {{mode: {perception}, sigma_deg: 1.0, occlusion: 0.02}}
robot: {{random_faults: {{grasp_fails: 0.05, stops_partway: 0.05, obstructed: 0.03}}}}
human: {{random: {{rate_per_s: 0.05, budget: 1000000, active_s: 1000000000, helps: true}}}}
"""


def run(viewers: int, seconds: float, speed: float, seed: int, perception: str) -> dict[str, Any]:
    """One paced live run with ``viewers`` viewers; decision times and the viewers' reports."""
    scenario = parse_scenario(SCENARIO.format(seed=seed, perception=perception), "load.yaml")
    session = LiveSession(scenario, options=LiveOptions(speed=speed))
    server = DashboardServer(DashboardConfig(new_token(), LiveBackend(session)), port=0)
    url = server.start_in_thread().split("#")[0]
    probe = None
    if viewers:
        probe = subprocess.Popen(
            [sys.executable, "-m", "planhrc.dashboard.probe", url, str(viewers), str(seconds + 2)],
            stdout=subprocess.PIPE,
            text=True,
        )
        time.sleep(1.0)  # the viewers connect before the run starts
    session.start()
    time.sleep(seconds)
    session.stop()
    published = len(session.bus)
    reports = []
    if probe is not None:
        out, _ = probe.communicate(timeout=seconds + 60)
        reports = [json.loads(line) for line in out.splitlines() if line.strip()]
    server.stop()
    ms = [d.wall_s * 1000 for d in session.episode.trace.decisions]
    return {
        "ms": ms,
        "kinds": [d.kind.value for d in session.episode.trace.decisions],
        "viewers": viewers,
        "decisions": len(ms),
        "sim_s": round(session.world.now(), 1),
        "events_published": published,
        "decision_ms_mean": round(statistics.fmean(ms), 3) if ms else None,
        "decision_ms_median": round(statistics.median(ms), 3) if ms else None,
        "decision_ms_p95": round(statistics.quantiles(ms, n=20)[-1], 3) if len(ms) > 20 else None,
        "viewer_reports": len(reports),
        "events_lost": sum(r["lost"] for r in reports),
        "duplicates": sum(r["duplicates"] for r in reports),
        "viewer_errors": [r["error"] for r in reports if r["error"]],
        "min_events_seen": min((r["events"] for r in reports), default=None),
    }


def main() -> int:
    """Parse the options, run both, print the comparison."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--viewers", type=int, default=20)
    p.add_argument("--seconds", type=float, default=120.0)
    p.add_argument("--speed", type=float, default=10.0, help="simulated seconds per wall second")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--perception", choices=["simulated", "camera"], default="simulated")
    a = p.parse_args()
    with open("/proc/cpuinfo") as f:
        names = [line.split(":", 1)[1].strip() for line in f if line.startswith("model name")]
    cpu = names[0] if names else platform.processor()
    print(f"machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"run: {a.seconds:g} s wall at {a.speed:g}x, seed {a.seed}, perception {a.perception}")
    quiet = run(0, a.seconds, a.speed, a.seed, a.perception)
    loaded = run(a.viewers, a.seconds, a.speed, a.seed, a.perception)
    k = min(len(quiet["ms"]), len(loaded["ms"]))
    same = quiet["kinds"][:k] == loaded["kinds"][:k]
    paired = (statistics.fmean(quiet["ms"][:k]), statistics.fmean(loaded["ms"][:k]))
    for r in (quiet, loaded):
        print(json.dumps({key: v for key, v in r.items() if key not in ("ms", "kinds")}))
    print(
        f"paired over the first {k} decisions (same decisions in both runs: {same}): mean "
        f"{paired[0]:.3f} -> {paired[1]:.3f} ms ({(paired[1] / paired[0] - 1) * 100:+.1f} %)"
    )
    rise = (loaded["decision_ms_mean"] / quiet["decision_ms_mean"] - 1) * 100
    rise_med = (loaded["decision_ms_median"] / quiet["decision_ms_median"] - 1) * 100
    print(
        f"{a.viewers} viewers x {a.seconds:g} s: {loaded['events_lost']} events lost "
        f"({loaded['duplicates']} duplicates, {len(loaded['viewer_errors'])} viewer errors, "
        f"each viewer saw >= {loaded['min_events_seen']} of {loaded['events_published']}); "
        f"decision time mean {quiet['decision_ms_mean']} -> {loaded['decision_ms_mean']} ms "
        f"({rise:+.1f} %), median {quiet['decision_ms_median']} -> "
        f"{loaded['decision_ms_median']} ms ({rise_med:+.1f} %)"
    )
    return 0 if loaded["events_lost"] == 0 and not loaded["viewer_errors"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
