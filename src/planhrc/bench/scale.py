"""The built-in planner as the chain grows: time and memory against links, every option (log–log).

Each option is one combination of upstream rotations, goal frame, partial goal, anchoring and
joint limits (the rows of ``benchmarks/exact_options.py``). For each number of links a few random
tasks are planned; the time is the planner's (``plan_exact``) and the planner's plus the rendering
of every step as a ground action (what ``planhrc plan`` reports). An option whose median passes
the budget is not run at larger sizes (its later rows say so).
"""

from __future__ import annotations

import random
import statistics
import time
import tracemalloc
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.actions import render_plan
from planhrc.pddl.native import NativeVocabulary
from planhrc.planning.exact import plan_exact


@dataclass(frozen=True)
class Option:
    """One combination of the planner's options."""

    upstream: bool
    frame: Frame
    partial: bool
    anchored: bool
    bounded: bool

    @property
    def label(self) -> str:
        """``up abs partial anchored bounded`` (``-`` for the defaults)."""
        parts = [
            "up" if self.upstream else "",
            "abs" if self.frame is Frame.ABSOLUTE else "rel",
            "partial" if self.partial else "",
            "anchored" if self.anchored else "",
            "bounded" if self.bounded else "",
        ]
        return " ".join(p for p in parts if p)


OPTIONS = (
    Option(False, Frame.RELATIVE, False, False, False),
    Option(True, Frame.RELATIVE, False, False, False),
    Option(True, Frame.RELATIVE, True, False, False),
    Option(False, Frame.ABSOLUTE, False, False, False),
    Option(True, Frame.ABSOLUTE, False, False, False),
    Option(True, Frame.ABSOLUTE, True, False, False),
    Option(True, Frame.ABSOLUTE, True, True, True),
    Option(False, Frame.RELATIVE, True, True, True),
)


def random_task(rng: random.Random, links: int, orientations: int, opt: Option) -> PlanningTask:
    """A random task of an option: joint limits −90:90, partial goals fix every third link."""
    o = OrientationSet.uniform(orientations)
    limits = [None] + [JointLimits.parse("-90:90")] * (links - 1) if opt.bounded else None
    obj = ArticulatedObject.chain(links, o, anchored=opt.anchored, limits=limits)
    init = [rng.choice(r.positions) for r in obj.ranges]
    goal: list[int | None] = [rng.choice(r.positions) for r in obj.ranges]
    if not opt.upstream and not opt.anchored:
        goal[0] = init[0]
    c = Configuration(obj, Frame.RELATIVE, tuple(init))
    g = Goal(obj, Frame.RELATIVE, tuple(goal))
    if opt.frame is Frame.ABSOLUTE:
        c, g = c.to(Frame.ABSOLUTE), g.to(Frame.ABSOLUTE)
    if opt.partial:
        g = Goal(obj, g.frame, tuple(t if k % 3 == 0 else None for k, t in enumerate(g.targets)))
    f = Formulation.ABSOLUTE if opt.frame is Frame.ABSOLUTE else Formulation.RELATIVE
    return PlanningTask(obj, c, g, f, MotionModel.for_object(obj, upstream=opt.upstream))


@dataclass(frozen=True)
class ScaleRow:
    """One option at one size: medians over the tasks, plan length, peak memory of one run."""

    option: str
    links: int
    plan_ms: float
    total_ms: float
    steps: float
    peak_mb: float
    skipped: bool = False


def _one(task: PlanningTask) -> tuple[float, float, int]:
    t0 = time.perf_counter()
    out = plan_exact(task)
    t1 = time.perf_counter()
    actions = render_plan(NativeVocabulary(task), task.initial, out.plan or ())
    t2 = time.perf_counter()
    return (t1 - t0) * 1000, (t2 - t0) * 1000, len(actions)


def scale_series(
    links: Sequence[int],
    orientations: int,
    tasks: int = 5,
    seed: int = 0,
    budget_ms: float = 10_000.0,
    options: Sequence[Option] = OPTIONS,
    progress: Callable[[ScaleRow], None] | None = None,
) -> list[ScaleRow]:
    """Time (median of ``tasks`` random tasks) and peak memory per option and size."""
    rows: list[ScaleRow] = []
    for opt in options:
        over = False
        for n in links:
            if over:
                row = ScaleRow(opt.label, n, float("nan"), float("nan"), float("nan"), 0.0, True)
            else:
                rng = random.Random(seed * 1_000_003 + n)
                made = [random_task(rng, n, orientations, opt) for _ in range(tasks)]
                _one(made[0])  # warm: imports and caches are not the planner's cost
                runs = [_one(t) for t in made]
                tracemalloc.start()
                _one(made[0])
                peak = tracemalloc.get_traced_memory()[1] / 1e6
                tracemalloc.stop()
                row = ScaleRow(
                    opt.label,
                    n,
                    statistics.median(r[0] for r in runs),
                    statistics.median(r[1] for r in runs),
                    statistics.median(r[2] for r in runs),
                    peak,
                )
                over = row.total_ms > budget_ms
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


def scale_chart(rows: Sequence[ScaleRow], orientations: int, out: Path) -> Path:
    """Time against links, log–log, one line per option (with a linear-growth guide)."""
    from planhrc.bench.plots import _pyplot

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    for label in dict.fromkeys(r.option for r in rows):
        sel = [r for r in rows if r.option == label and not r.skipped]
        ax.plot([r.links for r in sel], [r.total_ms for r in sel], "o-", ms=3, label=label)
    done = [r for r in rows if not r.skipped and r.total_ms > 0]
    if done:
        lo, hi = min(r.links for r in done), max(r.links for r in done)
        ref = min(r.total_ms for r in done if r.links == lo)
        ax.plot([lo, hi], [ref, ref * hi / lo], "k:", lw=1, label="linear")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("links")
    ax.set_ylabel("ms (plan + ground actions)")
    ax.set_title(f"built-in exact planner, |O| = {orientations}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = out / "scale.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
