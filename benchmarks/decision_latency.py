"""Per-decision time of the cooperation loop with the ontology knowledge base and camera perception.

Runs whole simulated episodes (``planhrc.sim.episode``) with the OWL knowledge base and the
camera perceiver (rendered images read by ArUco) and reports, per decision, the monitor's own
time minus the simulator's rendering of the camera images (the render time is measured around
every frame grab and subtracted through the monitor's injected timer). Prints one line per
workload and the machine; exits 1 when a target is missed.

    .venv/bin/python benchmarks/decision_latency.py [--episodes 3] [--median-ms 10 --p95-ms 50]
        [--clock wall|cpu] [--opencv-threads 1] [--breakdown [--val-ms 10]]

``--breakdown`` also prints, per kind of decision (plan, step, wait, goal), the mean time of each
part: the knowledge base's calls, the camera reading (the burst's first frame ``read``, the frames
followed after it ``follow``), the planner, VAL, the physical check and the trace.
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
    """A frame source whose grabs are timed by this benchmark's clock (wall or CPU), in total:
    the simulated camera's rendering, taken out of the monitor's clock."""

    def __init__(self, inner: FrameSource, clock: Callable[[], float] = time.perf_counter) -> None:
        self.inner = inner
        self.clock = clock
        self.render_s = 0.0

    def grab(self) -> Frame:
        """The inner source's frame, timed."""
        t0 = self.clock()
        try:
            return self.inner.grab()
        finally:
            self.render_s += self.clock() - t0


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

    def follow(self, images: Any, time_s: float, homographies: Any, near: Any) -> list[Reading]:
        """The inner reader's readings of a burst followed in one pass, timed."""
        t0 = self.clock()
        readings = self.inner.follow(images, time_s, homographies, near)
        self.read_s += self.clock() - t0
        return readings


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


