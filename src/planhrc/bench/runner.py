"""The benchmark protocol (docs/spec.md §7): grid × formulations × planners × runs, a CSV row each.

The CSV is the state: a run whose key (instance, seed, formulation, planner, run) is already in it
is skipped, so an interrupted benchmark resumes where it stopped. (A CSV without a ``seed`` column
holds seed 0, the default.)
"""

from __future__ import annotations

import csv
import dataclasses
import io
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from planhrc.bench.grid import Instance, grid
from planhrc.errors import InvalidValueError
from planhrc.files import read_input_text
from planhrc.locks import exclusive
from planhrc.model.geometry import Geometry
from planhrc.model.task import Formulation
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import PlannerBackend
from planhrc.planning.exact import plan_exact
from planhrc.planning.quality import plan_quality
from planhrc.planning.result import Physical, PlanResult
from planhrc.planning.service import judge_physically, plan_and_validate

COLUMNS = (
    "instance",
    "links",
    "orientations",
    "formulation",
    "planner",
    "run",
    "status",
    "time_s",
    "length",
    "optimal_length",
    "valid",
    "cpu_s",
    "runs",
    "reversals",
    "runs_per_joint",
    "timeout_s",
    "reason",
    "seed",
    "feasible",
)
KEY_COLUMNS = ("instance", "formulation", "planner", "run")

Row = dict[str, str]
RunKey = tuple[str, str, str, str, int]


@dataclass(frozen=True)
class BenchConfig:
    """What to run: the grid, formulations, planner names, repetitions and time cap."""

    links: Sequence[int] = tuple(range(4, 21))
    orientations: Sequence[int] = tuple(range(3, 13))
    seed: int = 0
    formulations: Sequence[Formulation] = tuple(Formulation)
    planners: Sequence[str] = ("builtin",)
    runs: int = 10
    timeout_s: float = 300.0
    validate: bool = True
    physical: bool = False
    instances: tuple[Instance, ...] = field(init=False)

    def __post_init__(self) -> None:
        if self.runs < 1:
            raise InvalidValueError(f"--runs {self.runs}: need at least one repetition")
        if self.timeout_s <= 0:
            raise InvalidValueError(f"--timeout {self.timeout_s}: must be positive")
        if not self.planners:
            raise InvalidValueError("no planners to benchmark")
        bad = [x for x in self.links if x < 2] + [y for y in self.orientations if y < 2]
        if bad:
            raise InvalidValueError(f"grid values {bad} too small: links and orientations ≥ 2")
        instances = grid(self.links, self.orientations, self.seed, self.physical)
        object.__setattr__(self, "instances", tuple(instances))

    @property
    def total(self) -> int:
        """Number of runs in the whole protocol."""
        return len(self.instances) * len(self.formulations) * len(self.planners) * self.runs


def key_of(row: Row) -> RunKey:
    """The identity of one run in the CSV: instance, seed, formulation, planner, run."""
    seed = row.get("seed") or "0"
    return (row["instance"], seed, row["formulation"], row["planner"], int(row["run"]))


def job_key(job: Job) -> RunKey:
    """The identity of one run of the protocol, as :func:`key_of` reads it from the CSV."""
    inst = job.instance
    return (inst.label, str(inst.seed), job.formulation.value, job.planner, job.run)


def _complete(row: Row) -> bool:
    """False for a row cut short (an interrupted write): missing key fields or a bad run index."""
    if None in row or any(v is None for v in row.values()):
        return False  # too many fields, or too few
    if any(not row[c] for c in KEY_COLUMNS):
        return False
    return row["run"].isdigit()


def read_rows(path: Path) -> list[Row]:
    """The rows of a benchmark CSV (none when it does not exist yet or is empty)."""
    if not path.exists() or path.stat().st_size == 0:
        return []
    text = read_input_text(path, "benchmark CSV", limit=256 * 1024 * 1024)
    with io.StringIO(text, newline="") as fh:
        reader = csv.DictReader(fh)
        missing = set(COLUMNS[:11]) - set(reader.fieldnames or ())
        if missing:
            raise InvalidValueError(
                f"{path} is not a planhrc bench CSV (missing {', '.join(sorted(missing))}); "
                "choose another --csv"
            )
        return [r for r in reader if _complete(r)]


