"""``planhrc bench report``: a benchmark CSV as a Markdown report beside the paper's Section 5.2.

The report has the machine (CPU models, workers, load while it ran), each formulation × planner's
solved count beside the paper's (absolute: Probe 125/170, Madagascar 91/170 within 300 s;
relative: both 170/170, each under 0.2 s), the columns the paper has not (the share of plans a real
object can follow, docs/spec.md §8, and their length over the feasible optimum), Figures 8–11 redrawn from
the rows, and the full protocol's wall time estimated from the measured runs.
"""

from __future__ import annotations

import itertools
import math
import statistics
from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from planhrc.bench.plots import draw_all, paper_chart
from planhrc.bench.summary import Summary, is_solved, summaries
from planhrc.bench.table import Row, read_rows
from planhrc.errors import InvalidValueError

#: The paper's Figures 8–11: (formulation, planner) → instances solved of 170 within 300 s.
PAPER_SOLVED = {
    ("absolute", "probe"): 125,
    ("absolute", "madagascar"): 91,
    ("relative", "probe"): 170,
    ("relative", "madagascar"): 170,
}
#: The paper's relative formulation: every instance under 0.2 s, for both planners.
PAPER_UNDER_02S = {("relative", "probe"): 170, ("relative", "madagascar"): 170}
FIGURES = {
    8: ("absolute", "probe"),
    9: ("absolute", "madagascar"),
    10: ("relative", "probe"),
    11: ("relative", "madagascar"),
}
#: The paper's protocol (docs/spec.md §7), for the estimate: 10 runs of each, capped at 300 s.
FULL_RUNS, FULL_CAP_S = 10, 300.0
ESTIMATE_WORKERS = (1, 8, 64)
PAUSE_S = 600.0  # a gap between two finished runs longer than this is a pause (a resumed run)


@dataclass(frozen=True)
class Estimate:
    """The full protocol's wall time on some workers: bounds, since a run stopped at the reduced
    cap would have taken between that cap and the full one."""

    workers: int
    low_s: float
    high_s: float


def _order(values: Sequence[str], first: Sequence[str]) -> list[str]:
    seen = list(dict.fromkeys(values))
    return [v for v in first if v in seen] + [v for v in seen if v not in first]


def _when(row: Row) -> float | None:
    text = row.get("finished_at", "")
    try:
        return datetime.strptime(text, "%Y-%m-%dT%H:%M:%SZ").timestamp()
    except ValueError:
        return None


def busy_wall_s(rows: Sequence[Row]) -> float:
    """Wall time from the first finished run to the last, without pauses (gaps > PAUSE_S)."""
    times = sorted(t for r in rows if (t := _when(r)) is not None)
    return sum(b - a for a, b in itertools.pairwise(times) if b - a <= PAUSE_S)


def feasible_ratio(rows: Sequence[Row], formulation: str, planner: str) -> tuple[float, int]:
    """Mean length / feasible optimum over the solved runs a real object can follow, and their
    number (nan, 0 when none has a proven feasible optimum to compare with)."""
    ratios = [
        int(r["length"]) / int(r["feasible_optimal_length"])
        for r in rows
        if r["formulation"] == formulation
        and r["planner"] == planner
        and is_solved(r)
        and r.get("feasible") == "true"
        and r.get("feasible_optimal_length", "") not in ("", "0")
    ]
    return (statistics.fmean(ratios) if ratios else float("nan")), len(ratios)


