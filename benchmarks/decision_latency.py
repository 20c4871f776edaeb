"""Per-decision time of the cooperation loop with the ontology knowledge base and camera perception.

Runs whole simulated episodes (``planhrc.sim.episode``) with the OWL knowledge base and the
camera perceiver (rendered images read by ArUco) and reports, per decision, the monitor's own
time minus the simulator's rendering of the camera images (the render time is measured around
every frame grab and subtracted through the monitor's injected timer). Prints one line per
workload and the machine; exits 1 when a target is missed.

    .venv/bin/python benchmarks/decision_latency.py [--episodes 3] [--median-ms 10 --p95-ms 50]
        [--clock wall|cpu] [--opencv-threads 1]
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from planhrc.app.episode import build_episode
from planhrc.ontology.kb import OntologyKnowledgeBase
from planhrc.perception.analysis import SceneReader
from planhrc.perception.camera import CameraPerceiver
from planhrc.perception.detect import Reading
from planhrc.perception.sources import Frame, FrameSource
from planhrc.sim.episode import percentile
from planhrc.sim.scenario import Scenario, load_scenario, parse_scenario

#: The 20-link, 12-orientation workload: a long chain with a human who changes it mid-plan.
LONG = """
name: long-20x12
seed: 12
object: {links: 20, orientations: 12, length: 0.05, width: 0.03}
frame: relative
initial: [0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0, 330]
goal: [0, 0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0]
planner: builtin
perception: {mode: camera, sigma_deg: 0.5}
human:
  script:
    - {during_step: 2, fraction: 0.5, rotate: {joint: 18, degrees: 30}}
    - {after_goal: 3.0, rotate: {joint: 19, degrees: -30}}
"""


#: The clocks a decision can be timed with: wall time, or this process's CPU time (all its
#: threads), which another job on a shared machine does not inflate as much.
def _cpu_time() -> float:
    """This process's CPU time and that of the children it waited for (VAL, the planners)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


CLOCKS: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": _cpu_time}


class TimedFrames:
    """A frame source that adds the time spent rendering each frame to a running total."""

    def __init__(self, inner: FrameSource, clock: Callable[[], float] = time.perf_counter) -> None:
        self.inner = inner
        self.clock = clock
        self.render_s = 0.0

    def grab(self) -> Frame:
        """The inner source's frame, timed."""
        t0 = self.clock()
        frame = self.inner.grab()
        self.render_s += self.clock() - t0
        return frame


class TimedReader:
    """A scene reader that adds the time spent reading each frame (ArUco and after) to a total."""

    def __init__(self, inner: SceneReader, clock: Callable[[], float] = time.perf_counter) -> None:
        self.inner = inner
        self.clock = clock
        self.read_s = 0.0

    def read(
        self, image: Any, time_s: float = 0.0, homography: Any = None, near: Any = None
    ) -> Reading:
        """The inner reader's reading, timed."""
        t0 = self.clock()
        reading = self.inner.read(image, time_s, homography, near)
        self.read_s += self.clock() - t0
        return reading


class TimedKnowledge:
    """The ontology knowledge base, with the time spent in each of its calls added to a total."""

    def __init__(
        self, inner: OntologyKnowledgeBase, clock: Callable[[], float] = time.perf_counter
    ) -> None:
        self.inner = inner
        self.clock = clock
        self.spent_s = 0.0

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self.inner, name)
        if not callable(attr):
            return attr

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = self.clock()
            try:
                return attr(*args, **kwargs)
            finally:
                self.spent_s += self.clock() - t0

        return timed


@dataclass(frozen=True)
class Latency:
    """Milliseconds per decision, rendering excluded, over some episodes of one scenario."""

    name: str
    decisions: int
    median_ms: float
    p95_ms: float
    max_ms: float
    mean_ms: float
    render_ms_per_decision: float
    read_ms_per_decision: float
    knowledge_ms_per_decision: float
    reached: int
    episodes: int

    def describe(self) -> str:
        """One line."""
        return (
            f"{self.name}: {self.decisions} decisions in {self.episodes} episodes "
            f"({self.reached} reached the goal): median {self.median_ms:.2f} ms, "
            f"p95 {self.p95_ms:.2f} ms, max {self.max_ms:.2f} ms, mean {self.mean_ms:.2f} ms"
            f"; per decision: camera reading {self.read_ms_per_decision:.2f} ms, ontology "
            f"{self.knowledge_ms_per_decision:.2f} ms (rendering, excluded: "
            f"{self.render_ms_per_decision:.1f} ms)"
        )


def _timer(frames: TimedFrames) -> Callable[[], float]:
    """The monitor's clock with the rendering time taken out."""
    return lambda: frames.clock() - frames.render_s


def measure(scenario: Scenario, episodes: int, clock: str = "wall") -> Latency:
    """Run the episodes with the ontology and the camera; decision times without rendering."""
    ms: list[float] = []
    render = read = knowledge = 0.0
    reached = 0
    for _ in range(episodes):
        task = scenario.task
        kb = OntologyKnowledgeBase(
            task.object,
            formulation=task.formulation,
            motion=task.moves,
            ignore_collisions=task.geometry is None,
        )
        timed_kb = TimedKnowledge(kb, CLOCKS[clock])
        episode = build_episode(
            scenario,
            knowledge=timed_kb,
            knowledge_label="ontology",
        )
        perceiver = episode.monitor.perceiver
        if not isinstance(perceiver, CameraPerceiver):
            raise SystemExit(
                f"{scenario.name}: camera perception is unavailable ({episode.perceiver_label})"
            )
        frames = TimedFrames(perceiver.frames, CLOCKS[clock])
        perceiver.frames = frames
        reader = TimedReader(perceiver.reader, CLOCKS[clock])
        perceiver.reader = reader
        episode.monitor.timer = _timer(frames)
        summary = episode.run()
        reached += summary.reached
        ms += [d.wall_s * 1000 for d in episode.trace.decisions]
        render += frames.render_s
        read += reader.read_s
        knowledge += timed_kb.spent_s
        kb.close()
    return Latency(
        f"{scenario.name} ({clock})",
        len(ms),
        statistics.median(ms),
        percentile(ms, 95),
        max(ms),
        statistics.fmean(ms),
        render * 1000 / len(ms),
        read * 1000 / len(ms),
        knowledge * 1000 / len(ms),
        reached,
        episodes,
    )


def _machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            names = [line.split(":", 1)[1].strip() for line in f if line.startswith("model name")]
        model = names[0] if names else model
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}"


def main(argv: list[str] | None = None) -> int:
    """Measure both workloads and compare them with the targets."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--median-ms", type=float, default=10.0)
    ap.add_argument("--p95-ms", type=float, default=50.0)
    ap.add_argument("--clock", choices=sorted(CLOCKS), default="wall", help="what a decision costs")
    ap.add_argument(
        "--opencv-threads",
        type=int,
        default=None,
        help="cv2.setNumThreads for the run (default: OpenCV's own choice)",
    )
    args = ap.parse_args(argv)
    if args.opencv_threads is not None:
        import cv2

        cv2.setNumThreads(args.opencv_threads)
    print(f"machine: {_machine()}; load average {os.getloadavg()[0]:.2f} at the start")
    ok = True
    for scenario in (load_scenario("demo"), parse_scenario(LONG, "long-20x12")):
        lat = measure(scenario, args.episodes, args.clock)
        met = lat.median_ms <= args.median_ms and lat.p95_ms <= args.p95_ms
        ok &= met
        print(lat.describe() + ("" if met else "  <- target missed"))
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
