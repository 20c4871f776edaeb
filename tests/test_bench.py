"""``planhrc bench``: the protocol, the resumable CSV, the summary, the charts and the CLI."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from planhrc.bench.plots import draw_all
from planhrc.bench.runner import COLUMNS, BenchConfig, read_rows, run_bench
from planhrc.bench.summary import markdown_table, summaries, summarise
from planhrc.cli.main import main
from planhrc.errors import InvalidValueError
from planhrc.locks import StoreBusyError
from planhrc.model.task import Formulation
from planhrc.planners.fast_downward import fast_downward_missing
from planhrc.planning.backend import BuiltinPlanner

SMALL = BenchConfig(links=(4, 5), orientations=(3, 4), runs=2, timeout_s=10)


def test_config_rejects_bad_values() -> None:
    with pytest.raises(InvalidValueError, match="--runs 0"):
        BenchConfig(runs=0)
    with pytest.raises(InvalidValueError, match="--timeout"):
        BenchConfig(timeout_s=0)
    assert len(BenchConfig().instances) == 170
    assert BenchConfig().total == 170 * 2 * 1 * 10


def test_rows_have_the_paper_columns_and_resume(tmp_path: Path) -> None:
    path = tmp_path / "b.csv"
    backends = {"builtin": BuiltinPlanner()}
    rows = run_bench(SMALL, path, backends)
    assert len(rows) == SMALL.total == 4 * 2 * 2
    with path.open() as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == COLUMNS
    assert header[:11] == [
        "instance", "links", "orientations", "formulation", "planner", "run",
        "status", "time_s", "length", "optimal_length", "valid",
    ]  # fmt: skip
    assert all(r["valid"] == "true" and r["length"] == r["optimal_length"] for r in rows)
    seen: list[str] = []
    assert len(run_bench(SMALL, path, backends, lambda job, row: seen.append(job.planner))) == 16
    assert seen == []  # everything was done already
    kept = [r for r in read_rows(path) if not (r["instance"] == "5-4" and r["run"] == "1")]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS))
        w.writeheader()
        w.writerows(kept)
    run_bench(SMALL, path, backends, lambda job, row: seen.append(job.instance.label))
    assert seen == ["5-4", "5-4"]  # one run per formulation redone
    assert len(read_rows(path)) == 16


def test_resume_tells_seeds_apart_and_survives_a_cut_row(tmp_path: Path) -> None:
    path = tmp_path / "b.csv"
    backends = {"builtin": BuiltinPlanner()}
    one = BenchConfig(links=(4,), orientations=(3,), runs=1, timeout_s=10)
    assert len(run_bench(one, path, backends)) == 2
    other = BenchConfig(links=(4,), orientations=(3,), seed=7, runs=1, timeout_s=10)
    seen: list[str] = []
    run_bench(other, path, backends, lambda job, row: seen.append(job.formulation.value))
    assert sorted(seen) == ["absolute", "relative"]  # another seed is another instance
    rows = read_rows(path)
    assert sorted(r["seed"] for r in rows) == ["0", "0", "7", "7"]
    data = path.read_bytes()
    path.write_bytes(data[: data.rindex(b"\r\n4-3,") + 12])  # the last row cut mid-write
    seen.clear()
    run_bench(other, path, backends, lambda job, row: seen.append(job.formulation.value))
    assert len(seen) == 1  # only the cut run is redone
    assert len(read_rows(path)) == 4


def test_cli_bench_summarises_only_the_requested_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    csv_path = tmp_path / "b.csv"
    argv = ["bench", "--links", "4", "--orientations", "3", "--formulations", "relative"]
    argv += ["--no-plots", "--csv", str(csv_path), "--markdown", str(tmp_path / "s.md")]
    assert main([*argv, "--runs", "3"]) == 0
    assert "| 3/3 |" in (tmp_path / "s.md").read_text()
    assert main([*argv, "--runs", "1"]) == 0
    assert "| relative | builtin | 1/1 | 1/1 |" in (tmp_path / "s.md").read_text()
    capsys.readouterr()


def test_a_second_writer_of_the_same_table_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """One writer per CSV: while another process holds the table, ``bench`` refuses with one
    line and exit 2 (as every refused input), and the rows already there are untouched."""
    import subprocess
    import sys

    path = tmp_path / "b.csv"
    run_bench(SMALL, path, {"builtin": BuiltinPlanner()})
    before = path.read_bytes()
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(StoreBusyError, match="benchmark table"):
            run_bench(SMALL, path, {"builtin": BuiltinPlanner()})
        argv = ["bench", "--links", "4", "--orientations", "3", "--no-plots", "--csv", str(path)]
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "being written by another planhrc process" in err[0]
    finally:
        holder.kill()
        holder.wait()
    assert path.read_bytes() == before


HOLD = """
import sys, time
from pathlib import Path
from planhrc.locks import exclusive
with exclusive(Path(sys.argv[1]), "the benchmark table"):
    print("held", flush=True)
    time.sleep(60)