def result_row(
    inst: Instance, formulation: Formulation, planner: str, run: int, res: PlanResult,
    optimal_length: int | None, timeout_s: float,
) -> Row:  # fmt: skip
    """One CSV row for one run."""
    q = plan_quality(res.plan) if res.has_plan else None
    return {
        "instance": inst.label,
        "links": str(inst.links),
        "orientations": str(inst.orientations),
        "formulation": formulation.value,
        "planner": planner,
        "run": str(run),
        "status": res.status.value,
        "time_s": f"{res.time_s:.6f}",
        "length": "" if res.length is None else str(res.length),
        "optimal_length": "" if optimal_length is None else str(optimal_length),
        "valid": "" if res.valid is None else str(res.valid).lower(),
        "cpu_s": f"{res.cpu_s:.6f}",
        "runs": "" if q is None else str(q.runs),
        "reversals": "" if q is None else str(q.reversals),
        "runs_per_joint": "" if q is None else f"{q.runs_per_joint:.3f}",
        "timeout_s": f"{timeout_s:g}",
        "reason": res.reason.replace("\n", " ")[:300],
        "seed": str(inst.seed),
        "feasible": "" if res.feasible is None else str(res.feasible).lower(),
    }


def physical_verdict(encoding: Encoding, res: PlanResult) -> PlanResult:
    """Every plan judged physically (docs/spec.md §8.6): an abstract instance is judged with the
    default object, so the share of the paper's plans a real object could follow is measured too."""
    if not res.has_plan or res.physical is not None:
        return res
    task = encoding.task
    if task is None:
        return res
    if task.geometry is None:
        if task.object.anchored and task.moves.has_upstream:
            return dataclasses.replace(res, physical=Physical(False))
        task = dataclasses.replace(task, geometry=Geometry())
    return judge_physically(dataclasses.replace(encoding, task=task), res)


def _header(path: Path) -> list[str]:
    with path.open(newline="") as fh:
        return next(csv.reader(fh), list(COLUMNS))


def _ends_with_newline(path: Path) -> bool:
    with path.open("rb") as fh:
        fh.seek(-1, 2)
        return fh.read(1) in (b"\n", b"\r")


@dataclass(frozen=True)
class Job:
    """One pending run."""

    instance: Instance
    formulation: Formulation
    planner: str
    run: int


def pending(config: BenchConfig, done: set[RunKey]) -> Iterator[Job]:
    """The runs of the protocol not yet in the CSV, instance by instance."""
    for inst in config.instances:
        for f in config.formulations:
            for p in config.planners:
                for run in range(config.runs):
                    job = Job(inst, f, p, run)
                    if job_key(job) not in done:
                        yield job


def run_bench(
    config: BenchConfig,
    csv_path: Path,
    backends: Mapping[str, PlannerBackend],
    on_row: Callable[[Job, Row], None] | None = None,
) -> list[Row]:
    """Run every pending job, appending each row to the CSV as it finishes; all rows returned.

    One writer per table: a second ``bench`` on the same CSV is refused (StoreBusyError) rather
    than interleaving its rows with this one's or running the same jobs twice."""
    with exclusive(csv_path, "the benchmark table"):
        return _run_locked(config, csv_path, backends, on_row)


def _run_locked(
    config: BenchConfig,
    csv_path: Path,
    backends: Mapping[str, PlannerBackend],
    on_row: Callable[[Job, Row], None] | None,
) -> list[Row]:
    rows = read_rows(csv_path)
    done = {key_of(r) for r in rows}
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    fresh = not csv_path.exists() or csv_path.stat().st_size == 0
    fieldnames = list(COLUMNS) if fresh else _header(csv_path)
    if "seed" not in fieldnames and config.seed != 0:
        raise InvalidValueError(
            f"{csv_path} has no seed column (its runs are seed 0); use another --csv for seed "
            f"{config.seed}"
        )
    encodings: dict[tuple[str, Formulation], tuple[Encoding, int | None]] = {}
    with csv_path.open("a", newline="") as fh:
        # the existing header decides the column order, so appended rows line up with it
        writer = csv.DictWriter(fh, fieldnames=fieldnames, extrasaction="ignore")
        if fresh:
            writer.writeheader()
        elif not _ends_with_newline(csv_path):
            fh.write("\r\n")  # a row cut short by an interruption: start the next on its own line
        for job in pending(config, done):
            cache_key = (job.instance.label, job.formulation)
            if cache_key not in encodings:
                task = job.instance.task(job.formulation)
                optimum = plan_exact(task).plan
                encodings[cache_key] = (
                    Encoding.native(task),
                    None if optimum is None else len(optimum),
                )
            enc, optimal_length = encodings[cache_key]
            res = plan_and_validate(enc, backends[job.planner], config.timeout_s, config.validate)
            res = physical_verdict(enc, res)
            row = result_row(
                job.instance, job.formulation, job.planner, job.run, res, optimal_length,
                config.timeout_s,
            )  # fmt: skip
            writer.writerow(row)
            fh.flush()
            rows.append(row)
            if on_row is not None:
                on_row(job, row)
    return rows
