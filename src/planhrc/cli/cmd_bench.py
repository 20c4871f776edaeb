"""``planhrc bench`` and ``planhrc planners``: planners over the instance grid (docs/spec.md §7)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from planhrc.cli.parsing import csv_values, int_range
from planhrc.errors import InvalidValueError
from planhrc.model.task import Formulation
from planhrc.planners.registry import get_planner
from planhrc.planning.backend import PlannerBackend

if TYPE_CHECKING:
    from planhrc.bench.table import Row

DEFAULT_SCALE = (10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000)


def register(sub: Any) -> None:
    """Add the ``bench`` and ``planners`` subcommands."""
    p = sub.add_parser(
        "bench", help="time planners over the paper's instance grid (docs/spec.md §7)"
    )
    p.add_argument("--links", type=int_range, default=list(range(4, 21)), help="e.g. 4..20")
    p.add_argument("--orientations", type=int_range, default=list(range(3, 13)), help="e.g. 3..12")
    p.add_argument("--seed", type=int, default=0, help="seed of the random configurations")
    p.add_argument("--formulations", type=csv_values, default=["relative", "absolute"])
    p.add_argument(
        "--planners",
        type=csv_values,
        default=["builtin"],
        help="comma-separated names (see: planhrc planners); a portfolio as a+b",
    )
    p.add_argument("--runs", type=int, default=10, help="repetitions per instance (default 10)")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per run (default 300)")
    p.add_argument("--no-validate", action="store_true", help="skip VAL on the plans")
    p.add_argument(
        "--physical",
        action="store_true",
        help="instances drawn free of contacts and planned with the physical model "
        "(docs/spec.md §7, §8)",
    )
    p.add_argument(
        "--csv",
        type=Path,
        default=Path("planhrc-bench/bench.csv"),
        help="one row per run; finished runs already in it are skipped (resume)",
    )
    p.add_argument("--plots", type=Path, help="chart directory (default: next to the CSV)")
    p.add_argument("--no-plots", action="store_true", help="do not draw charts")
    p.add_argument("--markdown", type=Path, help="also write the summary as a Markdown table")
    p.add_argument(
        "--scale",
        nargs="?",
        type=int_range,
        const=list(DEFAULT_SCALE),
        metavar="LINKS",
        help="instead: the built-in planner's time against links, every option, log-log chart "
        "(default 10,20,50,...,10000)",
    )
    p.add_argument("--scale-orientations", type=int, default=72, help="|O| of --scale (72)")
    p.add_argument("--scale-tasks", type=int, default=5, help="random tasks per size (5)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="run on the Dask scheduler at ADDRESS (tcp://HOST:PORT; the cluster extra); "
        "workers need --resources core=N",
    )
    where.add_argument(
        "--workers",
        type=int,
        help="run on N worker processes started here (Dask, 127.0.0.1; one core each)",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=10.0,
        help="seconds to wait for the --cluster scheduler (10)",
    )
    p.set_defaults(run=cmd_bench)
    bsub = p.add_subparsers(dest="bench_command", required=False, parser_class=type(p))
    r = bsub.add_parser(
        "report", help="a Markdown report of a bench CSV with Figures 8-11 beside the paper's"
    )
    r.add_argument("table", type=Path, metavar="CSV", help="a planhrc bench CSV")
    r.add_argument("--out", type=Path, help="report directory (default: next to the CSV)")
    r.set_defaults(run=cmd_report)
    q = sub.add_parser("planners", help="list planner backends and whether they are available")
    q.set_defaults(run=cmd_planners)


def cmd_planners(args: argparse.Namespace, console: Console) -> int:
    """``planhrc planners``: every registered backend, available or with the reason it is not."""
    from planhrc.planners.registry import list_planners

    table = Table("planner", "available", "description")
    for a in list_planners():
        state = "[green]yes[/]" if a.available else f"[yellow]no[/]: {escape(a.reason or '')}"
        table.add_row(a.name, state, escape(a.description))
    console.print(table)
    console.print(
        "also: fast-downward:ALIAS|SEARCH, lapkt:PLANNER, command:'TEMPLATE {domain} {problem} "
        "{plan}', a,b (first valid), shortest:a,b"
    )
    return 0


def _backends(names: list[str], console: Console) -> dict[str, PlannerBackend]:
    from planhrc.planners.registry import ENTRIES, PRESETS, availability

    out: dict[str, PlannerBackend] = {}
    for name in names:
        spec = name.replace("+", ",")
        if spec in ENTRIES or spec in PRESETS:
            a = availability(spec)
            if not a.available:
                console.print(f"[yellow]skipping {name}[/]: {escape(a.reason or '')}")
                continue
        out[name] = get_planner(spec)
    if not out:
        raise InvalidValueError("none of the requested planners is available here")
    return out


def cmd_bench(args: argparse.Namespace, console: Console) -> int:
    """``planhrc bench``: run (or resume) the protocol, here or on a cluster, then summarise it."""
    if args.scale is not None:
        return _cmd_scale(args, console)
    from planhrc.bench.runner import BenchConfig, RunKey, job_key, key_of, pending
    from planhrc.bench.summary import markdown_table, summaries

    try:
        formulations = [Formulation(f) for f in args.formulations]
    except ValueError:
        raise InvalidValueError(
            f"--formulations {','.join(args.formulations)}: use relative and/or absolute"
        ) from None
    distributed = args.cluster is not None or args.workers is not None
    if distributed:
        _check_cluster_extra()
        names = [n.strip() for n in args.planners if n.strip()]
        for name in names:  # an unknown name is bad input here too (the workers have the programs)
            get_planner(name.replace("+", ","), check_program=False)
        backends: dict[str, PlannerBackend] = {}
    else:
        backends = _backends(args.planners, console)
        names = list(backends)
    config = BenchConfig(
        args.links,
        args.orientations,
        args.seed,
        formulations,
        names,
        args.runs,
        args.timeout,
        not args.no_validate,
        args.physical,
    )
    wanted = {job_key(j) for j in pending(config, set())}
    skipped = _run(args, config, backends, wanted, console)
    rows = _protocol_rows(args.csv, wanted)
    unique: dict[RunKey, Row] = {key_of(r): r for r in rows}
    rows = list(unique.values())
    ran = [n for n in names if n not in skipped]
    items = summaries(rows, [f.value for f in formulations], ran)
    _print_summary(items, console)
    console.print(f"rows: {args.csv}")
    if args.markdown is not None:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(markdown_table(items))
    if not args.no_plots:
        from planhrc.bench.plots import draw_all

        out = args.plots if args.plots is not None else args.csv.parent
        paths = draw_all(rows, items, out)
        console.print(f"charts: {out} ({len(paths)} PNG)")
    return 0


def _protocol_rows(path: Path, wanted: set[Any]) -> list[Row]:
    """This protocol's runs in the CSV, each once (it may hold other seeds, more runs)."""
    from planhrc.bench.runner import key_of, read_rows

    seen: dict[Any, Row] = {}
    for r in read_rows(path):
        if key_of(r) in wanted:
            seen.setdefault(key_of(r), r)
    return list(seen.values())


