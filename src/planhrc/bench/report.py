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
#: The paper's protocol (docs/spec.md §7), for the estimate: 10 runs of each, capped at 300 s, on the
#: instances x−y, x links 4..20 × y orientations 3..12.
FULL_RUNS, FULL_CAP_S = 10, 300.0
PAPER_LINKS, PAPER_ORIENTATIONS = range(4, 21), range(3, 13)
ESTIMATE_WORKERS = (1, 8, 64)
#: A gap between two finished runs longer than this many caps is a pause (the run stopped and
#: resumed): one core is never busy longer than a cap and the checks after it.
PAUSE_CAPS, PAUSE_MIN_S = 2.0, 60.0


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


def pause_s(rows: Sequence[Row]) -> float:
    """The shortest gap between two finished runs that is a pause: PAUSE_CAPS × the longest cap,
    at least PAUSE_MIN_S."""
    cap = max((float(r["timeout_s"]) for r in rows if r.get("timeout_s")), default=FULL_CAP_S)
    return max(PAUSE_MIN_S, PAUSE_CAPS * cap)


def busy_wall_s(rows: Sequence[Row]) -> float:
    """Wall time from the first finished run to the last, without pauses (gaps > pause_s)."""
    times = sorted(t for r in rows if (t := _when(r)) is not None)
    pause = pause_s(rows)
    return sum(b - a for a, b in itertools.pairwise(times) if b - a <= pause)


def busy_core_s(rows: Sequence[Row]) -> float:
    """The cores' busy time: for each worker (one core), the time from each of its finished runs
    to its next, without pauses. A resumed run or a restarted worker has new worker addresses, so
    the workers are not counted once over the whole run but followed one by one."""
    by_worker: dict[str, list[float]] = defaultdict(list)
    for r in rows:
        if (t := _when(r)) is not None:
            by_worker[r.get("worker", "")].append(t)
    pause = pause_s(rows)
    return sum(
        b - a
        for times in by_worker.values()
        for a, b in itertools.pairwise(sorted(times))
        if b - a <= pause
    )


def overhead_factor(rows: Sequence[Row]) -> float:
    """The cores' busy time (:func:`busy_core_s`) over the planners' time, at least 1: what a run
    costs beside its planner (VAL, the contact check, dispatch)."""
    planner_s = sum(float(r["time_s"]) for r in rows)
    busy = busy_core_s(rows)
    return max(1.0, busy / planner_s) if planner_s > 0 and busy > 0 else 1.0


def missing(rows: Sequence[Row]) -> tuple[int, dict[str, int]]:
    """The runs of the paper's grid (PAPER_LINKS × PAPER_ORIENTATIONS) × the formulations,
    planners and runs these rows have, and the instances with fewer runs than that: instance →
    runs it lacks."""
    combos = {(r["formulation"], r["planner"], r["run"]) for r in rows}
    have: dict[str, set[tuple[str, str, str]]] = defaultdict(set)
    for r in rows:
        have[r["instance"]].add((r["formulation"], r["planner"], r["run"]))
    lacking = {
        name: len(combos - have[name])
        for links in PAPER_LINKS
        for orientations in PAPER_ORIENTATIONS
        if len(combos - have[name := f"{links}-{orientations}"])
    }
    return len(PAPER_LINKS) * len(PAPER_ORIENTATIONS) * len(combos), lacking


def filled(rows: Sequence[Row]) -> list[Row]:
    """The rows, and for each run of the paper's grid they lack, a copy of the same formulation,
    planner and run on the instance with the same orientations and the most links below it (a
    low guess: times grow with the links); none where there is no such instance."""
    by_key = {
        (r["links"], r["orientations"], r["formulation"], r["planner"], r["run"]): r for r in rows
    }
    combos = sorted({(r["formulation"], r["planner"], r["run"]) for r in rows})
    out = list(rows)
    for links in PAPER_LINKS:
        for orientations in PAPER_ORIENTATIONS:
            for f, p, run in combos:
                o = str(orientations)
                if (str(links), o, f, p, run) in by_key:
                    continue
                below = [k for k in range(links - 1, PAPER_LINKS[0] - 1, -1)
                         if (str(k), o, f, p, run) in by_key]  # fmt: skip
                if below:
                    source = by_key[(str(below[0]), o, f, p, run)]
                    out.append(source | {"instance": f"{links}-{o}", "links": str(links),
                                         "finished_at": ""})  # fmt: skip
    return out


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


