"""The benchmark protocol (docs/spec.md §7): grid × formulations × planners × runs, a CSV row each.

:func:`run_job` is one run, the same wherever it happens (here, or on a cluster's worker); the
table (``bench/table.py``) keeps the rows, so an interrupted benchmark resumes where it stopped.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from planhrc.bench import machine
from planhrc.bench.grid import Instance, grid
from planhrc.bench.table import COLUMNS, KEY_COLUMNS, Row, RunKey, key_of, open_table, read_rows
from planhrc.errors import InvalidValueError
from planhrc.model.geometry import Geometry
from planhrc.model.task import Formulation
from planhrc.pddl.encoding import Encoding
from planhrc.planning.backend import PlannerBackend
from planhrc.planning.exact import plan_exact
from planhrc.planning.quality import plan_quality
from planhrc.planning.result import Physical, PlanResult, Status
from planhrc.planning.service import judge_physically, plan_and_validate

__all__ = [
    "COLUMNS",
    "KEY_COLUMNS",
    "BenchConfig",
    "Job",
    "Row",
    "RunKey",
    "job_key",
    "key_of",
    "pending",
    "read_rows",
    "run_bench",
    "run_job",
]

#: Seconds the built-in feasible search may take to prove an instance's feasible optimum.
FEASIBLE_OPTIMUM_S = 10.0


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


@dataclass(frozen=True)
class Job:
    """One run of the protocol: an instance in a formulation, by a planner, the run-th time."""

    instance: Instance
    formulation: Formulation
    planner: str
    run: int


def job_key(job: Job) -> RunKey:
    """The identity of one run of the protocol, as :func:`key_of` reads it from the CSV."""
    inst = job.instance
    return (inst.label, str(inst.seed), job.formulation.value, job.planner, job.run)


def pending(config: BenchConfig, done: set[RunKey]) -> Iterator[Job]:
    """The runs of the protocol not yet in the CSV, instance by instance."""
    for inst in config.instances:
        for f in config.formulations:
            for p in config.planners:
                for run in range(config.runs):
                    job = Job(inst, f, p, run)
                    if job_key(job) not in done:
                        yield job


@lru_cache(maxsize=64)
def encoding_of(instance: Instance, formulation: Formulation) -> tuple[Encoding, int | None]:
    """The instance's PDDL in a formulation and its optimum (collision-ignoring for the paper's
    abstract instances), computed once per process."""
    task = instance.task(formulation)
    optimum = plan_exact(task).plan
    return Encoding.native(task), None if optimum is None else len(optimum)


@lru_cache(maxsize=64)
def feasible_optimum(instance: Instance) -> int | None:
    """The length of the shortest plan a real object can follow (docs/spec.md §8; the default 15.5 × 3 cm
    links for an abstract instance), when the built-in search proves it; None when there is none
    (the start or goal already in contact) or it is not proven within FEASIBLE_OPTIMUM_S."""
    from planhrc.planning.feasible import SearchStatus, plan_feasible

    task = instance.task(Formulation.RELATIVE)
    if task.geometry is None:
        task = dataclasses.replace(task, geometry=Geometry())
    out = plan_feasible(task, None, FEASIBLE_OPTIMUM_S)
    return len(out.plan) if out.status is SearchStatus.OPTIMAL and out.plan is not None else None


def result_row(
    inst: Instance, formulation: Formulation, planner: str, run: int, res: PlanResult,
    optimal_length: int | None, timeout_s: float,
) -> Row:  # fmt: skip
    """One CSV row for one run (who ran it and where is filled in by :func:`stamp`)."""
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


def stamp(row: Row, worker: str, tries: int = 1) -> Row:
    """The row with the run's tries, the worker that ran it, its CPU, load, finishing time, host
    and the host's logical CPUs."""
    return row | {
        "tries": str(tries),
        "worker": worker,
        "cpu_model": machine.cpu_model(),
        "load": f"{machine.load():.2f}",
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "host": machine.host(),
        "host_cpus": str(machine.cores()),
    }


def failed_row(job: Job, reason: str, timeout_s: float, status: Status = Status.ERROR) -> Row:
    """The row of a run that ended without a planner's result (its worker died under it)."""
    res = PlanResult(status, job.planner, reason=reason)
    return result_row(job.instance, job.formulation, job.planner, job.run, res, None, timeout_s) | {
        "feasible_optimal_length": ""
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


def run_job(job: Job, backend: PlannerBackend, timeout_s: float, validate: bool = True) -> Row:
    """One run: plan, validate with VAL, judge physically; its row (without :func:`stamp`)."""
    enc, optimal_length = encoding_of(job.instance, job.formulation)
    res = plan_and_validate(enc, backend, timeout_s, validate)
    res = physical_verdict(enc, res)
    row = result_row(
        job.instance, job.formulation, job.planner, job.run, res, optimal_length, timeout_s
    )
    best = feasible_optimum(job.instance)
    return row | {"feasible_optimal_length": "" if best is None else str(best)}


def run_bench(
    config: BenchConfig,
    csv_path: Path,
    backends: Mapping[str, PlannerBackend],
    on_row: Callable[[Job, Row], None] | None = None,
) -> list[Row]:
    """Run every pending job in this process, appending each row to the CSV as it finishes; all
    rows returned. One writer per table (``table.open_table``)."""
    with open_table(csv_path, config.seed) as table:
        for job in pending(config, table.done):
            row = stamp(run_job(job, backends[job.planner], config.timeout_s, config.validate),
                        f"local:{machine.host()}")  # fmt: skip
            table.write(row)
            if on_row is not None:
                on_row(job, row)
        return table.rows
