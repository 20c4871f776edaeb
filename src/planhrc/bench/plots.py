"""Charts of a benchmark: Figures 8–11 style time charts, solved counts and plan quality (PNG)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from planhrc.bench.runner import Row
from planhrc.bench.summary import Summary, is_solved, per_instance


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in text)


def time_chart(rows: Sequence[Row], formulation: str, planner: str, out: Path) -> Path:
    """Means and variances of solution times per instance x−y (as in the paper's Figures 8–11)."""
    plt = _pyplot()
    sel = [r for r in rows if r["formulation"] == formulation and r["planner"] == planner]
    inst = per_instance(sel)
    labels = [t.instance for t in inst]
    means = [t.mean if t.solved else 0.0 for t in inst]
    variances = [t.variance for t in inst]
    fig, ax = plt.subplots(figsize=(max(8.0, len(labels) * 0.09), 3.6))
    xs = range(len(labels))
    ax.bar(xs, means, width=0.8, color="#4C72B0", label="mean (s)")
    ax.plot(xs, variances, "o", markersize=2.5, color="#DD8452", label="variance (s²)")
    unsolved = [i for i, t in enumerate(inst) if not t.solved]
    if unsolved:
        ax.plot(unsolved, [0.0] * len(unsolved), "x", color="#C44E52", label="not solved")
    step = max(1, math.ceil(len(labels) / 60))
    ax.set_xticks(list(xs)[::step], labels[::step], rotation=90, fontsize=6)
    ax.set_xlabel("instance (links − orientations)")
    ax.set_ylabel("seconds")
    solved = sum(1 for t in inst if t.solved)
    ax.set_title(f"{formulation} formulation, {planner}: {solved}/{len(inst)} solved")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    path = out / f"time-{_slug(formulation)}-{_slug(planner)}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _grouped_bars(
    items: Sequence[Summary],
    value: Callable[[Summary], float],
    path: Path,
    ylabel: str,
    title: str,
    fmt: str = "%g",
    ylim: float | None = None,
) -> Path:
    """One bar per planner in a group per formulation, labelled with its value."""
    plt = _pyplot()
    formulations = list(dict.fromkeys(s.formulation for s in items))
    planners = list(dict.fromkeys(s.planner for s in items))
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    width = 0.8 / max(1, len(planners))
    for j, p in enumerate(planners):
        heights = [
            next((value(s) for s in items if s.formulation == f and s.planner == p), 0.0)
            for f in formulations
        ]
        xs = [i + j * width for i in range(len(formulations))]
        bars = ax.bar(xs, heights, width=width, label=p)
        ax.bar_label(bars, fmt=fmt, fontsize=7)
    ax.set_xticks([i + width * (len(planners) - 1) / 2 for i in range(len(formulations))])
    ax.set_xticklabels(formulations)
    if ylim is not None:
        ax.set_ylim(0, ylim)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def solved_chart(items: Sequence[Summary], out: Path) -> Path:
    """Solved instances per planner, one group of bars per formulation."""
    total = max((s.instances for s in items), default=0)
    return _grouped_bars(
        items,
        lambda s: s.solved,
        out / "solved.png",
        f"instances solved (of {total})",
        "Solved instances",
    )


def feasible_chart(items: Sequence[Summary], out: Path) -> Path:
    """The share of solved runs whose plan is physically feasible, per planner and formulation."""
    return _grouped_bars(
        items,
        lambda s: 0.0 if math.isnan(s.feasible_share) else 100 * s.feasible_share,
        out / "feasible.png",
        "solved runs physically feasible (%)",
        "Plans a real object can follow (no link through another)",
        fmt="%.0f%%",
        ylim=110,
    )


def quality_chart(rows: Sequence[Row], items: Sequence[Summary], out: Path) -> Path:
    """Plan length over the optimum and runs per joint, per formulation × planner (H2, H4)."""
    plt = _pyplot()
    pairs = [(s.formulation, s.planner) for s in items]
    ratios, rpj = [], []
    for f, p in pairs:
        good = [r for r in rows if r["formulation"] == f and r["planner"] == p and is_solved(r)]
        ratios.append(
            [int(r["length"]) / int(r["optimal_length"]) for r in good if r["optimal_length"] not in ("", "0")]
            or [float("nan")]
        )  # fmt: skip
        rpj.append([float(r["runs_per_joint"]) for r in good if r["runs_per_joint"]] or [0.0])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    labels = [f"{f}\n{p}" for f, p in pairs]
    axes[0].boxplot(ratios, showfliers=True)
    axes[0].set_title("plan length / optimum (H2)")
    axes[1].boxplot(rpj, showfliers=True)
    axes[1].set_title("runs per joint touched (H4: 1 = link by link)")
    for ax in axes:
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
        ax.axhline(1.0, color="grey", linewidth=0.8, linestyle="--")
    fig.tight_layout()
    path = out / "quality.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_all(rows: Sequence[Row], items: Sequence[Summary], out: Path) -> list[Path]:
    """Every chart of a benchmark into a directory."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [time_chart(rows, s.formulation, s.planner, out) for s in items]
    return [
        *paths,
        solved_chart(items, out),
        quality_chart(rows, items, out),
        feasible_chart(items, out),
    ]


def paper_chart(items: Sequence[Summary], paper: dict[tuple[str, str], int], out: Path) -> Path:
    """Solved instances beside the paper's, for the formulation × planner pairs it reports."""
    plt = _pyplot()
    pairs = [k for k in paper if any((s.formulation, s.planner) == k for s in items)]
    mine = [next(s for s in items if (s.formulation, s.planner) == k) for k in pairs]
    ours = [s.solved for s in mine]
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    xs = range(len(pairs))
    a = ax.bar([x - 0.2 for x in xs], [paper[k] for k in pairs], 0.4, label="paper (300 s)")
    b = ax.bar([x + 0.2 for x in xs], ours, 0.4, label="this run")
    ax.bar_label(a, [f"{paper[k]}/170" for k in pairs], fontsize=7)  # of the paper's 170
    ax.bar_label(b, [f"{s.solved}/{s.instances}" for s in mine], fontsize=7)
    ax.set_xticks(list(xs), [f"{f}\n{p}" for f, p in pairs], fontsize=8)
    ax.set_ylabel("instances solved")
    ax.set_title("Solved instances: the paper's Figures 8–11 and this run")
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    path = out / "paper.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