def estimate(rows: Sequence[Row], workers_used: int) -> list[Estimate]:
    """The paper's whole protocol (these instances, formulations and planners, 10 runs of each,
    300 s cap) on 1, 8 and 64 workers, from the mean time of each instance × formulation × planner
    here. A run that hit this run's cap counts as that cap (low) or the full cap (high). The time
    beside the planner's (VAL, the physical check, dispatch, a loaded machine) is carried over as
    the ratio of the cores' busy time here to the planners' time."""
    groups: dict[tuple[str, str, str], list[Row]] = defaultdict(list)
    for r in rows:
        groups[(r["instance"], r["formulation"], r["planner"])].append(r)
    low = high = longest_low = longest_high = 0.0
    for rs in groups.values():
        lo = statistics.fmean(float(r["time_s"]) for r in rs)
        capped = [r for r in rs if r["status"] == "timeout"]
        hi = lo + (FULL_CAP_S - float(rs[0]["timeout_s"] or FULL_CAP_S)) * len(capped) / len(rs)
        low, high = low + FULL_RUNS * lo, high + FULL_RUNS * hi
        slowest = max(float(r["time_s"]) for r in rs)
        longest_low = max(longest_low, slowest)  # no run is shorter than the longest one here
        longest_high = max(longest_high, FULL_CAP_S if capped else slowest)
    planner_s = sum(float(r["time_s"]) for r in rows)
    wall = busy_wall_s(rows)
    factor = max(1.0, wall * workers_used / planner_s) if planner_s > 0 and wall > 0 else 1.0
    return [
        Estimate(w, max(factor * low / w, longest_low), max(factor * high / w, longest_high))
        for w in ESTIMATE_WORKERS
    ]


def _hours(seconds: float) -> str:
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


def _num(x: float, digits: int) -> str:
    return "–" if math.isnan(x) else f"{x:.{digits}f}"


def machine_lines(rows: Sequence[Row]) -> list[str]:
    """The report's header: CPU models, workers, load and the period of the run."""
    models = Counter(r.get("cpu_model") or "unknown" for r in rows)
    hosts = {r["host"]: r.get("host_cpus", "") for r in rows if r.get("host")}
    workers = {r.get("worker", "") for r in rows if r.get("worker")}
    loads = [float(x) for r in rows if (x := r.get("load", "")) and x != "nan"]
    times = sorted(t for r in rows if (t := _when(r)) is not None)
    lines = ["- CPU: " + "; ".join(f'"{m}" ({n} runs)' for m, n in models.most_common())]
    if hosts:
        lines.append(
            f"- hosts: {len(hosts)} ("
            + ", ".join(f"{h}: {c or '?'} logical CPUs" for h, c in sorted(hosts.items()))
            + ")"
        )
    lines.append(
        f"- workers: {len(workers)} addresses over the run (one core each, the `core` resource; "
        "a restarted worker or a resumed run has new ones)"
    )
    if loads:
        lines.append(
            f"- load average (1 min, on the worker's host as each run ended; it counts this "
            f"run's own workers): min {min(loads):.2f}, median {statistics.median(loads):.2f}, "
            f"max {max(loads):.2f}"
        )
    if times:
        start = datetime.utcfromtimestamp(times[0]).strftime("%Y-%m-%d %H:%M")
        end = datetime.utcfromtimestamp(times[-1]).strftime("%Y-%m-%d %H:%M")
        lines.append(
            f"- runs finished {start} – {end} UTC; busy wall time {_hours(busy_wall_s(rows))}"
        )
    return lines