def _check_cluster_extra() -> None:
    import importlib.util

    if importlib.util.find_spec("distributed") is None:
        raise InvalidValueError(
            "--cluster and --workers need Dask distributed: pip install -e '.[cluster]'"
        )


def _run(
    args: argparse.Namespace,
    config: Any,
    backends: dict[str, PlannerBackend],
    wanted: set[Any],
    console: Console,
) -> list[str]:
    """Run the pending runs (here, or on the cluster) with a live progress line; the planners
    skipped because no worker can run them."""
    import time

    from planhrc.bench.progress import Tally

    tally = Tally(config.total, _protocol_rows(args.csv, wanted), time.monotonic())
    with _ProgressLine(console, tally) as line:
        if args.cluster is None and args.workers is None:
            from planhrc.bench.runner import run_bench

            run_bench(config, args.csv, backends, line.row)
            return []
        from planhrc.bench.cluster import connect, dashboard, dispatch
        from planhrc.bench.table import open_table

        # the table is locked first: a second writer is refused before any worker starts
        with (
            open_table(args.csv, config.seed) as table,
            connect(args.cluster, args.workers, args.connect_timeout) as client,
        ):
            link = dashboard(client)
            line.say(f"dashboard: {link}" if link else "dashboard: not served (no bokeh)")
            return dispatch(client, config, table, line.say, line.row)