def estimate(rows: Sequence[Row], factor: float | None = None) -> list[Estimate]:
    """The paper's whole protocol (these instances, formulations and planners, 10 runs of each,
    300 s cap) on 1, 8 and 64 workers, from the mean time of each instance × formulation × planner
    here. A run that hit this run's cap counts as that cap (low) or the full cap (high). The time
    beside the planner's (VAL, the physical check, dispatch, a loaded machine) is carried over as
    as :func:`overhead_factor` of these rows, or ``factor``."""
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
    factor = overhead_factor(rows) if factor is None else factor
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
        pause = pause_s(rows)
        pauses = sum(1 for a, b in itertools.pairwise(times) if b - a > pause)
        lines.append(
            f"- runs finished {start} – {end} UTC; busy wall time {_hours(busy_wall_s(rows))} "
            f"(without {pauses} pause{'' if pauses == 1 else 's'}: gaps over {pause:.0f} s between two finished runs, "
            "where the run was stopped and resumed)"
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
    out = [
        "# The paper's evaluation (Section 5.2, Figures 8–11), reproduced\n",
        f"{len(rows)} runs: {instances} instances × {len(formulations)} formulations × "
        f"{len(planners)} planners ({', '.join(planners)}) × up to {runs} runs, capped at "
        f"{', '.join(caps)} s. Every plan checked by VAL and replayed through the contact tests "
        "(docs/spec.md §8, the default 15.5 × 3 cm links).\n",
        _coverage(rows),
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
    out += ["", "## The full protocol's wall time, estimated\n", _estimates(rows)]
    return "\n".join(out) + "\n"


def _ranges(values: Sequence[int]) -> str:
    """``3, 4, 5, 7`` → ``3–5, 7``."""
    parts: list[list[int]] = []
    for v in sorted(values):
        if parts and v == parts[-1][-1] + 1:
            parts[-1].append(v)
        else:
            parts.append([v])
    return ", ".join(f"{p[0]}–{p[-1]}" if len(p) > 1 else f"{p[0]}" for p in parts)


def _coverage(rows: Sequence[Row]) -> str:
    """Whether the rows hold the paper's whole grid, and which instances they lack."""
    total, lacking = missing(rows)
    if not lacking:
        return f"**Complete**: all {total} runs of the paper's 170 instances.\n"
    combos = total // (len(PAPER_LINKS) * len(PAPER_ORIENTATIONS))
    absent = defaultdict(list)
    partly = []
    for name, n in lacking.items():
        links, orientations = (int(x) for x in name.split("-"))
        if n == combos:
            absent[links].append(orientations)
        else:
            partly.append(f"{name} ({n} of {combos})")
    text = (
        f"**Incomplete**: {total - sum(lacking.values())} of the {total} runs of the paper's 170 "
        f"instances × these formulations, planners and runs; {sum(lacking.values())} not run"
    )
    if absent:
        text += "; instances with no run: " + "; ".join(
            f"{links} links × {_ranges(o)} orientations" for links, o in sorted(absent.items())
        )
    if partly:
        text += "; instances with some runs missing: " + ", ".join(partly)
    return text + ". Running the same `planhrc bench` command again runs only the rest.\n"


def _figure_files() -> set[str]:
    return {f"time-{f}-{p}.png" for f, p in FIGURES.values()}


def _estimates(rows: Sequence[Row]) -> str:
    factor = overhead_factor(rows)
    cpu = sum(float(r["cpu_s"]) for r in rows if r.get("cpu_s"))
    wall = sum(float(r["time_s"]) for r in rows)
    groups = len({(r["instance"], r["formulation"], r["planner"]) for r in rows})
    text = (
        "The paper's protocol with these formulations and planners: 10 runs each, 300 s cap. From "
        "the mean time of each instance × formulation × planner here; a run stopped at this run's "
        "cap takes between that cap (low) and 300 s (high); the time beside the planners' here "
        f"(VAL, the contact check, dispatch: the cores' busy time is {factor:.2f}× the planners' "
        "time) is carried over. A core's speed is this machine's, loaded as above"
        + (f" (the planners' wall time here is {wall / cpu:.2f}× their CPU time)" if cpu else "")
        + ".\n\n"
    )
    table = [
        f"| workers (one core each) | {groups} instance × formulation × planner measured, "
        f"{groups * FULL_RUNS} runs: low | high |"
    ]
    est = [estimate(rows, factor)]
    _, lacking = missing(rows)
    all_rows = filled(rows) if lacking else []
    all_groups = len({(r["instance"], r["formulation"], r["planner"]) for r in all_rows})
    if lacking and all_groups > groups:
        table[0] = (
            f"| workers (one core each) | measured ({groups * FULL_RUNS} runs): low | high "
            f"| all 170 instances, the rest guessed ({all_groups * FULL_RUNS} runs): low | high |"
        )
        est.append(estimate(all_rows, factor))
        text += (
            "The runs these rows lack are guessed from the instance with the same orientations "
            "and the most links measured below it (times grow with the links, so the guess is "
            "low).\n\n"
        )
    table.append("|---" * (1 + 2 * len(est)) + "|")
    for i, w in enumerate(ESTIMATE_WORKERS):
        table.append(
            f"| {w} | "
            + " | ".join(f"{_hours(e[i].low_s)} | {_hours(e[i].high_s)}" for e in est)
            + " |"
        )
    return text + "\n".join(table)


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
