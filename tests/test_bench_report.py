"""``planhrc bench report``, the progress line and the table's one-row-per-key rule."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from planhrc.bench.progress import Tally
from planhrc.bench.report import (
    FULL_CAP_S,
    FULL_RUNS,
    busy_wall_s,
    estimate,
    filled,
    machine_lines,
    missing,
    overhead_factor,
    render,
    write_report,
)
from planhrc.bench.runner import BenchConfig, run_bench
from planhrc.bench.table import COLUMNS, Row, open_table, read_rows
from planhrc.cli.main import main
from planhrc.planning.backend import BuiltinPlanner


def row(instance: str, planner: str, run: int, status: str, time_s: float, **extra: str) -> Row:
    links, orientations = instance.split("-")
    base = dict.fromkeys(COLUMNS, "")
    return base | {
        "instance": instance, "links": links, "orientations": orientations,
        "formulation": "absolute", "planner": planner, "run": str(run), "status": status,
        "time_s": f"{time_s}", "valid": "true" if status == "solved" else "",
        "length": "6" if status == "solved" else "", "optimal_length": "4", "timeout_s": "30",
        "seed": "0", "worker": "tcp://127.0.0.1:1", "cpu_model": "AMD EPYC", "load": "1.50",
        "tries": "1",
    } | extra  # fmt: skip


def test_the_estimate_bounds_runs_stopped_at_the_reduced_cap() -> None:
    rows = [
        row("4-3", "probe", 0, "solved", 1.0, finished_at="2026-01-01T00:00:00Z"),
        row("4-3", "probe", 1, "solved", 3.0, finished_at="2026-01-01T00:00:02Z"),
        row("4-3", "probe", 2, "timeout", 30.0, finished_at="2026-01-01T00:00:34Z"),
    ]
    assert busy_wall_s(rows) == 34
    one, eight, _ = estimate(rows)
    mean = (1 + 3 + 30) / 3
    assert one.low_s == pytest.approx(FULL_RUNS * mean)
    assert one.high_s == pytest.approx(FULL_RUNS * (mean + (FULL_CAP_S - 30) / 3))
    assert eight.low_s == 30.0 and eight.high_s == FULL_CAP_S  # never less than the longest run


def test_a_report_beside_the_paper(tmp_path: Path) -> None:
    csv = tmp_path / "b.csv"
    with open_table(csv) as table:
        for run in range(3):
            table.write(row("4-3", "probe", run, "solved", 0.5, feasible="true",
                            feasible_optimal_length="5", finished_at="2026-01-01T00:00:0{run}Z"))  # fmt: skip
            table.write(row("4-3", "madagascar", run, "memout", 2.0,
                            reason="ran out of memory: signal 6 (SIGABRT)"))  # fmt: skip
    path = write_report(csv, tmp_path / "out")
    text = path.read_text()
    assert "| absolute | probe | 1/1 | 125/170 |" in text
    assert "| absolute | madagascar | 0/1 | 91/170 |" in text and "memout 3" in text
    assert "1.200 (3 runs)" in text  # length 6 over the feasible optimum 5
    assert '"AMD EPYC" (6 runs)' in text and "median 1.50" in text
    assert "![Figure 8](time-absolute-probe.png)" in text
    assert "| 64 |" in text
    for name in ("time-absolute-probe.png", "paper.png", "feasible.png"):
        assert (tmp_path / "out" / name).stat().st_size > 1000


def test_cli_report_and_its_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    csv = tmp_path / "b.csv"
    run_bench(BenchConfig([4], [3], runs=1, timeout_s=10), csv, {"builtin": BuiltinPlanner()})
    assert main(["bench", "report", str(csv)]) == 0
    assert (tmp_path / "report.md").exists() and "report:" in capsys.readouterr().out
    assert main(["bench", "report", str(tmp_path / "none.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no benchmark rows" in err[0]


def test_the_table_writes_a_key_once(tmp_path: Path) -> None:
    csv = tmp_path / "b.csv"
    with open_table(csv) as table:
        assert table.write(row("4-3", "probe", 0, "solved", 0.5))
        assert not table.write(row("4-3", "probe", 0, "timeout", 30.0))
    assert [r["status"] for r in read_rows(csv)] == ["solved"]


def test_the_progress_line() -> None:
    tally = Tally(10, [row("4-3", "probe", 0, "solved", 0.5)], now=100.0)
    assert math.isinf(tally.eta_s(100.0))
    tally.add(row("4-3", "probe", 1, "timeout", 30.0))
    tally.add(row("4-3", "probe", 2, "solved", 0.5))
    line = tally.line(now=110.0)
    assert line.startswith("3/10 (30%), 0m10s, ETA 0m35s")
    assert line.endswith("solved absolute probe 2/3")


def test_a_stopped_and_resumed_run_is_not_busy_time() -> None:
    at = ["00:00:00", "00:00:20", "00:00:50", "00:06:00", "00:06:30"]  # stopped 00:00:50-00:06:00
    rows = [
        row("4-3", "probe", n, "solved", 1.0, finished_at=f"2026-01-01T{t}Z")
        for n, t in enumerate(at)
    ]
    assert busy_wall_s(rows) == 20 + 30 + 30
    header = "\n".join(machine_lines(rows))
    assert "busy wall time 1 min (without 1 pause: gaps over 60 s" in header


def test_the_estimate_counts_each_worker_core_not_its_addresses() -> None:
    # two workers at once, then a resumed run on two new ones: four addresses, two cores at a time
    rows = [
        row("4-3", "probe", 0, "solved", 5.0, worker=w, finished_at=f"2026-01-01T00:{m}:{t}Z")
        for m, pair in (("00", "ab"), ("30", "cd"))
        for w in pair
        for t in ("10", "20", "30")
    ]
    # each core is busy 10 s from one of its runs to the next: 4 × 20 s, beside 12 × 5 s planning
    assert overhead_factor(rows) == pytest.approx(80 / 60)
    one, _, _ = estimate(rows)
    assert one.low_s == pytest.approx(FULL_RUNS * 5.0 * 80 / 60)


def test_a_partial_run_says_what_it_lacks_and_guesses_it() -> None:
    rows = [
        row(f"{links}-{o}", "probe", run, "solved", float(links), finished_at="")
        for links in range(4, 20)
        for o in range(3, 13)
        for run in range(2)
        if (links, o) != (19, 12) and (links, o, run) != (19, 11, 1)
    ]
    total, lacking = missing(rows)
    assert total == 340 and lacking == {"19-11": 1, "19-12": 2} | {
        f"20-{o}": 2 for o in range(3, 13)
    }
    guessed = filled(rows)
    assert len(guessed) == 340
    assert {r["time_s"] for r in guessed if r["instance"] == "20-7"} == {"19.0"}
    assert {r["time_s"] for r in guessed if r["instance"] == "19-12"} == {"18.0"}
    text = render(rows, [])
    assert "**Incomplete**: 317 of the 340 runs" in text
    assert "instances with no run: 19 links × 12 orientations; 20 links × 3–12 orientations" in text
    assert "instances with some runs missing: 19-11 (1 of 2)" in text
    assert "all 170 instances, the rest guessed (1700 runs)" in text
    complete = filled(rows)
    assert "**Complete**: all 340 runs" in render(complete, [])
