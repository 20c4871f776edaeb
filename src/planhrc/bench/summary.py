"""Benchmark summaries per formulation × planner: solved counts, times, length over the optimum."""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from planhrc.bench.runner import Row

SOLVED = ("solved", "solved_optimally")


def is_solved(row: Row) -> bool:
    """A run that returned a plan VAL did not reject."""
    return row["status"] in SOLVED and row["valid"] != "false"


@dataclass(frozen=True)
class InstanceTimes:
    """Solved-run times of one instance for one formulation × planner."""

    instance: str
    links: int
    orientations: int
    times: tuple[float, ...]
    attempts: int

    @property
    def solved(self) -> bool:
        """Solved in at least one repetition (the paper's figures count these)."""
        return bool(self.times)

    @property
    def mean(self) -> float:
        """Mean solution time in seconds."""
        return statistics.fmean(self.times) if self.times else float("nan")

    @property
    def variance(self) -> float:
        """Population variance of the solution times (s²)."""
        return statistics.pvariance(self.times) if len(self.times) > 1 else 0.0


@dataclass(frozen=True)
class Summary:
    """One formulation × planner over the grid."""

    formulation: str
    planner: str
    instances: int
    solved: int
    runs: int
    solved_runs: int
    invalid_runs: int
    mean_s: float
    mean_cpu_s: float
    variance_s2: float
    max_s: float
    under_1s: int
    under_02s: int
    length_ratio: float
    optimal_share: float
    runs_per_joint: float
    reversals: float
    statuses: dict[str, int]
    feasible_share: float = float("nan")


def per_instance(rows: Iterable[Row]) -> list[InstanceTimes]:
    """Rows of one formulation × planner grouped by instance, in grid order."""
    groups: dict[str, list[Row]] = defaultdict(list)
    for r in rows:
        groups[r["instance"]].append(r)
    out = []
    for label, rs in groups.items():
        times = tuple(float(r["time_s"]) for r in rs if is_solved(r))
        out.append(
            InstanceTimes(label, int(rs[0]["links"]), int(rs[0]["orientations"]), times, len(rs))
        )
    return sorted(out, key=lambda t: (t.links, t.orientations))


def _mean(values: Sequence[float]) -> float:
    return statistics.fmean(values) if values else float("nan")


def summarise(rows: Sequence[Row], formulation: str, planner: str) -> Summary:
    """The summary of one formulation × planner (rows of other pairs are ignored)."""
    sel = [r for r in rows if r["formulation"] == formulation and r["planner"] == planner]
    inst = per_instance(sel)
    good = [r for r in sel if is_solved(r)]
    times = [float(r["time_s"]) for r in good]
    ratios = [
        int(r["length"]) / int(r["optimal_length"])
        for r in good
        if r["optimal_length"] not in ("", "0")
    ]
    optimal = [r for r in good if r["optimal_length"] and r["length"] == r["optimal_length"]]
    statuses: dict[str, int] = defaultdict(int)
    for r in sel:
        statuses[r["status"]] += 1
    return Summary(
        formulation,
        planner,
        len(inst),
        sum(1 for t in inst if t.solved),
        len(sel),
        len(good),
        sum(1 for r in sel if r["valid"] == "false"),
        _mean(times),
        _mean([float(r["cpu_s"]) for r in good if r.get("cpu_s")]),
        statistics.pvariance(times) if len(times) > 1 else 0.0,
        max(times, default=float("nan")),
        sum(1 for t in inst if t.solved and t.mean < 1.0),
        sum(1 for t in inst if t.solved and t.mean < 0.2),
        _mean(ratios),
        len(optimal) / len(good) if good else float("nan"),
        _mean([float(r["runs_per_joint"]) for r in good if r["runs_per_joint"]]),
        _mean([float(r["reversals"]) for r in good if r["reversals"]]),
        dict(statuses),
        _share([r.get("feasible", "") for r in good]),
    )


def _share(flags: Sequence[str | None]) -> float:
    """The share of ``true`` among the runs judged (nan when none was)."""
    judged = [f for f in flags if f in ("true", "false")]
    return sum(1 for f in judged if f == "true") / len(judged) if judged else float("nan")


def summaries(
    rows: Sequence[Row], formulations: Sequence[str], planners: Sequence[str]
) -> list[Summary]:
    """One summary per formulation × planner, in the order given."""
    return [summarise(rows, f, p) for f in formulations for p in planners]


def markdown_table(items: Sequence[Summary]) -> str:
    """The summaries as a Markdown table (for docs/benchmarks.md)."""
    head = (
        "| formulation | planner | solved | runs solved | mean s | CPU s | var s² | max s "
        "| < 1 s | < 0.2 s | length / optimum | optimal | runs/joint | reversals "
        "| physically feasible |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {s.formulation} | {s.planner} | {s.solved}/{s.instances} | {s.solved_runs}/{s.runs} "
        f"| {s.mean_s:.3f} | {s.mean_cpu_s:.3f} | {s.variance_s2:.4f} | {s.max_s:.2f} | {s.under_1s} | {s.under_02s} "
        f"| {s.length_ratio:.3f} | {s.optimal_share:.0%} | {s.runs_per_joint:.2f} "
        f"| {s.reversals:.2f} | {s.feasible_share:.0%} |"
        for s in items
    ]
    return head + "\n".join(lines) + "\n"