class _ProgressLine:
    """The progress line: redrawn in place on a terminal, a plain line every PLAIN_EVERY_S
    seconds (and at the end) otherwise."""

    PLAIN_EVERY_S = 30.0

    def __init__(self, console: Console, tally: Any) -> None:
        from rich.live import Live
        from rich.text import Text

        self.console = console
        self.tally = tally
        self.terminal = console.is_terminal
        self._text = Text
        self.live = Live(console=console, transient=True, auto_refresh=False)
        self.last_plain = -math.inf

    def __enter__(self) -> _ProgressLine:
        if self.terminal:
            self.live.start()
            self._draw()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.terminal:
            self.live.stop()
        self._plain(force=True)

    def _now(self) -> float:
        import time

        return time.monotonic()

    def _draw(self) -> None:
        self.live.update(self._text(self.tally.line(self._now())), refresh=True)

    def _plain(self, force: bool = False) -> None:
        now = self._now()
        if force or now - self.last_plain >= self.PLAIN_EVERY_S:
            self.last_plain = now
            self.console.print(
                f"progress: {self.tally.line(now)}", markup=False, highlight=False, soft_wrap=True
            )

    def say(self, text: str) -> None:
        """One line above the progress line."""
        self.console.print(text, markup=False, highlight=False, soft_wrap=True)
        if self.terminal:
            self._draw()

    def row(self, job: Any, row: Row) -> None:
        """A finished run."""
        self.tally.add(row)
        if self.terminal:
            self._draw()
        else:
            self._plain()


def cmd_report(args: argparse.Namespace, console: Console) -> int:
    """``planhrc bench report CSV``: the Markdown report and its charts."""
    from planhrc.bench.report import write_report

    out = args.out if args.out is not None else args.table.parent
    path = write_report(args.table, out)
    console.print(f"report: {path}")
    return 0


def _cmd_scale(args: argparse.Namespace, console: Console) -> int:
    """``planhrc bench --scale``: time and memory of the built-in planner as links grow."""
    import csv
    import dataclasses
    import platform

    from planhrc.bench.scale import ScaleRow, scale_chart, scale_series

    if args.scale_orientations < 3 or args.scale_tasks < 1 or not args.scale:
        raise InvalidValueError(
            "--scale needs links, --scale-orientations >= 3, --scale-tasks >= 1"
        )
    table = Table("option", "links", "plan ms", "plan+actions ms", "steps", "peak MB")

    def show(r: ScaleRow) -> None:
        cells = ["skipped (over budget)"] if r.skipped else [
            f"{r.plan_ms:.2f}", f"{r.total_ms:.2f}", f"{r.steps:.0f}", f"{r.peak_mb:.1f}"
        ]  # fmt: skip
        console.print(f"{r.option:28} {r.links:6} " + "  ".join(cells))
        table.add_row(r.option, str(r.links), *cells)

    console.print(
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"|O| = {args.scale_orientations}, median of {args.scale_tasks} tasks"
    )
    rows = scale_series(args.scale, args.scale_orientations, args.scale_tasks, args.seed,
                        progress=show)  # fmt: skip
    out = args.plots if args.plots is not None else args.csv.parent
    out.mkdir(parents=True, exist_ok=True)
    with (out / "scale.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[f.name for f in dataclasses.fields(ScaleRow)])
        writer.writeheader()
        writer.writerows(dataclasses.asdict(r) for r in rows)
    console.print(f"rows: {out / 'scale.csv'}")
    if not args.no_plots:
        console.print(f"chart: {scale_chart(rows, args.scale_orientations, out)}")
    return 0


def _fmt(x: float, digits: int) -> str:
    return "–" if math.isnan(x) else f"{x:.{digits}f}"


def _print_summary(items: list[Any], console: Console) -> None:
    table = Table(
        "formulation",
        "planner",
        "solved",
        "mean s",
        "CPU s",
        "var s²",
        "< 1 s",
        "< 0.2 s",
        "len/opt",
        "runs/joint",
        "reversals",
        "feasible",
        "statuses",
        title="planhrc bench",
    )
    for s in items:
        table.add_row(
            s.formulation,
            s.planner,
            f"{s.solved}/{s.instances}",
            _fmt(s.mean_s, 3),
            _fmt(s.mean_cpu_s, 3),
            _fmt(s.variance_s2, 4),
            str(s.under_1s),
            str(s.under_02s),
            _fmt(s.length_ratio, 3),
            _fmt(s.runs_per_joint, 2),
            _fmt(s.reversals, 2),
            "–" if math.isnan(s.feasible_share) else f"{s.feasible_share:.0%}",
            ", ".join(f"{k} {v}" for k, v in sorted(s.statuses.items())),
        )
    wide = Console(file=console.file, width=max(console.width, 150), no_color=console.no_color)
    wide.print(table)
