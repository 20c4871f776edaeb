"""``planhrc bench --scale``: the series runs every option, writes its rows and its chart."""

from __future__ import annotations

import csv
from pathlib import Path

from planhrc.bench.scale import OPTIONS, scale_series
from planhrc.cli.main import main


def test_scale_series_rows_and_chart(tmp_path: Path) -> None:
    argv = ["bench", "--scale", "5,12", "--scale-orientations", "8", "--scale-tasks", "1"]
    assert main([*argv, "--plots", str(tmp_path)]) == 0
    rows = list(csv.DictReader((tmp_path / "scale.csv").open()))
    assert len(rows) == 2 * len(OPTIONS)
    assert {r["links"] for r in rows} == {"5", "12"}
    assert all(float(r["steps"]) >= 0 and r["skipped"] == "False" for r in rows)
    assert (tmp_path / "scale.png").stat().st_size > 10_000


def test_an_option_over_budget_stops_growing() -> None:
    rows = scale_series([4, 8], 6, tasks=1, budget_ms=-1.0, options=OPTIONS[:1])
    assert [r.skipped for r in rows] == [False, True]