def _table(items: Sequence[Summary], rows: Sequence[Row], cap: str) -> str:
    head = (
        f"| formulation | planner | solved (≤ {cap} s) | paper (≤ 300 s) | < 0.2 s | paper < 0.2 s "
        "| mean s | var s² | length / optimum | physically feasible | length / feasible optimum "
        "| statuses |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for s in items:
        key = (s.formulation, s.planner)
        paper = PAPER_SOLVED.get(key)
        paper02 = PAPER_UNDER_02S.get(key)
        ratio, n = feasible_ratio(rows, s.formulation, s.planner)
        feasible = "–" if math.isnan(s.feasible_share) else f"{s.feasible_share:.0%}"
        statuses = ", ".join(f"{k} {v}" for k, v in sorted(s.statuses.items()))
        lines.append(
            f"| {s.formulation} | {s.planner} | {s.solved}/{s.instances} "
            f"| {'–' if paper is None else f'{paper}/170'} | {s.under_02s} "
            f"| {'–' if paper02 is None else f'{paper02}/170'} | {_num(s.mean_s, 3)} "
            f"| {_num(s.variance_s2, 3)} | {_num(s.length_ratio, 3)} | {feasible} "
            f"| {_num(ratio, 3)} ({n} runs) | {statuses} |"
        )
    return head + "\n".join(lines) + "\n"


def render(rows: Sequence[Row], charts: Sequence[str]) -> str:
    """The report's Markdown (``charts``: the chart files, relative to the report)."""
    formulations = _order([r["formulation"] for r in rows], ["relative", "absolute"])
    planners = _order([r["planner"] for r in rows], ["probe", "madagascar"])
    items = summaries(rows, formulations, planners)
    caps = sorted({r["timeout_s"] for r in rows}, key=float)
    runs = max((int(r["run"]) + 1 for r in rows), default=0)
    instances = len({r["instance"] for r in rows})
    workers = len({r.get("worker") for r in rows if r.get("worker")}) or 1
    out = [
        "# The paper's evaluation (Section 5.2, Figures 8–11), reproduced\n",
        f"{len(rows)} runs: {instances} instances × {len(formulations)} formulations × "
        f"{len(planners)} planners ({', '.join(planners)}) × up to {runs} runs, capped at "
        f"{', '.join(caps)} s. Every plan checked by VAL and replayed through the contact tests "
        "(docs/spec.md §8, the default 15.5 × 3 cm links).\n",
        "## Machine\n",
        *machine_lines(rows),
        "",
        "## Solved instances, beside the paper's\n",
        "The paper's counts are within 300 s on a 2.5 GHz Core 2 Quad; ours within the cap above. "
        "An instance counts as solved when one of its runs returned a plan VAL accepted. "
        '"physically feasible": the share of solved runs whose every state and motion is free of '
        'contacts; "length / feasible optimum": over those runs, against the shortest plan a real '
        "object can follow, where the built-in search proved one (most of the paper's random "
        "starts and goals are themselves in contact, and then no plan is feasible).\n",
        _table(items, rows, "/".join(caps)),
        "## Figures 8–11\n",
        "Means (bars) and variances (points) of solution time per instance x−y, as the paper "
        "draws them; a red × is an instance not solved within the cap.\n",
    ]
    for number, (f, p) in FIGURES.items():
        name = f"time-{f}-{p}.png"
        if name in charts:
            out.append(f"Figure {number} ({f}, {p}):\n\n![Figure {number}]({name})\n")
    others = [c for c in charts if c.startswith("time-") and c not in _figure_files()]
    if others:
        out.append("The other planners, drawn the same way:\n")
        out += [f"![{c}]({c})" for c in others]
        out.append("")
    out += [f"![{c}]({c})" for c in charts if not c.startswith("time-")]
    out += ["", "## The full protocol's wall time, estimated\n", _estimates(rows, workers)]
    return "\n".join(out) + "\n"


def _figure_files() -> set[str]:
    return {f"time-{f}-{p}.png" for f, p in FIGURES.values()}


def _estimates(rows: Sequence[Row], workers: int) -> str:
    est = estimate(rows, workers)
    text = (
        f"The paper's protocol on these instances, formulations and planners: 10 runs each, "
        f"300 s cap ({len({(r['instance'], r['formulation'], r['planner']) for r in rows}) * 10} "
        "runs). From the mean time of each instance × formulation × planner here; a run stopped "
        "at this run's cap takes between that cap (low) and 300 s (high); the time beside the "
        "planners' here (VAL, the contact check, dispatch, the shared machine) is carried over. "
        "A core's speed is this machine's.\n\n| workers (one core each) | low | high |\n|---|---|---|\n"
    )
    return text + "\n".join(
        f"| {e.workers} | {_hours(e.low_s)} | {_hours(e.high_s)} |" for e in est
    )


def write_report(csv_path: Path, out: Path) -> Path:
    """Write ``report.md`` and its charts into ``out``; the report's path."""
    rows = read_rows(csv_path)
    if not rows:
        raise InvalidValueError(f"{csv_path}: no benchmark rows to report")
    out.mkdir(parents=True, exist_ok=True)
    formulations = _order([r["formulation"] for r in rows], ["relative", "absolute"])
    planners = _order([r["planner"] for r in rows], ["probe", "madagascar"])
    items = summaries(rows, formulations, planners)
    paths = [*draw_all(rows, items, out), paper_chart(items, PAPER_SOLVED, out)]
    path = out / "report.md"
    path.write_text(render(rows, [p.name for p in paths]))
    return path