class Spans:
    """Named time totals, snapshotted at each decision: where a decision's time went."""

    def __init__(self, clock: Callable[[], float]) -> None:
        self.clock = clock
        self.totals: dict[str, float] = {}
        self._last: dict[str, float] = {}
        self.rows: list[tuple[str, float, dict[str, float]]] = []  # kind, ms, span ms

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn``, with its time added to the span ``name``."""

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = self.clock()
            try:
                return fn(*args, **kwargs)
            finally:
                self.totals[name] = self.totals.get(name, 0.0) + self.clock() - t0

        return timed

    def decided(self, kind: str, ms: float) -> None:
        """Close a decision: the spans since the previous one are its."""
        spent = {k: (v - self._last.get(k, 0.0)) * 1000 for k, v in self.totals.items()}
        self._last = dict(self.totals)
        self.rows.append((kind, ms, {k: v for k, v in spent.items() if v > 0}))

    def report(self, val_ms: float = 10.0) -> list[str]:
        """Per decision group (plan, step, wait): count, median, p95 and mean ms of each span;
        then all decisions with VAL's time taken out, and with VAL counted as ``val_ms`` (what
        a VAL call costs once its process is started ahead: an estimate, not a measurement)."""
        groups = {
            "plan": ("plan", "replan", "restore"),
            "step": ("execute", "resume"),
            "wait": ("wait",),
            "goal": ("goal_reached", "monitor"),
        }
        nested = {"read", "follow"}  # inside ``perceive``
        lines = []
        for group in ("plan", "step", "wait", "goal"):
            kinds = groups[group]
            rows = [r for r in self.rows if r[0] in kinds]
            if not rows:
                continue
            total = [r[1] for r in rows]
            names = sorted({k for r in rows for k in r[2]})
            parts = [f"{k} {statistics.fmean([r[2].get(k, 0.0) for r in rows]):.2f}" for k in names]
            rest = statistics.fmean(
                [r[1] - sum(v for k, v in r[2].items() if k not in nested) for r in rows]
            )
            lines.append(
                f"  {group:5s} n={len(rows):3d} median {statistics.median(total):6.2f} "
                f"p95 {percentile(total, 95):6.2f} mean {statistics.fmean(total):6.2f} ms; "
                f"mean ms: {', '.join(parts)}, rest {rest:.2f}"
            )
        bare = [r[1] - r[2].get("val", 0.0) for r in self.rows]
        est = [b + (val_ms if "val" in r[2] else 0.0) for b, r in zip(bare, self.rows, strict=True)]
        lines.append(
            f"  without VAL: median {statistics.median(bare):.2f} p95 {percentile(bare, 95):.2f} ms"
            f"; VAL counted as {val_ms:g} ms (estimate): median {statistics.median(est):.2f} "
            f"p95 {percentile(est, 95):.2f} ms"
        )
        return lines


def _instrument(episode: Any, spans: Spans) -> None:
    """Time the knowledge base's calls, the planner, VAL, the physical check and the trace."""
    import planhrc.planning.service as service
    import planhrc.planning.val as val

    monitor = episode.monitor
    kb = monitor.kb.inner if isinstance(monitor.kb, TimedKnowledge) else monitor.kb
    for name in ("perceive", "encoding", "store_plan", "set_goal"):
        setattr(kb, name, spans.wrap(f"kb.{name}", getattr(kb, name)))
    if not hasattr(val.validate_plan, "__wrapped_span__"):
        inner_val, inner_judge = val.validate_plan, service.judge_physically
        val.validate_plan = spans.wrap("val", inner_val)
        service.judge_physically = spans.wrap("physical", inner_judge)
        val.validate_plan.__wrapped_span__ = inner_val  # type: ignore[attr-defined]
        service.judge_physically.__wrapped_span__ = inner_judge  # type: ignore[attr-defined]
    planner = monitor.settings.planner
    object.__setattr__(planner, "solve", spans.wrap("planner", planner.solve))
    perceiver = monitor.perceiver
    perceiver.reader.read = spans.wrap("read", perceiver.reader.read)
    perceiver.reader.follow = spans.wrap("follow", perceiver.reader.follow)
    perceiver.perceive = spans.wrap("perceive", perceiver.perceive)
    observer = monitor.observer
    perception = spans.wrap("trace", observer.on_perception)

    class Observing:
        def on_perception(self, p: Any) -> None:
            perception(p)

        def on_decision(self, d: Any) -> None:
            spans.decided(d.kind.value, d.wall_s * 1000)
            observer.on_decision(d)

        def on_motion(self, o: Any) -> None:
            observer.on_motion(o)

    monitor.observer = Observing()


def _uninstrument() -> None:
    import planhrc.planning.service as service
    import planhrc.planning.val as val

    for module, name in ((val, "validate_plan"), (service, "judge_physically")):
        inner = getattr(getattr(module, name), "__wrapped_span__", None)
        if inner is not None:
            setattr(module, name, inner)


def measure(
    scenario: Scenario, episodes: int, clock: str = "wall", spans: Spans | None = None
) -> Latency:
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
        if spans is not None:
            spans.clock = episode.monitor.timer
            _instrument(episode, spans)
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
    ap.add_argument(
        "--breakdown",
        action="store_true",
        help="also print where the time of plan, step and wait decisions goes",
    )
    ap.add_argument(
        "--val-ms",
        type=float,
        default=10.0,
        help="with --breakdown: what a VAL call is counted as in the estimate (default 10)",
    )
    args = ap.parse_args(argv)
    if args.opencv_threads is not None:
        import cv2

        cv2.setNumThreads(args.opencv_threads)
    print(f"machine: {_machine()}; load average {os.getloadavg()[0]:.2f} at the start")
    ok = True
    for scenario in (load_scenario("demo"), parse_scenario(LONG, "long-20x12")):
        spans = Spans(CLOCKS[args.clock]) if args.breakdown else None
        lat = measure(scenario, args.episodes, args.clock, spans)
        met = lat.median_ms <= args.median_ms and lat.p95_ms <= args.p95_ms
        ok &= met
        print(lat.describe() + ("" if met else "  <- target missed"))
        if spans is not None:
            print("\n".join(spans.report(args.val_ms)))
            _uninstrument()
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