"""


def test_foreign_csv_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "other.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(InvalidValueError, match="not a planhrc bench CSV"):
        read_rows(path)


def test_summary_and_charts(tmp_path: Path) -> None:
    rows = run_bench(SMALL, tmp_path / "b.csv", {"builtin": BuiltinPlanner()})
    s = summarise(rows, "absolute", "builtin")
    assert (s.solved, s.instances, s.solved_runs, s.runs) == (4, 4, 8, 8)
    assert s.under_02s == 4 and s.length_ratio == 1.0 and s.optimal_share == 1.0
    assert s.statuses == {"solved_optimally": 8}
    assert math.isnan(summarise(rows, "absolute", "nobody").mean_s)
    items = summaries(rows, [f.value for f in Formulation], ["builtin"])
    assert "| relative | builtin | 4/4 | 8/8 |" in markdown_table(items)
    paths = draw_all(rows, items, tmp_path / "img")
    assert {p.name for p in paths} == {
        "time-relative-builtin.png",
        "time-absolute-builtin.png",
        "solved.png",
        "quality.png",
        "feasible.png",
    }
    assert all(p.stat().st_size > 1000 for p in paths)


def test_cli_bench_runs_summarises_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "bench"
    argv = ["bench", "--links", "4", "--orientations", "3..4", "--runs", "1"]
    argv += ["--csv", str(out / "b.csv"), "--markdown", str(out / "s.md")]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "relative" in text and "2/2" in text
    assert (out / "time-relative-builtin.png").exists()
    assert "| absolute | builtin | 2/2 |" in (out / "s.md").read_text()


def test_cli_bench_skips_absent_planners(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("PLANHRC_PROBE", raising=False)
    argv = ["bench", "--links", "4", "--orientations", "3", "--runs", "1", "--no-plots"]
    argv += ["--csv", str(tmp_path / "b.csv")]
    assert main([*argv, "--planners", "builtin,probe"]) == 0
    assert "skipping probe: not installed" in capsys.readouterr().out
    assert main([*argv, "--planners", "probe"]) == 2
    assert "none of the requested planners" in capsys.readouterr().err


def test_cli_planners_lists_reasons(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["planners"]) == 0
    text = capsys.readouterr().out
    assert "fast-downward" in text and "madagascar" in text


def test_cli_plan_with_unknown_or_absent_planner(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    argv = ["plan", "--links", "3", "--orientations", "4"]
    argv += ["--init", "0,270,0", "--goal", "0,0,90"]
    assert main([*argv, "--planner", "nope"]) == 2
    assert "unknown planner 'nope'" in capsys.readouterr().err
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("PLANHRC_MADAGASCAR", raising=False)
    assert main([*argv, "--planner", "madagascar"]) == 1
    assert "not installed" in capsys.readouterr().out


@pytest.mark.integration
@pytest.mark.skipif(fast_downward_missing() is not None, reason="Fast Downward is not installed")
def test_cli_bench_with_fast_downward(tmp_path: Path) -> None:
    argv = ["bench", "--links", "4", "--orientations", "4", "--runs", "1", "--no-plots"]
    argv += ["--planners", "builtin,fast-downward", "--timeout", "30"]
    assert main([*argv, "--csv", str(tmp_path / "b.csv")]) == 0
    rows = read_rows(tmp_path / "b.csv")
    assert {(r["planner"], r["valid"]) for r in rows} == {
        ("builtin", "true"),
        ("fast-downward", "true"),
    }


def test_physical_bench_judges_every_plan(tmp_path: Path) -> None:
    config = BenchConfig([4, 5], [4, 8], runs=1, timeout_s=10, physical=True, validate=False)
    assert all(i.label.endswith("f") for i in config.instances)
    rows = run_bench(config, tmp_path / "p.csv", {"builtin": BuiltinPlanner()})
    assert {r["feasible"] for r in rows} == {"true"}
    assert summarise(rows, "relative", "builtin").feasible_share == 1.0
    abstract = run_bench(
        BenchConfig([5], [8], runs=1, validate=False),
        tmp_path / "a.csv",
        {"builtin": BuiltinPlanner()},
    )
    # The paper's abstract instances are judged too (with the default 15.5 x 3 cm links).
    assert all(r["feasible"] in ("true", "false") for r in abstract)
